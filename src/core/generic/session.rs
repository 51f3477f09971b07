//! Algorithm 2 for any model (docs/motion-models.md, "Sessions"): at step k the planner of
//! [`super::planner`], apply u_k, step the exact plant under zero-order hold (the model's
//! flow), then the measurement update: `core::closed_loop`'s loop, the unicycle's too, with
//! this module's plant:
//!
//! - `replace`: X_{k+1} = M_{k+1} = (G_M, x_{k+1}), x_{k+1} the plant's successor of the
//!   centre x_k;
//! - `intersect`: the true state evolves on its own, is measured with noise inside G_M, and
//!   X_{k+1} is the interval hull of X̂_{k+1} ∩ M_{k+1}, X̂_{k+1} the one-step image of X_k
//!   under u_k (the model linearised at the centre, its remainder bounded over X_k's ranges:
//!   it contains every successor).
//!
//! Fallbacks when a step's QP has no answer, each with its certificate, in this order:
//! the last optimal plan's next input while its tail lasts and its swept step is clear;
//! `stop` when the set, moving at most the vehicle's reach over N·h, stays clear of
//! everything, moving obstacles included; else u*, uncertified. The stop is
//! [`super::Vehicle::stop_input`] or the input of U nearest 0, whichever reaches less
//! ([`super::Vehicle::reach`]): the same for the velocity models; for the dynamic unicycle
//! the hardest braking from speed, but coasting (a = 0) from rest, where braking would back it
//! up. A failure (`zero`, `stuck`, `nominal`, `brake` = `Vehicle::brake_input`) stops
//! obeying the planner from its step on.
//!
//! Every step's clearance is its swept set's: the hull of X_k and X_{k+1} less the step's
//! bulge, the footprint covered over the headings the step passes through.

use std::ops::ControlFlow;

use nalgebra::{DMatrix, DVector, SVector};

use super::planner::{ModelPlanner, ModelStep};
use super::{ModelConfig, Vehicle};
use crate::core::certificate::{chord_clearance, swept_clearance};
use crate::core::closed_loop::{self, LoopSpec, Planned, Plant, Seen, Tail};
use crate::core::config::{FailureMode, Path, Reference};
use crate::core::conic::SolveOutcome;
use crate::core::interval::Interval;
use crate::core::model::{step_bulge, Model};
use crate::core::session::{
    AppliedRule, Certificate, Failure, MeasurementUpdate, MetricsTracker, SessionMetrics, Watch,
};
use crate::core::tight::{linearise_model, shift_plan};
use crate::core::world::{heading_range, World};
use crate::core::zonotope::Zonotope;

/// A closed-loop simulation of a model to run.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSessionSpec<const NX: usize, const NU: usize> {
    pub initial_state: Zonotope,
    /// The goal: e_p is measured to it (with a path, its last waypoint).
    pub reference: [f64; 2],
    /// The walls, the obstacles and the footprint.
    pub world: World,
    pub path: Option<Path>,
    pub config: ModelConfig<NX, NU>,
    /// N_T (s).
    pub duration: f64,
    /// G_M (NX × m).
    pub measurement_generators: DMatrix<f64>,
    pub update: MeasurementUpdate,
    pub measurement_seed: u64,
    pub failure: Option<Failure>,
}

impl<const NX: usize, const NU: usize> ModelSessionSpec<NX, NU> {
    /// K = round(N_T / h).
    pub fn steps(&self) -> usize {
        (self.duration / self.config.step).round().max(0.0) as usize
    }
}

/// One step of the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSessionStep<const NX: usize, const NU: usize> {
    pub k: usize,
    pub time: f64,
    /// X_k.
    pub state: Zonotope,
    /// u_k applied.
    pub control: SVector<f64, NU>,
    pub status: SolveOutcome,
    pub applied: AppliedRule,
    pub certificate: Certificate,
    pub plan: ModelStep<NX, NU>,
    /// With `intersect`: the simulated vehicle x_k and the measurement y_k behind X_k.
    pub true_state: Option<SVector<f64, NX>>,
    pub measurement: Option<SVector<f64, NX>>,
    pub target: [f64; 2],
    pub reference: Reference,
    /// A sound lower bound on the least signed distance of the step's swept set.
    pub clearance: Option<f64>,
}

/// The whole result.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSessionOutcome<const NX: usize> {
    pub final_state: Zonotope,
    pub final_true_state: Option<SVector<f64, NX>>,
    pub metrics: SessionMetrics,
    pub completed: bool,
}

/// The intervals of a set's interval hull.
fn hull_ranges<const NX: usize>(set: &Zonotope) -> [Interval; NX] {
    let (c, r) = (set.center(), set.radius());
    std::array::from_fn(|i| Interval::centered(c[i], r[i]))
}

