//! Algorithm 2: the closed loop. At step k: Algorithm 1, the MPC, apply u_k = du_0 + u*,
//! step the exact plant (4.1) under zero-order hold, then the measurement update. The loop
//! itself is [`super::closed_loop`]'s, one for every vehicle; this module gives it the
//! unicycle's plant (its planner, stop, failures, flow and prediction) and keeps the metrics.
//!
//! `replace` is the thesis's Chapter 6 convention: X_{k+1} = M_{k+1} = (G_M, x_{k+1}) with
//! x_{k+1} the exact plant state from the centre x_k. `intersect` is line 8 as written: the
//! true state evolves on its own, is measured with noise inside G_M, and X_{k+1} encloses
//! X̂_{k+1} (5.72) ∩ M_{k+1} (5.16) ([`super::estimator`]).
//!
//! An actuation failure (the request's `failure`) stops obeying the planner from a step on; the
//! run goes on, and the metrics say whether and when the vehicle and its set cross a wall or
//! touch an obstacle.
//!
//! Step k is at time k·h: the obstacles are where they are at that time, both for the plan
//! made at step k (its predicted step j at (k + j)·h) and for the metrics of X_k.
//!
//! **Paths.** Without a speed a path's target is its current waypoint (the first the centre
//! has not yet come within `switch_radius` of). At `path.speed` the plan of step k aims at
//! one reference per predicted step, the point of the path reached at t_{k+j} at that speed,
//! no farther ahead than the vehicle can follow ([`super::path`], docs/api.md "Paths at a
//! speed"). Either way the metrics add how the run followed the path ([`PathMetrics`]).
//!
//! **Clearance in continuous time.** A step's `clearance` (and with it `violations` and
//! `min_clearance`) is measured on the step's swept set, not only on X_k: the hull of X_k and
//! X_{k+1} minus the arc's bulge, in each moving obstacle's frame
//! ([`super::certificate::step_clearance`]). A jump through a thin obstacle is a violation.
//!
//! **Certified fallbacks.** Every applied input carries a [`Certificate`]. When the step's QP
//! has no answer the loop applies, in this order:
//! 1. `previous_plan`: the next input u_{k0+j} of the last optimal plan (made at k0), while
//!    its tail lasts and every input applied since k0 was that plan's own. The plan's
//!    predicted sets X̂_{k0+j} contain every exact successor of X_{k0} under exactly these
//!    inputs (5.70): the model error L_j was bounded over boxes (U_j in `tight`, U in
//!    `sound`) that contain them. The measurement update never moves the true state: with
//!    `replace`, X_{k+1} = M_{k+1} is re-centred but the vehicle is x_{k+1} = flow(x_k, u_k),
//!    the exact successor; with `intersect` the simulated truth evolves on its own. So the
//!    truth at k0 + j is in X̂_{k0+j} (when it was in X_{k0}), and the tail is certified when
//!    the swept set from X̂_{k0+j} to X̂_{k0+j+1} under u_{k0+j} is clear, which is checked
//!    here, not taken from the QP. A step off the plan (a stop, u*, a failure) ends the tail.
//! 2. `stop`: the braking input ([`super::certificate::braking_input`]: v = 0, ω = 0 when U contains
//!    them, else the input of U nearest to it), when X_k held at it stays clear of every wall
//!    and obstacle, moving ones included, for the plan's horizon N·h
//!    ([`super::certificate::stop_is_certified`]).
//! 3. `none`: no certificate exists; u* is applied as before, and the step is counted in
//!    `uncertified_steps` (the service logs it and counts it in Prometheus).
//!
//! A failed actuator's steps carry the certificate `failure`: their input is not the
//! planner's choice, so they are neither certified nor counted as uncertified.

use std::ops::ControlFlow;

use nalgebra::{DMatrix, DVector};

use super::acceleration::braking_reach;
use super::certificate::{braking_input, segment_clearance, step_clearance};
use super::closed_loop::{self, LoopSpec, Planned, Plant, Seen, Tail};
pub use super::config::FailureMode;
use super::config::{PassiveSafety, Path, PlannerConfig, Reference, Walls};
use super::conic::SolveOutcome;
use super::estimator;
use super::mpc::QpSettings;
use super::path::{max_speed, Polyline};
use super::planner::{PlanStep, Planner, QpCounts};
use super::tight::shift_plan;
use super::unicycle::{flow, Input, State};
use super::world::{Obstacle, World};
use super::zonotope::Zonotope;

