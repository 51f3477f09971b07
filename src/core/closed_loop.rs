//! Algorithm 2's loop, once for every motion model: at step k the reference (a point, a
//! path's waypoint or a path at a speed), the plan, the input applied with its certificate,
//! the exact plant under zero-order hold, the measurement update and the metrics.
//!
//! What differs between vehicles is behind [`Plant`]: how a step is planned (the unicycle's
//! `core::planner`, any [`super::model::Model`]'s `core::generic::planner`), what its stop
//! and its failures apply, its flow, its one-step prediction and its swept clearances.
//! `core::session` (the unicycle, docs/api.md "Sessions") and `core::generic::session`
//! (docs/motion-models.md "Sessions") say what their plants do; the order of the fallbacks
//! and why each is certified is `core::session`'s module docs.

use std::ops::ControlFlow;
use std::time::Instant;

use nalgebra::{DMatrix, SVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::certificate::stop_is_certified;
use super::config::{FailureMode, Path, Reference};
use super::conic::SolveOutcome;
use super::estimator;
use super::path::{Polyline, TimedPath};
use super::planner::QpCounts;
use super::session::{
    AppliedRule, Certificate, Failure, MeasurementUpdate, MetricsTracker, RunCounts, SessionMetrics,
};
use super::world::World;
use super::zonotope::Zonotope;

/// What the loop reads of a step's plan.
pub(crate) struct Planned<'a, const NU: usize> {
    pub(crate) status: SolveOutcome,
    pub(crate) controls: Option<&'a [SVector<f64, NU>]>,
    /// X̂_{k+j}, j = 0..N.
    pub(crate) predicted: Option<&'a [Zonotope]>,
    pub(crate) qp_counts: &'a QpCounts,
}

/// The last optimal plan whose inputs the loop has applied since, and the next of them.
pub(crate) struct Tail<const NU: usize> {
    pub(crate) controls: Vec<SVector<f64, NU>>,
    /// X̂_{k0+j}, j = 0..N.
    pub(crate) predicted: Vec<Zonotope>,
    pub(crate) next: usize,
}

/// A step as the loop saw it; a [`Plant`] adds its own plan to it.
pub(crate) struct Seen<const NX: usize, const NU: usize> {
    pub(crate) k: usize,
    pub(crate) time: f64,
    pub(crate) clearance: Option<f64>,
    pub(crate) target: [f64; 2],
    pub(crate) reference: Reference,
    /// X_k.
    pub(crate) state: Zonotope,
    pub(crate) control: SVector<f64, NU>,
    pub(crate) status: SolveOutcome,
    pub(crate) applied: AppliedRule,
    pub(crate) certificate: Certificate,
    /// With `intersect`: x_k and y_k.
    pub(crate) true_state: Option<SVector<f64, NX>>,
    pub(crate) measurement: Option<SVector<f64, NX>>,
}

/// A vehicle and its planner, as the loop drives them.
pub(crate) trait Plant<const NX: usize, const NU: usize> {
    /// What the planner records of a step.
    type Plan;
    /// What the loop hands on at each step.
    type Step;

    /// The plan of X_k at time t toward `reference`; `last` is the input applied before
    /// (u* at k = 0), which limits on consecutive inputs read.
    fn plan(
        &mut self,
        set: &Zonotope,
        reference: &Reference,
        t: f64,
        last: &SVector<f64, NU>,
    ) -> Self::Plan;

    fn planned(plan: &Self::Plan) -> Planned<'_, NU>;

    /// The next step starts from this plan or what is left of the tail being followed.
    fn warm_start(&mut self, applied: AppliedRule, plan: &Self::Plan, tail: Option<&Tail<NU>>);

    /// The swept clearance of a step of sets from `from` to `to` under u at time t.
    fn step_clearance(
        &self,
        t: f64,
        from: &Zonotope,
        to: &Zonotope,
        u: &SVector<f64, NU>,
    ) -> Option<f64>;

    /// The same for one vehicle from x0 to x1.
    fn truth_clearance(
        &self,
        world: &World,
        t: f64,
        x0: &SVector<f64, NX>,
        x1: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
    ) -> Option<f64>;

    /// The `stop` fallback after `last`: its input (reachable within one step of any rate
    /// limits) and the speed whose hold over [`Plant::stop_horizon`] covers the stop's reach
    /// from X_k.
    fn stop(&self, set: &Zonotope, last: &SVector<f64, NU>) -> (SVector<f64, NU>, f64);

    /// How long the stop must keep X_k clear for its certificate.
    fn stop_horizon(&self) -> f64;

    /// The uncertified fallback: u*, as near as one step reaches from `last`.
    fn operating(&self, last: &SVector<f64, NU>) -> SVector<f64, NU>;

    /// A failed actuator's input after `last`; `now` is the state it acts on (the true state
    /// under `intersect`, else the set's centre).
    fn failure_input(
        &self,
        mode: FailureMode,
        last: &SVector<f64, NU>,
        now: &SVector<f64, NX>,
    ) -> SVector<f64, NU>;