/// X̂_{k+1}: the one-step image of X_k under the exact input u (module docs).
pub fn predict<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    set: &Zonotope,
    u: &SVector<f64, NU>,
    h: f64,
) -> Zonotope {
    let c = SVector::<f64, NX>::from_column_slice(set.center().as_slice());
    let lin = linearise_model(model, &c, hull_ranges(set), (&c, u), &[*u], &[(*u, *u)], h);
    let m = &lin.models[0];
    let next = lin.centres[1];
    let widths = model.flow_widths(&c, u, h);
    let l: Vec<f64> = (0..NX)
        .map(|i| {
            lin.model_error[0][i]
                + widths[i]
                + super::planner::ROUNDING_ALLOWANCE * (1.0 + next[i].abs())
        })
        .collect();
    let a = DMatrix::from_fn(NX, NX, |r, col| m.a[(r, col)]);
    let linear = Zonotope::new(
        DVector::from_column_slice(next.as_slice()),
        a * set.generators(),
    )
    .expect("a linear image keeps the dimensions");
    linear.minkowski_sum(&Zonotope::axis_box(
        DVector::zeros(NX),
        &DVector::from_vec(l),
    ))
}

/// The swept clearance of a step from `from` to `to` under u (module docs).
pub fn step_clearance<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    world: &World,
    t: f64,
    (from, to): (&Zonotope, &Zonotope),
    u: &SVector<f64, NU>,
    h: f64,
) -> Option<f64> {
    let ranges = hull_ranges::<NX>(from);
    let input: [Interval; NU] = std::array::from_fn(|i| Interval::point(u[i]));
    let headings = model.step_ranges(&ranges, &input, h)[2].hull(&heading_range(to));
    let bulge = step_bulge(model, &ranges, &input, h);
    swept_clearance(world, t, (from, to), headings, bulge, h)
}

/// The same for one vehicle from x0 to x1 under u.
fn truth_clearance<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    world: &World,
    t: f64,
    (x0, x1): (&SVector<f64, NX>, &SVector<f64, NX>),
    u: &SVector<f64, NU>,
    h: f64,
) -> Option<f64> {
    let ranges: [Interval; NX] = std::array::from_fn(|i| Interval::point(x0[i]));
    let input: [Interval; NU] = std::array::from_fn(|i| Interval::point(u[i]));
    let headings = model.step_ranges(&ranges, &input, h)[2];
    let bulge = step_bulge(model, &ranges, &input, h);
    let pose = |x: &SVector<f64, NX>| [x[0], x[1], x[2]];
    chord_clearance(world, t, (pose(x0), pose(x1)), headings, bulge, h)
}

pub use crate::core::closed_loop::pose;

/// Runs Algorithm 2 for `model`, handing every step to `on_step` (which may stop the run).
pub fn run_model_session<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: &M,
    spec: &ModelSessionSpec<NX, NU>,
    on_step: impl FnMut(ModelSessionStep<NX, NU>) -> ControlFlow<()>,
) -> ModelSessionOutcome<NX> {
    let cfg = &spec.config;
    let h = cfg.step;
    let world = &spec.world;
    let c0 = spec.initial_state.center();
    let metrics = MetricsTracker::watching(Watch {
        reference: spec.reference,
        world: world.clone(),
        step: h,
        check_truth: spec.update == MeasurementUpdate::Intersect,
        // The window the failure metrics watch: N, or ⌈T/h⌉ under passive safety.
        failure: spec
            .failure
            .map(|f| (f, cfg.passive.as_ref().map_or(cfg.horizon, |p| p.steps(h)))),
        passive_safety: cfg.passive.as_ref().map(|p| p.resolved()),
        path: spec.path.as_ref(),
        start: [c0[0], c0[1]],
    });
    let mut plant = ModelPlant {
        planner: ModelPlanner::new(
            model.clone(),
            cfg.clone(),
            Reference::Point(spec.reference),
            world.clone(),
        ),
        model,
        cfg,
        world,
        stop: model.stop_input(&cfg.lower, &cfg.upper),
        hold: SVector::from_fn(|i, _| super::nearest_zero(cfg.lower[i], cfg.upper[i])),
        stop_horizon: cfg.horizon as f64 * h,
    };
    let run = LoopSpec {
        initial_state: &spec.initial_state,
        reference: spec.reference,
        world,
        path: spec.path.as_ref(),
        step: h,
        horizon: cfg.horizon,
        steps: spec.steps(),
        measurement_generators: &spec.measurement_generators,
        update: spec.update,
        measurement_seed: spec.measurement_seed,
        failure: spec.failure,
        operating_input: cfg.operating_input,
    };
    let out = closed_loop::run(&mut plant, &run, metrics, on_step);
    ModelSessionOutcome {
        final_state: out.final_state,
        final_true_state: out.final_true_state,
        metrics: out.metrics,
        completed: out.completed,
    }
}

/// A model and its [`ModelPlanner`] in the loop.
struct ModelPlant<'a, M, const NX: usize, const NU: usize> {
    planner: ModelPlanner<M, NX, NU>,
    model: &'a M,
    cfg: &'a ModelConfig<NX, NU>,
    world: &'a World,
    stop: SVector<f64, NU>,
    /// The input of U nearest 0, the other candidate of the stop.
    hold: SVector<f64, NU>,
    stop_horizon: f64,
}