/// How X_{k+1} is obtained from the prediction and the measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeasurementUpdate {
    /// X_{k+1} = M_{k+1} (thesis Chapter 6).
    Replace,
    /// X_{k+1} ⊇ X̂_{k+1} ∩ M_{k+1} (Algorithm 2 line 8, (5.16)).
    Intersect,
}

impl MeasurementUpdate {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Replace => "replace",
            Self::Intersect => "intersect",
        }
    }
}

/// From step `at_step` on, the planner is no longer obeyed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Failure {
    pub at_step: usize,
    pub mode: FailureMode,
}

/// A closed-loop simulation to run.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionSpec {
    pub initial_state: Zonotope,
    /// The goal: e_p is measured to it (with a path, its last waypoint).
    pub reference: [f64; 2],
    pub walls: Walls,
    pub obstacles: Vec<Obstacle>,
    /// Waypoints to follow instead of heading straight for `reference`.
    pub path: Option<Path>,
    pub config: PlannerConfig,
    /// N_T (s).
    pub duration: f64,
    /// G_M (3 × m).
    pub measurement_generators: DMatrix<f64>,
    pub update: MeasurementUpdate,
    /// Seeds the measurement noise of `intersect`, so runs repeat.
    pub measurement_seed: u64,
    pub failure: Option<Failure>,
}

impl SessionSpec {
    /// The walls and the obstacles.
    pub fn world(&self) -> World {
        World::new(self.walls, self.obstacles.clone()).with_footprint(self.config.footprint.clone())
    }

    /// K = round(N_T / h).
    pub fn steps(&self) -> usize {
        (self.duration / self.config.step).round().max(0.0) as usize
    }
}

/// Which rule produced the applied input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AppliedRule {
    /// The first input of this step's optimal plan.
    Plan,
    /// The QP had no answer; the next input of the last feasible plan.
    PreviousPlan,
    /// No certified plan input left; the braking input, certified to stay clear
    /// ([`super::certificate::braking_input`]).
    Stop,
    /// No certificate for any fallback: u = u* (du = 0, "no actuation").
    OperatingInput,
    /// The actuator has failed; its input, not the planner's, was applied.
    Failure,
}

impl AppliedRule {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Plan => "plan",
            Self::PreviousPlan => "previous_plan",
            Self::Stop => "stop",
            Self::OperatingInput => "operating_input",
            Self::Failure => "failure",
        }
    }
}

/// What certifies the applied input of a step (module docs, "Certified fallbacks").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Certificate {
    /// This step's optimal plan: its QP constrained its sets.
    Plan,
    /// The tail of the last optimal plan, its swept sets checked clear.
    PreviousPlan,
    /// The braking input, X_k held at it checked clear over N·h.
    Stop,
    /// No certificate existed; u* was applied (counted in `uncertified_steps`).
    None,
    /// A failed actuator chose the input, not the planner: no certificate, not counted.
    Failure,
}

impl Certificate {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Plan => "plan",
            Self::PreviousPlan => "previous_plan",
            Self::Stop => "stop",
            Self::None => "none",
            Self::Failure => "failure",
        }
    }

    /// Whether the applied input is certified.
    pub fn certified(self) -> bool {
        match self {
            Self::Plan | Self::PreviousPlan | Self::Stop => true,
            Self::None | Self::Failure => false,
        }
    }
}