    /// The exact plant's successor of x under u after h.
    fn flow(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX>;

    /// X̂_{k+1} ⊇ every successor of X_k under u (5.72).
    fn predict(&self, set: &Zonotope, u: &SVector<f64, NU>) -> Zonotope;

    /// The fastest the vehicle follows a path (m/s).
    fn max_speed(&self) -> f64;

    fn step(&self, seen: Seen<NX, NU>, plan: Self::Plan) -> Self::Step;
}

/// What every session gives the loop, whatever the vehicle.
pub(crate) struct LoopSpec<'a, const NU: usize> {
    pub(crate) initial_state: &'a Zonotope,
    /// The goal (with a path, its last waypoint).
    pub(crate) reference: [f64; 2],
    pub(crate) world: &'a World,
    pub(crate) path: Option<&'a Path>,
    pub(crate) step: f64,
    pub(crate) horizon: usize,
    pub(crate) steps: usize,
    /// G_M.
    pub(crate) measurement_generators: &'a DMatrix<f64>,
    pub(crate) update: MeasurementUpdate,
    pub(crate) measurement_seed: u64,
    pub(crate) failure: Option<Failure>,
    /// u*: the input "applied" before the first step.
    pub(crate) operating_input: SVector<f64, NU>,
}

/// The loop's result.
pub(crate) struct LoopOutcome<const NX: usize> {
    pub(crate) final_state: Zonotope,
    pub(crate) final_true_state: Option<SVector<f64, NX>>,
    pub(crate) metrics: SessionMetrics,
    pub(crate) completed: bool,
}

/// Where step k aims: a path's references at its speed, its current waypoint, or the goal.
struct Aim<'a> {
    goal: [f64; 2],
    path: Option<&'a Path>,
    timed: Option<TimedPath>,
    waypoint: usize,
}

impl<'a> Aim<'a> {
    fn new<const NU: usize>(spec: &LoopSpec<'a, NU>, max_speed: f64) -> Self {
        let c0 = spec.initial_state.center();
        // A path at a speed: the reference moves along it from the centre of X_0.
        let timed = spec.path.and_then(|p| {
            let line = Polyline::new([c0[0], c0[1]], &p.waypoints);
            p.speed.map(|v| TimedPath::new(line, v, max_speed))
        });
        Self {
            goal: spec.reference,
            path: spec.path,
            timed,
            waypoint: 0,
        }
    }

    /// The target (for the step's record) and the reference of step k, the centre at `c`.
    fn at(&mut self, k: usize, c: [f64; 2], h: f64, horizon: usize) -> ([f64; 2], Reference) {
        match (self.path, self.timed.as_mut()) {
            (Some(_), Some(timed)) => {
                let refs = timed.references(k, c, h, horizon);
                let last = refs.last().copied().unwrap_or(self.goal);
                (last, Reference::PerStep(refs))
            }
            (Some(path), None) => {
                // Waypoints reached stay reached; the last one is never passed.
                while self.waypoint + 1 < path.waypoints.len()
                    && (c[0] - path.waypoints[self.waypoint][0])
                        .hypot(c[1] - path.waypoints[self.waypoint][1])
                        <= path.switch_radius
                {
                    self.waypoint += 1;
                }
                let w = path.waypoints[self.waypoint];
                (w, Reference::Point(w))
            }
            (None, _) => (self.goal, Reference::Point(self.goal)),
        }
    }
}

/// The tail's next input when it has one and the swept set of its step is clear (it is
/// then taken): `core::session`'s first fallback.
fn certified_next<P: Plant<NX, NU>, const NX: usize, const NU: usize>(
    plant: &P,
    tail: &mut Tail<NU>,
    t: f64,
) -> Option<SVector<f64, NU>> {
    let j = tail.next;
    let (u, from, to) = (
        *tail.controls.get(j)?,
        tail.predicted.get(j)?,
        tail.predicted.get(j + 1)?,
    );
    if plant
        .step_clearance(t, from, to, &u)
        .is_some_and(|d| d < 0.0)
    {
        return None;
    }
    tail.next += 1;
    Some(u)
}