impl<M: Vehicle<NX, NU>, const NX: usize, const NU: usize> ModelPlant<'_, M, NX, NU> {
    /// Under rate limits the stop and u* are approached as fast as they allow; what the
    /// vehicle then makes of it ([`Vehicle::admissible`]).
    fn reachable(&self, u: SVector<f64, NU>, last: &SVector<f64, NU>) -> SVector<f64, NU> {
        let u = self
            .cfg
            .rates
            .map_or(u, |r| r.reachable(&u, last, self.cfg.step));
        self.model.admissible(&u)
    }
}

impl<M: Vehicle<NX, NU>, const NX: usize, const NU: usize> Plant<NX, NU>
    for ModelPlant<'_, M, NX, NU>
{
    type Plan = ModelStep<NX, NU>;
    type Step = ModelSessionStep<NX, NU>;

    fn plan(
        &mut self,
        set: &Zonotope,
        reference: &Reference,
        t: f64,
        last: &SVector<f64, NU>,
    ) -> ModelStep<NX, NU> {
        self.planner.set_reference(reference.clone());
        self.planner.set_time(t);
        self.planner
            .set_previous_input(self.cfg.rates.map(|_| *last));
        self.planner.plan(set)
    }

    fn planned(plan: &ModelStep<NX, NU>) -> Planned<'_, NU> {
        Planned {
            status: plan.outcome(),
            controls: plan.plan.controls.as_deref(),
            predicted: plan.plan.predicted.as_deref(),
            qp_counts: &plan.qp_counts,
        }
    }

    /// The next step starts from the plan it follows: this one shifted by one, or what is
    /// left of the tail being followed.
    fn warm_start(
        &mut self,
        applied: AppliedRule,
        plan: &ModelStep<NX, NU>,
        tail: Option<&Tail<NU>>,
    ) {
        self.planner
            .set_warm_start(match (applied, &plan.plan.controls, tail) {
                (AppliedRule::Plan, Some(controls), _) => Some(shift_plan(controls)),
                (AppliedRule::PreviousPlan, _, Some(t)) => Some(t.controls[t.next..].to_vec()),
                _ => None,
            });
    }

    fn step_clearance(
        &self,
        t: f64,
        from: &Zonotope,
        to: &Zonotope,
        u: &SVector<f64, NU>,
    ) -> Option<f64> {
        step_clearance(self.model, self.world, t, (from, to), u, self.cfg.step)
    }

    fn truth_clearance(
        &self,
        world: &World,
        t: f64,
        x0: &SVector<f64, NX>,
        x1: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
    ) -> Option<f64> {
        truth_clearance(self.model, world, t, (x0, x1), u, self.cfg.step)
    }

    /// Of the stop input and the input nearest 0 (as the limits allow them from `last`), the
    /// one whose hold reaches less over the stop horizon ([`Vehicle::reach`] from the set's
    /// ranges: a velocity model's speed then only falls, so the first step's speed covers
    /// it); ties go to the stop input.
    fn stop(&self, set: &Zonotope, last: &SVector<f64, NU>) -> (SVector<f64, NU>, f64) {
        let ranges = hull_ranges(set);
        let reach = |u: &SVector<f64, NU>| self.model.reach(&ranges, u, self.stop_horizon);
        let stop = self.reachable(self.stop, last);
        let hold = self.reachable(self.hold, last);
        let (u, d) = match (reach(&stop), reach(&hold)) {
            (s, h) if h < s => (hold, h),
            (s, _) => (stop, s),
        };
        (u, d / self.stop_horizon)
    }

    fn stop_horizon(&self) -> f64 {
        self.stop_horizon
    }

    fn operating(&self, last: &SVector<f64, NU>) -> SVector<f64, NU> {
        self.reachable(self.cfg.operating_input, last)
    }

    fn failure_input(
        &self,
        mode: FailureMode,
        last: &SVector<f64, NU>,
        now: &SVector<f64, NX>,
    ) -> SVector<f64, NU> {
        let cfg = self.cfg;
        match mode {
            FailureMode::Nominal => cfg.operating_input,
            FailureMode::Zero => SVector::zeros(),
            FailureMode::Stuck => *last,
            FailureMode::Brake => {
                let brake = self
                    .model
                    .brake_input(now, &cfg.lower, &cfg.upper, cfg.step);
                self.reachable(brake, last)
            }
        }
    }

    fn flow(&self, x: &SVector<f64, NX>, u: &SVector<f64, NU>) -> SVector<f64, NX> {
        self.model.flow(x, u, self.cfg.step)
    }

    fn predict(&self, set: &Zonotope, u: &SVector<f64, NU>) -> Zonotope {
        predict(self.model, set, u, self.cfg.step)
    }

    fn max_speed(&self) -> f64 {
        self.model.max_speed(self.cfg)
    }

    fn step(&self, seen: Seen<NX, NU>, plan: ModelStep<NX, NU>) -> ModelSessionStep<NX, NU> {
        ModelSessionStep {
            k: seen.k,
            time: seen.time,
            state: seen.state,
            control: seen.control,
            status: seen.status,
            applied: seen.applied,
            certificate: seen.certificate,
            plan,
            true_state: seen.true_state,
            measurement: seen.measurement,
            target: seen.target,
            reference: seen.reference,
            clearance: seen.clearance,
        }
    }
}