/// One step of the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionStep {
    pub k: usize,
    /// k·h (s).
    pub time: f64,
    /// X_k.
    pub state: Zonotope,
    /// u_k applied.
    pub control: Input,
    /// An Ackermann vehicle's steering angle δ_k of `control` (`None` for a unicycle).
    pub steering: Option<f64>,
    pub status: SolveOutcome,
    pub applied: AppliedRule,
    /// What certifies `control`.
    pub certificate: Certificate,
    pub plan: PlanStep,
    /// With `intersect`: the simulated vehicle x_k and the measurement y_k behind X_k.
    pub true_state: Option<State>,
    pub measurement: Option<State>,
    /// The target the plan of this step aimed at (a path's current waypoint; at a speed, the
    /// reference of the last predicted step).
    pub target: [f64; 2],
    /// p_ref of this step's plan: `target`, or one point per predicted step for a path at a
    /// speed ([`super::path`]).
    pub reference: Reference,
    /// A sound lower bound on the least signed distance from the step's swept set (every
    /// position of X_k driven by u_k over [k·h, (k+1)·h]) to the walls and obstacles
    /// ([`super::certificate::step_clearance`]).
    pub clearance: Option<f64>,
}

/// The metrics of a session reply (docs/api.md).
#[derive(Debug, Clone, PartialEq)]
pub struct SessionMetrics {
    /// e_p = min_k ‖C x_k − p_ref‖ over k = 0..K.
    pub min_position_error: f64,
    /// t(e_p), 0-based.
    pub min_error_step: usize,
    /// K.
    pub steps: usize,
    /// Steps k < K whose swept set may cross a wall or touch an obstacle, plus X_K itself
    /// when it does.
    pub violations: usize,
    /// Least signed distance from any step's swept set (and X_K) to any wall or obstacle
    /// (None without either).
    pub min_clearance: Option<f64>,
    pub infeasible_steps: usize,
    /// Steps whose applied input had no certificate ([`Certificate::None`]).
    pub uncertified_steps: usize,
    pub elapsed_ms: f64,
    /// Total QPs solved over the run.
    pub qp_solves: usize,
    /// The same QPs by solver, with the active-set fallbacks to Clarabel among them.
    pub qp_counts: QpCounts,
    /// Mean full widths of the interval hulls of X_0..X_K (x, y, θ).
    /// The mean full widths of X_0..X_K's interval hulls, one per state.
    pub mean_width: Vec<f64>,
    /// States k whose set X_k does not contain the true state (0 when the estimate is sound).
    pub estimate_misses: usize,
    /// `intersect` steps whose intersection was empty or failed, so X_{k+1} = M_{k+1}.
    pub estimate_resets: usize,
    /// Present when the spec has a failure.
    pub failure: Option<FailureMetrics>,
    /// The passive-safety constraint the run planned under (echoed in replies).
    pub passive_safety: Option<PassiveSafety>,
    /// Present when the spec has a path.
    pub path: Option<PathMetrics>,
}

/// How a session followed its path (docs/api.md, "Paths at a speed"), over the centres of
/// X_0..X_K and the polyline from the centre of X_0 through the waypoints.
#[derive(Debug, Clone, PartialEq)]
pub struct PathMetrics {
    /// k·h of the first X_k whose centre is within `switch_radius` of the last waypoint (s);
    /// None: never, in the run.
    pub time_to_end: Option<f64>,
    /// The largest distance from a centre to the polyline (m).
    pub max_distance: f64,
    /// The mean of the same distances (m).
    pub mean_distance: f64,
}

/// What happened after an actuation failure at step k_f (the request's `failure`).
#[derive(Debug, Clone, PartialEq)]
pub struct FailureMetrics {
    pub at_step: usize,
    pub mode: FailureMode,
    /// First k > k_f whose true position crosses a wall or enters an obstacle (None: never,
    /// in the run).
    pub first_crossing_step: Option<usize>,
    /// First k > k_f whose set X_k crosses a wall or touches an obstacle.
    pub set_first_crossing_step: Option<usize>,
    /// The first obstacle (index) the true position entered after k_f, and at which step.
    pub first_obstacle_contact: Option<(usize, usize)>,
    /// Whether that obstacle was moving: a vehicle that stopped where its plan was safe can
    /// still be run into (docs/api.md, "what a plan guarantees").
    pub struck_by_moving_obstacle: bool,
    /// Least clearance of the sets X_k, k = k_f+1..k_f+N (the plan's horizon), and of the
    /// swept sets of the steps between k_f and k_f+N, in continuous time; None without walls
    /// or steps.
    pub min_clearance_horizon: Option<f64>,
    /// Least clearance of the true position over the same steps and between them.
    pub min_true_clearance_horizon: Option<f64>,
    /// Least clearance of the true position over k_f+1..K (the rest of the run), between
    /// the samples too.
    pub min_true_clearance_rest: Option<f64>,
}

