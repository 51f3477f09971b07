//! Algorithm 2 for any model (docs/motion-models.md, "Sessions"): at step k the planner of
//! [`super::planner`], apply u_k, step the exact plant under zero-order hold (the model's
//! flow), then the measurement update, as `core::session` does for the unicycle:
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
//! `stop` ([`super::Vehicle::stop_input`]) when the set, moving at most the vehicle's
//! reach over N·h, stays clear of everything, moving obstacles included; else u*,
//! uncertified. A failure (`zero`, `stuck`, `nominal`, `brake` = the stop input) stops
//! obeying the planner from its step on.
//!
//! Every step's clearance is its swept set's: the hull of X_k and X_{k+1} less the step's
//! bulge, the footprint covered over the headings the step passes through.

use std::ops::ControlFlow;
use std::time::Instant;

use nalgebra::{DMatrix, DVector, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::planner::{ModelPlanner, ModelStep};
use super::{ModelConfig, Vehicle};
use crate::core::certificate::{chord_clearance, stop_is_certified, swept_clearance};
use crate::core::config::{FailureMode, Path, Reference};
use crate::core::conic::SolveOutcome;
use crate::core::estimator;
use crate::core::interval::Interval;
use crate::core::model::{step_bulge, Model};
use crate::core::path::{Polyline, TimedPath};
use crate::core::planner::QpCounts;
use crate::core::session::{
    AppliedRule, Certificate, Failure, MeasurementUpdate, MetricsTracker, RunCounts,
    SessionMetrics, Watch,
};
use crate::core::tight::linearise_model;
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

/// The pose (x, y, θ) of a state, for what reads only the pose.
pub fn pose<const NX: usize>(x: &SVector<f64, NX>) -> crate::core::unicycle::State {
    crate::core::unicycle::State::new(x[0], x[1], x[2])
}

/// y = x + G_M ξ with ξ uniform in [−1, 1]^m.
fn measure<const NX: usize>(
    x: &SVector<f64, NX>,
    g: &DMatrix<f64>,
    rng: &mut ChaCha8Rng,
) -> SVector<f64, NX> {
    let xi = DVector::from_fn(g.ncols(), |_, _| rng.random_range(-1.0..=1.0));
    let noise = g * xi;
    SVector::from_fn(|i, _| x[i] + noise[i])
}

fn measurement_set<const NX: usize>(y: &SVector<f64, NX>, g: &DMatrix<f64>) -> Zonotope {
    let c = DVector::from_column_slice(y.as_slice());
    Zonotope::new(c.clone(), g.clone()).unwrap_or_else(|_| Zonotope::point(c))
}

/// The last optimal plan whose inputs the loop has applied since.
struct Tail<const NU: usize> {
    controls: Vec<SVector<f64, NU>>,
    predicted: Vec<Zonotope>,
    next: usize,
}

/// Runs Algorithm 2 for `model`, handing every step to `on_step` (which may stop the run).
pub fn run_model_session<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: &M,
    spec: &ModelSessionSpec<NX, NU>,
    mut on_step: impl FnMut(ModelSessionStep<NX, NU>) -> ControlFlow<()>,
) -> ModelSessionOutcome<NX> {
    let started = Instant::now();
    let cfg = &spec.config;
    let h = cfg.step;
    let world = &spec.world;
    let k_total = spec.steps();
    let intersect = spec.update == MeasurementUpdate::Intersect;
    let mut planner = ModelPlanner::new(
        model.clone(),
        cfg.clone(),
        Reference::Point(spec.reference),
        world.clone(),
    );
    let c0 = spec.initial_state.center();
    let mut timed = spec.path.as_ref().and_then(|p| {
        let line = Polyline::new([c0[0], c0[1]], &p.waypoints);
        p.speed
            .map(|v| TimedPath::new(line, v, model.max_speed(cfg)))
    });
    let mut waypoint = 0;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.measurement_seed);
    let mut resets = 0;
    let mut truth = SVector::<f64, NX>::from_column_slice(c0.as_slice());
    let mut set = spec.initial_state.clone();
    let mut measured = None;
    let g_m = &spec.measurement_generators;
    if intersect {
        let y = measure(&truth, g_m, &mut rng);
        set = estimator::intersect(&set, &measurement_set(&y, g_m)).unwrap_or_else(|_| {
            resets += 1;
            measurement_set(&y, g_m)
        });
        measured = Some(y);
    }
    let c0 = spec.initial_state.center();
    let mut metrics = MetricsTracker::watching(Watch {
        reference: spec.reference,
        world: world.clone(),
        step: h,
        check_truth: intersect,
        // The window the failure metrics watch: N, or ⌈T/h⌉ under passive safety.
        failure: spec
            .failure
            .map(|f| (f, cfg.passive.as_ref().map_or(cfg.horizon, |p| p.steps(h)))),
        passive_safety: cfg.passive.as_ref().map(|p| p.resolved()),
        path: spec.path.as_ref(),
        start: [c0[0], c0[1]],
    });
    metrics.observe_state(0, &set, &pose(&truth), truth.as_slice());
    let stop = model.stop_input(&cfg.lower, &cfg.upper);
    let stop_horizon = cfg.horizon as f64 * h;
    let mut tail: Option<Tail<NU>> = None;
    let mut last_applied = cfg.operating_input;
    let (mut infeasible, mut uncertified) = (0, 0);
    let mut qp_counts = QpCounts::default();
    let mut completed = true;
    for k in 0..k_total {
        let t_k = k as f64 * h;
        let c = set.center();
        let (target, reference) = match (&spec.path, timed.as_mut()) {
            (Some(_), Some(timed)) => {
                let refs = timed.references(k, [c[0], c[1]], h, cfg.horizon);
                let last = refs.last().copied().unwrap_or(spec.reference);
                (last, Reference::PerStep(refs))
            }
            (Some(path), None) => {
                while waypoint + 1 < path.waypoints.len()
                    && (c[0] - path.waypoints[waypoint][0])
                        .hypot(c[1] - path.waypoints[waypoint][1])
                        <= path.switch_radius
                {
                    waypoint += 1;
                }
                let w = path.waypoints[waypoint];
                (w, Reference::Point(w))
            }
            (None, _) => (spec.reference, Reference::Point(spec.reference)),
        };
        planner.set_reference(reference.clone());
        planner.set_time(t_k);
        planner.set_previous_input(cfg.rates.map(|_| last_applied));
        let plan = planner.plan(&set);
        qp_counts.add(&plan.qp_counts);
        let status = plan.outcome();
        let (control, applied, certificate) = match (&plan.plan.controls, &plan.plan.predicted) {
            (Some(controls), Some(predicted)) if status == SolveOutcome::Optimal => {
                tail = Some(Tail {
                    controls: controls.clone(),
                    predicted: predicted.clone(),
                    next: 1,
                });
                (controls[0], AppliedRule::Plan, Certificate::Plan)
            }
            _ => {
                infeasible += 1;
                let next = tail.as_mut().and_then(|tl| {
                    let j = tl.next;
                    let (u, from, to) = (
                        *tl.controls.get(j)?,
                        tl.predicted.get(j)?,
                        tl.predicted.get(j + 1)?,
                    );
                    let d = step_clearance(model, world, t_k, (from, to), &u, h);
                    if d.is_some_and(|d| d < 0.0) {
                        return None;
                    }
                    tl.next += 1;
                    Some(u)
                });
                // Under rate limits the stop and u* are approached as fast as they allow; a
                // velocity model's speed then only falls, so the first step's speed covers
                // the stop's reach.
                let reachable = |u: SVector<f64, NU>| {
                    cfg.rates.map_or(u, |r| r.reachable(&u, &last_applied, h))
                };
                let (stop, operating) = (reachable(stop), reachable(cfg.operating_input));
                let reach = model.reach(&hull_ranges(&set), &stop, stop_horizon);
                match next {
                    Some(u) => (u, AppliedRule::PreviousPlan, Certificate::PreviousPlan),
                    None if stop_is_certified(
                        world,
                        t_k,
                        &set,
                        stop_horizon,
                        reach / stop_horizon,
                    ) =>
                    {
                        (stop, AppliedRule::Stop, Certificate::Stop)
                    }
                    None => (operating, AppliedRule::OperatingInput, Certificate::None),
                }
            }
        };
        let (control, applied, certificate) = match spec.failure {
            Some(f) if k >= f.at_step => (
                match f.mode {
                    FailureMode::Nominal => cfg.operating_input,
                    FailureMode::Zero => SVector::zeros(),
                    FailureMode::Stuck => last_applied,
                    FailureMode::Brake => {
                        // The actuator brakes on the vehicle's own speed: the true state's
                        // under `intersect`, else the set's centre, which `replace` follows.
                        let now = if intersect {
                            truth
                        } else {
                            SVector::from_column_slice(set.center().as_slice())
                        };
                        let brake = model.brake_input(&now, &cfg.lower, &cfg.upper, h);
                        cfg.rates
                            .map_or(brake, |r| r.reachable(&brake, &last_applied, h))
                    }
                },
                AppliedRule::Failure,
                Certificate::Failure,
            ),
            _ => (control, applied, certificate),
        };
        if certificate == Certificate::None {
            uncertified += 1;
        }
        if !matches!(applied, AppliedRule::Plan | AppliedRule::PreviousPlan) {
            tail = None;
        }
        last_applied = control;
        // The next step starts from the plan it follows: this one shifted by one, or what is
        // left of the tail being followed.
        planner.set_warm_start(match (applied, &plan.plan.controls, &tail) {
            (AppliedRule::Plan, Some(controls), _) => {
                let mut next: Vec<_> = controls.iter().skip(1).copied().collect();
                next.push(*controls.last().expect("N >= 1"));
                Some(next)
            }
            (AppliedRule::PreviousPlan, _, Some(t)) => Some(t.controls[t.next..].to_vec()),
            _ => None,
        });
        let step_truth = truth;
        let step_measured = measured;
        let next_set = if intersect {
            truth = model.flow(&truth, &control, h);
            let y = measure(&truth, g_m, &mut rng);
            measured = Some(y);
            let prediction = predict(model, &set, &control, h);
            let m = measurement_set(&y, g_m);
            estimator::intersect(&prediction, &m).unwrap_or_else(|_| {
                resets += 1;
                m
            })
        } else {
            let x_k = SVector::<f64, NX>::from_column_slice(set.center().as_slice());
            truth = model.flow(&x_k, &control, h);
            measurement_set(&truth, g_m)
        };
        let clearance = step_clearance(model, world, t_k, (&set, &next_set), &control, h);
        metrics.step_clearances(k, clearance, |world| {
            truth_clearance(model, world, t_k, (&step_truth, &truth), &control, h)
        });
        let step = ModelSessionStep {
            k,
            time: t_k,
            state: set,
            control,
            status,
            applied,
            certificate,
            plan,
            true_state: intersect.then_some(step_truth),
            measurement: step_measured,
            target,
            reference,
            clearance,
        };
        set = next_set;
        metrics.observe_state(k + 1, &set, &pose(&truth), truth.as_slice());
        if on_step(step).is_break() {
            completed = false;
            break;
        }
    }
    let metrics = metrics.finish(RunCounts {
        steps: k_total,
        infeasible_steps: infeasible,
        uncertified_steps: uncertified,
        qp_counts,
        estimate_resets: resets,
        elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
    });
    ModelSessionOutcome {
        final_state: set,
        final_true_state: intersect.then_some(truth),
        metrics,
        completed,
    }
}