/// Runs Algorithm 2 for `plant`, handing every step to `on_step` (which may stop the run by
/// returning `ControlFlow::Break`, e.g. when a streaming client has gone).
pub(crate) fn run<P: Plant<NX, NU>, const NX: usize, const NU: usize>(
    plant: &mut P,
    spec: &LoopSpec<'_, NU>,
    mut metrics: MetricsTracker,
    mut on_step: impl FnMut(P::Step) -> ControlFlow<()>,
) -> LoopOutcome<NX> {
    let started = Instant::now();
    let h = spec.step;
    let world = spec.world;
    let intersect = spec.update == MeasurementUpdate::Intersect;
    let g_m = spec.measurement_generators;
    let mut aim = Aim::new(spec, plant.max_speed());
    let mut rng = ChaCha8Rng::seed_from_u64(spec.measurement_seed);
    let mut resets = 0;
    // The vehicle starts at the centre of X_0; with `intersect` it is measured at once and
    // X̂_0 = X_0 ∩ M_0 (5.16).
    let mut truth = SVector::<f64, NX>::from_column_slice(spec.initial_state.center().as_slice());
    let mut set = spec.initial_state.clone();
    let mut measured = None;
    if intersect {
        let y = estimator::measure(&truth, g_m, &mut rng);
        let m = estimator::measurement_set(&y, g_m);
        set = estimator::intersect(&set, &m).unwrap_or_else(|_| {
            resets += 1;
            m
        });
        measured = Some(y);
    }
    metrics.observe_state(0, &set, &pose(&truth), truth.as_slice());
    let mut tail: Option<Tail<NU>> = None;
    let mut last_applied = spec.operating_input;
    let (mut infeasible, mut uncertified) = (0, 0);
    let mut qp_counts = QpCounts::default();
    let mut completed = true;
    for k in 0..spec.steps {
        let t_k = k as f64 * h;
        let c = set.center();
        let (target, reference) = aim.at(k, [c[0], c[1]], h, spec.horizon);
        let plan = plant.plan(&set, &reference, t_k, &last_applied);
        let planned = P::planned(&plan);
        let status = planned.status;
        qp_counts.add(planned.qp_counts);
        let (control, applied, certificate) = match (planned.controls, planned.predicted, status) {
            (Some(controls), Some(predicted), SolveOutcome::Optimal) => {
                tail = Some(Tail {
                    controls: controls.to_vec(),
                    predicted: predicted.to_vec(),
                    next: 1,
                });
                (controls[0], AppliedRule::Plan, Certificate::Plan)
            }
            _ => {
                infeasible += 1;
                match tail.as_mut().and_then(|tl| certified_next(plant, tl, t_k)) {
                    Some(u) => (u, AppliedRule::PreviousPlan, Certificate::PreviousPlan),
                    None => {
                        let (stop, speed) = plant.stop(&set, &last_applied);
                        if stop_is_certified(world, t_k, &set, plant.stop_horizon(), speed) {
                            (stop, AppliedRule::Stop, Certificate::Stop)
                        } else {
                            (
                                plant.operating(&last_applied),
                                AppliedRule::OperatingInput,
                                Certificate::None,
                            )
                        }
                    }
                }
            }
        };
        let (control, applied, certificate) = match spec.failure {
            Some(f) if k >= f.at_step => {
                // The actuator acts on the vehicle itself: the true state under `intersect`,
                // else the set's centre, which `replace` follows.
                let now = if intersect {
                    truth
                } else {
                    SVector::from_column_slice(c.as_slice())
                };
                (
                    plant.failure_input(f.mode, &last_applied, &now),
                    AppliedRule::Failure,
                    Certificate::Failure,
                )
            }
            _ => (control, applied, certificate),
        };
        // Counted after the failure rule: a failed actuator's steps are not the planner's.
        if certificate == Certificate::None {
            uncertified += 1;
        }
        // Only the plan's own inputs keep its tail valid.
        if !matches!(applied, AppliedRule::Plan | AppliedRule::PreviousPlan) {
            tail = None;
        }
        last_applied = control;
        plant.warm_start(applied, &plan, tail.as_ref());
        let step_truth = truth;
        let step_measured = measured;
        let next_set = if intersect {
            truth = plant.flow(&truth, &control);
            let y = estimator::measure(&truth, g_m, &mut rng);
            let m = estimator::measurement_set(&y, g_m);
            measured = Some(y);
            let prediction = plant.predict(&set, &control);
            estimator::intersect(&prediction, &m).unwrap_or_else(|_| {
                resets += 1;
                m
            })
        } else {
            let x_k = SVector::<f64, NX>::from_column_slice(c.as_slice());
            truth = plant.flow(&x_k, &control);
            estimator::measurement_set(&truth, g_m)
        };
        let clearance = plant.step_clearance(t_k, &set, &next_set, &control);
        metrics.step_clearances(k, clearance, |world| {
            plant.truth_clearance(world, t_k, &step_truth, &truth, &control)
        });
        let seen = Seen {
            k,
            time: t_k,
            clearance,
            target,
            reference,
            state: set,
            control,
            status,
            applied,
            certificate,
            true_state: intersect.then_some(step_truth),
            measurement: step_measured,
        };
        let step = plant.step(seen, plan);
        set = next_set;
        metrics.observe_state(k + 1, &set, &pose(&truth), truth.as_slice());
        if on_step(step).is_break() {
            completed = false;
            break;
        }
    }
    let metrics = metrics.finish(RunCounts {
        steps: spec.steps,
        infeasible_steps: infeasible,
        uncertified_steps: uncertified,
        qp_counts,
        estimate_resets: resets,
        elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
    });
    LoopOutcome {
        final_state: set,
        final_true_state: intersect.then_some(truth),
        metrics,
        completed,
    }
}

/// The pose (x, y, θ) of a state (the position first, then the heading), for what reads only
/// the pose.
pub fn pose<const NX: usize>(x: &SVector<f64, NX>) -> super::unicycle::State {
    super::unicycle::State::new(x[0], x[1], x[2])
}