/// The whole result.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionOutcome {
    pub final_state: Zonotope,
    /// With `intersect`: the simulated vehicle x_K.
    pub final_true_state: Option<State>,
    pub metrics: SessionMetrics,
    /// false if the step callback stopped the run early.
    pub completed: bool,
}

/// Runs Algorithm 2, handing every step to `on_step` (which may stop the run by returning
/// `ControlFlow::Break`, e.g. when a streaming client has gone).
pub fn run_session(
    spec: &SessionSpec,
    settings: QpSettings,
    on_step: impl FnMut(SessionStep) -> ControlFlow<()>,
) -> SessionOutcome {
    let cfg = &spec.config;
    let world = spec.world();
    let c0 = spec.initial_state.center();
    let mut plant = UnicyclePlant {
        planner: Planner::new(cfg.clone(), spec.reference, world.clone(), settings),
        fixed_op: cfg
            .operating_state
            .unwrap_or(State::new(c0[0], c0[1], c0[2])),
        stop: braking_input(cfg),
        // The stop certifies the plan's horizon, and the failure horizon of passive safety
        // when that is longer (a stuck actuator holds the braking input that long).
        stop_horizon: cfg
            .passive_safety
            .as_ref()
            .map_or(0.0, |p| p.horizon)
            .max(cfg.horizon as f64 * cfg.step),
        world: world.clone(),
        cfg,
    };
    let run = LoopSpec {
        initial_state: &spec.initial_state,
        reference: spec.reference,
        world: &world,
        path: spec.path.as_ref(),
        step: cfg.step,
        horizon: cfg.horizon,
        steps: spec.steps(),
        measurement_generators: &spec.measurement_generators,
        update: spec.update,
        measurement_seed: spec.measurement_seed,
        failure: spec.failure,
        operating_input: cfg.operating_input,
    };
    let out = closed_loop::run(
        &mut plant,
        &run,
        MetricsTracker::new(spec, world.clone()),
        on_step,
    );
    SessionOutcome {
        final_state: out.final_state,
        final_true_state: out.final_true_state,
        metrics: out.metrics,
        completed: out.completed,
    }
}

/// The unicycle (or Ackermann vehicle) and its planner ([`Planner`]) in the loop.
struct UnicyclePlant<'a> {
    planner: Planner,
    cfg: &'a PlannerConfig,
    world: World,
    /// The operating state x* when the configuration fixes it (else X_0's centre).
    fixed_op: State,
    stop: Input,
    stop_horizon: f64,
}

impl UnicyclePlant<'_> {
    /// Within the acceleration limits, then the yaw rate the steering allows at that speed
    /// (an Ackermann vehicle's: the steering is physical, the limits are on the actuators).
    fn reachable(&self, u: Input, last: &Input) -> Input {
        let cfg = self.cfg;
        let u = cfg
            .acceleration_limits
            .map_or(u, |l| l.reachable(&u, last, cfg.step));
        cfg.model.within_steering(&u)
    }
}

impl Plant<3, 2> for UnicyclePlant<'_> {
    type Plan = PlanStep;
    type Step = SessionStep;

    fn plan(&mut self, set: &Zonotope, reference: &Reference, t: f64, last: &Input) -> PlanStep {
        let x_op = self.planner.operating_state(set, Some(&self.fixed_op));
        self.planner.set_reference(reference.clone());
        self.planner.set_time(t);
        // The session carries the last applied input (u* before the first step) into the
        // first input's acceleration rows.
        self.planner
            .set_previous_input(self.cfg.acceleration_limits.map(|_| *last));
        self.planner.plan(set, &x_op)
    }

    fn planned(plan: &PlanStep) -> Planned<'_, 2> {
        Planned {
            status: plan.outcome(),
            controls: plan.qp.controls.as_deref(),
            predicted: plan.qp.predicted.as_deref(),
            qp_counts: &plan.qp_counts,
        }
    }

    /// The next `tight` step starts from this plan, shifted by one.
    fn warm_start(&mut self, applied: AppliedRule, plan: &PlanStep, _tail: Option<&Tail<2>>) {
        self.planner
            .set_warm_start(match (applied, &plan.qp.controls) {
                (AppliedRule::Plan, Some(controls)) => Some(shift_plan(controls)),
                _ => None,
            });
    }

    fn step_clearance(&self, t: f64, from: &Zonotope, to: &Zonotope, u: &Input) -> Option<f64> {
        step_clearance(&self.world, t, from, to, u, self.cfg.step)
    }

    fn truth_clearance(
        &self,
        world: &World,
        t: f64,
        x0: &State,
        x1: &State,
        u: &Input,
    ) -> Option<f64> {
        segment_clearance(world, t, x0, x1, u, self.cfg.step)
    }

    /// Under acceleration limits the stop is approached as fast as the limits allow
    /// (docs/acceleration-limits.md); its certificate is for the speed it applies, which
    /// later stops only lower: v itself without limits, else the braking reach (this step
    /// at v, then a_min) over the horizon.
    fn stop(&self, _set: &Zonotope, last: &Input) -> (Input, f64) {
        let stop = self.reachable(self.stop, last);
        let v = stop[0];
        let speed = self.cfg.acceleration_limits.map_or(v.abs(), |l| {
            braking_reach(&l, self.cfg.step, v, self.stop_horizon) / self.stop_horizon
        });
        (stop, speed)
    }

    fn stop_horizon(&self) -> f64 {
        self.stop_horizon
    }

    fn operating(&self, last: &Input) -> Input {
        self.reachable(self.cfg.operating_input, last)
    }

    fn failure_input(&self, mode: FailureMode, last: &Input, _now: &State) -> Input {
        let cfg = self.cfg;
        cfg.model.within_steering(&mode.input(
            last,
            &cfg.operating_input,
            cfg.acceleration_limits.as_ref(),
            cfg.step,
        ))
    }

    fn flow(&self, x: &State, u: &Input) -> State {
        flow(x, u, self.cfg.step)
    }

    fn predict(&self, set: &Zonotope, u: &Input) -> Zonotope {
        estimator::predict(set, u, self.cfg.step)
    }

    fn max_speed(&self) -> f64 {
        max_speed(self.cfg)
    }

    fn step(&self, seen: Seen<3, 2>, plan: PlanStep) -> SessionStep {
        SessionStep {
            k: seen.k,
            time: seen.time,
            clearance: seen.clearance,
            target: seen.target,
            reference: seen.reference,
            state: seen.state,
            control: seen.control,
            steering: self.cfg.model.steering(&seen.control),
            status: seen.status,
            applied: seen.applied,
            certificate: seen.certificate,
            plan,
            true_state: seen.true_state,
            measurement: seen.measurement,
        }
    }
}

/// Counts the loop keeps itself.
pub(crate) struct RunCounts {
    pub(crate) steps: usize,
    pub(crate) infeasible_steps: usize,
    pub(crate) uncertified_steps: usize,
    pub(crate) qp_counts: QpCounts,
    pub(crate) estimate_resets: usize,
    pub(crate) elapsed_ms: f64,
}

/// Tolerance of the "true state in X_k" check (the enclosure LPs are accurate to ~1e-9).
pub(crate) const CONTAINMENT_TOL: f64 = 1e-7;

/// Accumulates e_p, t(e_p), violations, clearances, widths and the failure metrics over
/// the states X_0..X_K and the true states x_0..x_K (of any motion model: `core::generic`'s
/// sessions keep theirs here too).
pub(crate) struct MetricsTracker {
    reference: [f64; 2],
    world: World,
    step: f64,
    /// The clearance of the last observed set at its own time.
    last_clearance: Option<f64>,
    check_truth: bool,
    failure: Option<(Failure, usize)>,
    best: (f64, usize),
    violations: usize,
    min_clearance: Option<f64>,
    width_sum: Vec<f64>,
    observed: usize,
    misses: usize,
    after: Option<FailureMetrics>,
    passive_safety: Option<PassiveSafety>,
    path: Option<PathTracker>,
}

/// The path metrics as they accumulate.
pub(crate) struct PathTracker {
    line: Polyline,
    end: [f64; 2],
    switch_radius: f64,
    time_to_end: Option<f64>,
    max_distance: f64,
    distance_sum: f64,
}

impl PathTracker {
    pub(crate) fn new(path: &Path, start: [f64; 2]) -> Self {
        Self {
            line: Polyline::new(start, &path.waypoints),
            end: path.goal(),
            switch_radius: path.switch_radius,
            time_to_end: None,
            max_distance: 0.0,
            distance_sum: 0.0,
        }
    }

    /// The centre of X_k at time t.
    pub(crate) fn observe(&mut self, t: f64, c: [f64; 2]) {
        let d = self.line.distance(c);
        self.max_distance = self.max_distance.max(d);
        self.distance_sum += d;
        let to_end = (c[0] - self.end[0]).hypot(c[1] - self.end[1]);
        if self.time_to_end.is_none() && to_end <= self.switch_radius {
            self.time_to_end = Some(t);
        }
    }

    pub(crate) fn finish(self, observed: f64) -> PathMetrics {
        PathMetrics {
            time_to_end: self.time_to_end,
            max_distance: self.max_distance,
            mean_distance: self.distance_sum / observed,
        }
    }
}

/// The smaller of two optional values (None: no wall, no value).
pub(crate) fn min_opt(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

/// What a [`MetricsTracker`] watches, whatever the model.
pub(crate) struct Watch<'a> {
    pub(crate) reference: [f64; 2],
    pub(crate) world: World,
    pub(crate) step: f64,
    /// Whether the true state is checked against X_k (`intersect`).
    pub(crate) check_truth: bool,
    /// The failure and the steps its window watches.
    pub(crate) failure: Option<(Failure, usize)>,
    pub(crate) passive_safety: Option<PassiveSafety>,
    pub(crate) path: Option<&'a Path>,
    /// The centre of X_0 (where a path's polyline starts).
    pub(crate) start: [f64; 2],
}

impl MetricsTracker {
    fn new(spec: &SessionSpec, world: World) -> Self {
        let c0 = spec.initial_state.center();
        Self::watching(Watch {
            reference: spec.reference,
            world,
            step: spec.config.step,
            check_truth: spec.update == MeasurementUpdate::Intersect,
            // The window the failure metrics watch: the plan's horizon N·h, or the failure
            // horizon T of passive safety when the plan was made to survive it.
            failure: spec.failure.map(|f| {
                let cfg = &spec.config;
                let window = cfg
                    .passive_safety
                    .as_ref()
                    .map_or(cfg.horizon, |p| p.steps(cfg.step));
                (f, window)
            }),
            passive_safety: spec.config.passive_safety.clone(),
            path: spec.path.as_ref(),
            start: [c0[0], c0[1]],
        })
    }

    pub(crate) fn watching(w: Watch<'_>) -> Self {
        let failure = w.failure;
        Self {
            reference: w.reference,
            world: w.world,
            step: w.step,
            last_clearance: None,
            check_truth: w.check_truth,
            failure,
            best: (f64::INFINITY, 0),
            violations: 0,
            min_clearance: None,
            width_sum: Vec::new(),
            observed: 0,
            misses: 0,
            passive_safety: w.passive_safety,
            path: w.path.map(|p| PathTracker::new(p, w.start)),
            after: failure.map(|(f, _)| FailureMetrics {
                at_step: f.at_step,
                mode: f.mode,
                first_crossing_step: None,
                set_first_crossing_step: None,
                first_obstacle_contact: None,
                struck_by_moving_obstacle: false,
                min_clearance_horizon: None,
                min_true_clearance_horizon: None,
                min_true_clearance_rest: None,
            }),
        }
    }

    /// Observes X_k and the true state x_k (e_p is the vehicle's: for `replace` the true
    /// state is the centre): its pose (x, y, θ) for the clearances
    /// and its whole state for the containment check.
    pub(crate) fn observe_state(&mut self, k: usize, set: &Zonotope, pose: &State, whole: &[f64]) {
        let truth = pose;
        let err = ((truth[0] - self.reference[0]).powi(2) + (truth[1] - self.reference[1]).powi(2))
            .sqrt();
        if err < self.best.0 {
            self.best = (err, k);
        }
        let r = set.radius();
        self.width_sum.resize(r.len(), 0.0);
        for (sum, r) in self.width_sum.iter_mut().zip(r.iter()) {
            *sum += 2.0 * r;
        }
        self.observed += 1;
        let t = k as f64 * self.step;
        if let Some(path) = self.path.as_mut() {
            let c = set.center();
            path.observe(t, [c[0], c[1]]);
        }
        if self.check_truth {
            let inside = set
                .contains(&DVector::from_column_slice(whole), CONTAINMENT_TOL)
                .unwrap_or(false);
            if !inside {
                self.misses += 1;
            }
        }
        let set_clearance = self.world.clearance(t, set);
        self.last_clearance = set_clearance;
        if let (Some((f, horizon)), Some(after)) = (self.failure, self.after.as_mut()) {
            if k > f.at_step {
                let true_clearance = self.world.pose_clearance(t, truth);
                if true_clearance.is_some_and(|d| d < 0.0) && after.first_crossing_step.is_none() {
                    after.first_crossing_step = Some(k);
                }
                if after.first_obstacle_contact.is_none() {
                    if let Some(i) = self.world.obstacle_at(t, truth) {
                        after.first_obstacle_contact = Some((k, i));
                        after.struck_by_moving_obstacle = self.world.obstacles[i].is_moving();
                    }
                }
                if set_clearance.is_some_and(|d| d < 0.0) && after.set_first_crossing_step.is_none()
                {
                    after.set_first_crossing_step = Some(k);
                }
                if k <= f.at_step + horizon {
                    after.min_clearance_horizon =
                        min_opt(after.min_clearance_horizon, set_clearance);
                    after.min_true_clearance_horizon =
                        min_opt(after.min_true_clearance_horizon, true_clearance);
                }
                after.min_true_clearance_rest =
                    min_opt(after.min_true_clearance_rest, true_clearance);
            }
        }
    }

    /// Step k's swept clearance `d` (from X_k to X_{k+1} under u_k,
    /// [`super::certificate::step_clearance`]) counts in `violations` and `min_clearance`;
    /// after a failure at k_f (k ≥ k_f) it and the true state's, `truth_d` (computed only then), count
    /// in the failure's least clearances over the window and the rest.
    pub(crate) fn step_clearances(
        &mut self,
        k: usize,
        d: Option<f64>,
        truth_d: impl FnOnce(&World) -> Option<f64>,
    ) -> Option<f64> {
        self.count_clearance(d);
        if let (Some((f, horizon)), Some(after)) = (self.failure, self.after.as_mut()) {
            if k >= f.at_step {
                let truth_d = truth_d(&self.world);
                if k < f.at_step + horizon {
                    after.min_clearance_horizon = min_opt(after.min_clearance_horizon, d);
                    after.min_true_clearance_horizon =
                        min_opt(after.min_true_clearance_horizon, truth_d);
                }
                after.min_true_clearance_rest = min_opt(after.min_true_clearance_rest, truth_d);
            }
        }
        d
    }

    fn count_clearance(&mut self, d: Option<f64>) {
        if let Some(d) = d {
            if d < 0.0 {
                self.violations += 1;
            }
            self.min_clearance = min_opt(self.min_clearance, Some(d));
        }
    }

    /// The metrics; the last set observed (X_K) counts by its own clearance at its time.
    pub(crate) fn finish(mut self, counts: RunCounts) -> SessionMetrics {
        self.count_clearance(self.last_clearance);
        let n = self.observed.max(1) as f64;
        SessionMetrics {
            min_position_error: self.best.0,
            min_error_step: self.best.1,
            steps: counts.steps,
            violations: self.violations,
            min_clearance: self.min_clearance,
            infeasible_steps: counts.infeasible_steps,
            uncertified_steps: counts.uncertified_steps,
            elapsed_ms: counts.elapsed_ms,
            qp_solves: counts.qp_counts.total() as usize,
            qp_counts: counts.qp_counts,
            mean_width: self.width_sum.iter().map(|w| w / n).collect(),
            estimate_misses: self.misses,
            estimate_resets: counts.estimate_resets,
            failure: self.after,
            passive_safety: self.passive_safety,
            path: self.path.map(|p| p.finish(n)),
        }
    }
}
