//! Monte-Carlo soundness tests of Algorithm 1 and the MPC tube against the exact unicycle.
//!
//! Scenarios (docs/thesis-reading.md, thesis Ch. 6): start set (0.01·I3, [0, 0, 2π/5]), reference
//! [0.15, 2], measurement generators 0.01·I3, `replace` update, and
//! - `default`:   x_max = 0.22, U = [0, 1] × [−π/4, π/4], 3 s;
//! - `wall-0.15`: x_max = 0.15, same U, 3 s;
//! - `actuation`: x_max = 0.15, U = [0, 0.5] × [−π/8, π/8], 5 s.
//!
//! Every closed loop is run once per error-bound mode and shared by all tests (`runs`).
//! Samples are vertices first, then uniform ξ ∈ [−1, 1]^m mapped through the generators;
//! inputs are the four corners of U for every vertex state, then random points of U with
//! each coordinate at an endpoint with probability 1/2. All randomness is a seeded ChaCha8.
//!
//! The reference everything is compared with is `unicycle::flow`, the closed-form ZOH
//! solution of (4.1); `exact_flow_matches_rk4` checks it against an independent integrator.

use std::f64::consts::{FRAC_PI_4, FRAC_PI_8, PI};
use std::sync::OnceLock;
use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::core::config::{ErrorBoundMode, InputLimits, PlannerConfig, Walls};
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::error_bound::{estimate, reachable_estimates, ErrorBoundInput};
use zonoplan::core::session::{MeasurementUpdate, SessionOutcome, SessionSpec, SessionStep};
use zonoplan::core::unicycle::{discretize, dynamics, flow, Input, LinearModel, State};
use zonoplan::core::zonotope::Zonotope;

use crate::support::certify::{PlannedTube, PreparedSet, TubeReport};
use crate::support::requests::core_session;
use crate::support::sample::{
    corners, limits_box, random_in_box, uniform_coefficients, vertex_coefficients, Sampler,
};

/// Random (non-vertex) samples per checked set.
const RANDOM_SAMPLES: usize = 10_000;
/// Random samples per (step, j) that are also checked with the exact LP, besides vertices.
const LP_RANDOM_SAMPLES: usize = 200;
/// Allowance on the θ component of the one-step error. θ evolves linearly (θ⁺ = θ + ωh in
/// both the plant and the model) and L has no θ remainder (half-width 0), so the computed
/// e_θ is floating-point rounding only (a few ulps of θ ≈ 1–2 rad, ~1e-16).
const THETA_ROUNDING: f64 = 1e-12;

// ---------------------------------------------------------------------------------------
// Scenarios and shared closed-loop runs
// ---------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy)]
struct Scenario {
    name: &'static str,
    x_max: f64,
    limits: InputLimits,
    duration: f64,
}

const SCENARIOS: [Scenario; 3] = [
    Scenario {
        name: "default",
        x_max: 0.22,
        limits: InputLimits {
            dv_max: 1.0,
            dw_max: FRAC_PI_4,
        },
        duration: 3.0,
    },
    Scenario {
        name: "wall-0.15",
        x_max: 0.15,
        limits: InputLimits {
            dv_max: 1.0,
            dw_max: FRAC_PI_4,
        },
        duration: 3.0,
    },
    Scenario {
        name: "actuation",
        x_max: 0.15,
        limits: InputLimits {
            dv_max: 0.5,
            dw_max: FRAC_PI_8,
        },
        duration: 5.0,
    },
];

fn session_spec(s: &Scenario, mode: ErrorBoundMode) -> SessionSpec {
    let config = PlannerConfig {
        error_bound: mode,
        input_limits: s.limits,
        ..PlannerConfig::default()
    };
    let g = DMatrix::from_diagonal_element(3, 3, 0.01);
    SessionSpec {
        initial_state: Zonotope::new(DVector::from_vec(vec![0.0, 0.0, 0.4 * PI]), g.clone())
            .expect("3 × 3 generators"),
        reference: [0.15, 2.0],
        walls: Walls::new(None, Some(s.x_max), None, None),
        obstacles: vec![],
        path: None,
        config,
        duration: s.duration,
        measurement_generators: g,
        update: MeasurementUpdate::Replace,
        measurement_seed: 0,
        failure: None,
    }
}

struct Run {
    scenario: Scenario,
    mode: ErrorBoundMode,
    spec: SessionSpec,
    steps: Vec<SessionStep>,
    outcome: SessionOutcome,
}

fn run_scenario(s: &Scenario, mode: ErrorBoundMode) -> Run {
    let spec = session_spec(s, mode);
    let (steps, outcome) = core_session(&spec);
    Run {
        scenario: *s,
        mode,
        spec,
        steps,
        outcome,
    }
}

/// The three closed loops of one mode, run once per test binary.
fn runs(mode: ErrorBoundMode) -> &'static [Run] {
    static SOUND: OnceLock<Vec<Run>> = OnceLock::new();
    static THESIS: OnceLock<Vec<Run>> = OnceLock::new();
    let cell = if mode == ErrorBoundMode::Sound {
        &SOUND
    } else {
        assert_eq!(mode, ErrorBoundMode::Thesis);
        &THESIS
    };
    cell.get_or_init(|| SCENARIOS.iter().map(|s| run_scenario(s, mode)).collect())
}

/// The steps singled out for the (expensive) exact-LP checks: 0, 1, 5, 10, 20 and the last.
fn named_steps(k_total: usize) -> Vec<usize> {
    let mut ks: Vec<usize> = [0, 1, 5, 10, 20, k_total.saturating_sub(1)]
        .into_iter()
        .filter(|&k| k < k_total)
        .collect();
    ks.dedup();
    ks
}

// ---------------------------------------------------------------------------------------
// Per-step reconstruction of Algorithm 1
// ---------------------------------------------------------------------------------------

/// The linearisation of one closed-loop step and the sets Algorithm 1 bounds.
struct StepModel {
    x_op: State,
    u_op: Input,
    model: LinearModel,
    /// Half-widths of L_{k+j} as returned by the plan (`plan.qp.model_error[j]` diagonal).
    bounds: Vec<State>,
    /// T̃_{k+j} + x*, j = 0..N (absolute coordinates); index 0 is X_k itself.
    reach: Vec<Zonotope>,
}

fn step_model(run: &Run, step: &SessionStep) -> StepModel {
    let cfg = &run.spec.config;
    let x_op = step.plan.x_op;
    let u_op = cfg.operating_input;
    let model = discretize(&x_op, &u_op, cfg.step);
    let x_op_v = DVector::from_column_slice(x_op.as_slice());
    let delta = step.state.translate(&-&x_op_v);
    let input = ErrorBoundInput {
        delta_set: &delta,
        x_op: &x_op,
        u_op: &u_op,
        limits: cfg.input_set(),
        model: &model,
        step: cfg.step,
        horizon: cfg.horizon,
        mode: run.mode,
    };
    let recomputed = estimate(&input);
    let bounds: Vec<State> = step
        .plan
        .qp
        .model_error_sets()
        .iter()
        .map(|l| {
            let g = l.generators();
            assert_eq!((g.nrows(), g.ncols()), (3, 3), "L is a 3 × 3 box");
            State::new(g[(0, 0)], g[(1, 1)], g[(2, 2)])
        })
        .collect();
    assert_eq!(bounds.len(), cfg.horizon + 1);
    for (a, b) in bounds.iter().zip(&recomputed) {
        assert!(
            (a - b).amax() <= 1e-15,
            "plan's L {a:?} differs from Algorithm 1 recomputed {b:?}"
        );
    }
    let mut reach: Vec<Zonotope> = reachable_estimates(&input, &bounds)
        .iter()
        .map(|t| t.translate(&x_op_v))
        .collect();
    reach[0] = step.state.clone();
    StepModel {
        x_op,
        u_op,
        model,
        bounds,
        reach,
    }
}

// ---------------------------------------------------------------------------------------
// One-step linearisation error
// ---------------------------------------------------------------------------------------

/// The worst sample of a one-step check.
#[derive(Debug, Clone, Default)]
struct Worst {
    ratio: f64,
    at: String,
}

impl Worst {
    fn offer(&mut self, ratio: f64, at: impl FnOnce() -> String) {
        if ratio > self.ratio {
            self.ratio = ratio;
            self.at = at();
        }
    }
}

#[derive(Debug, Default)]
struct OneStepReport {
    samples: usize,
    /// Samples whose error leaves the box L: |e_x| > L_x, |e_y| > L_y, or
    /// |e_θ| > L_θ + `THETA_ROUNDING`.
    outside: usize,
    /// max over samples of max(|e_x|/L_x, |e_y|/L_y), model as the mode defines it.
    worst: Worst,
    /// The same ratio with the drift h f(x*, u*) added to the model (thesis mode: for
    /// information; in sound mode the model already has it).
    worst_with_drift: Worst,
    /// Per horizon index j: max ratio.
    by_j: Vec<f64>,
    /// Per step k: max ratio for j = 0 (the bound L_k the applied input relies on).
    by_k: Vec<f64>,
    /// max |e_θ| (the θ row is linear: should be rounding only).
    max_theta_error: f64,
}

/// Samples states of T̃_{k+j} (X_k for j = 0) and inputs of U at every step k of `run` and
/// compares the exact flow with the model x* + A(x − x*) + B du (+ drift in sound mode).
fn one_step_check(run: &Run, rng: &mut ChaCha8Rng) -> OneStepReport {
    let cfg = &run.spec.config;
    let (h, limits) = (cfg.step, cfg.input_limits);
    let with_drift = run.mode.keeps_drift();
    let u_box = limits_box(limits);
    let corners = corners(&u_box);
    let mut rep = OneStepReport {
        by_j: vec![0.0; cfg.horizon + 1],
        ..OneStepReport::default()
    };
    for step in &run.steps {
        let sm = step_model(run, step);
        rep.by_k.push(0.0);
        for (j, (set, bound)) in sm.reach.iter().zip(&sm.bounds).enumerate() {
            assert!(bound[0] > 0.0 && bound[1] > 0.0, "degenerate L {bound:?}");
            let sampler = Sampler::new(set);
            let eval = |x: &State, du: &Input, rep: &mut OneStepReport| {
                let exact = flow(x, &(sm.u_op + du), h);
                let model = sm.model.step(&(x - sm.x_op), du, with_drift) + sm.x_op;
                let e = exact - model;
                let e_alt = if with_drift { e } else { e - sm.model.drift };
                rep.samples += 1;
                if e[0].abs() > bound[0]
                    || e[1].abs() > bound[1]
                    || e[2].abs() > bound[2] + THETA_ROUNDING
                {
                    rep.outside += 1;
                }
                rep.max_theta_error = rep.max_theta_error.max(e[2].abs());
                let ratio = (e[0].abs() / bound[0]).max(e[1].abs() / bound[1]);
                let ratio_alt = (e_alt[0].abs() / bound[0]).max(e_alt[1].abs() / bound[1]);
                rep.by_j[j] = rep.by_j[j].max(ratio);
                if j == 0 {
                    let last = rep.by_k.len() - 1;
                    rep.by_k[last] = rep.by_k[last].max(ratio);
                }
                let name = run.scenario.name;
                rep.worst.offer(ratio, || {
                    format!(
                        "{name} k={} j={j} x={:?} du={:?} error={:?} L={:?}",
                        step.k,
                        x.as_slice(),
                        du.as_slice(),
                        e.as_slice(),
                        bound.as_slice()
                    )
                });
                rep.worst_with_drift.offer(ratio_alt, || {
                    format!(
                        "{name} k={} j={j} x={:?} du={:?} error={:?} L={:?}",
                        step.k,
                        x.as_slice(),
                        du.as_slice(),
                        e_alt.as_slice(),
                        bound.as_slice()
                    )
                });
            };
            for xi in vertex_coefficients(&sampler.columns, rng) {
                let x = sampler.at(&xi);
                for du in &corners {
                    eval(&x, du, &mut rep);
                }
            }
            for _ in 0..RANDOM_SAMPLES {
                let xi = uniform_coefficients(sampler.columns.len(), rng);
                let x = sampler.at(&xi);
                let du = random_in_box(&u_box, rng);
                eval(&x, &du, &mut rep);
            }
        }
    }
    rep
}

// ---------------------------------------------------------------------------------------
// Tube containment
// ---------------------------------------------------------------------------------------

/// Drives samples of X_k with the planned inputs through the exact flow and checks each
/// x_j ∈ X_{k+j} (`plan.qp.predicted[j]`), at every step of `run`. With `exact`, points
/// without a certificate go to the LP, and at the named steps the vertices and the first
/// `LP_RANDOM_SAMPLES` random starts are also checked with the LP; without it no LP is
/// solved and only points outside the interval hull count as outside.
fn tube_check(run: &Run, rng: &mut ChaCha8Rng, exact: bool) -> TubeReport {
    let h = run.spec.config.step;
    let named = named_steps(run.steps.len());
    let mut rep = TubeReport::default();
    for step in &run.steps {
        let qp = &step.plan.qp;
        let (Some(controls), Some(predicted)) = (&qp.controls, &qp.predicted) else {
            rep.skipped.push(step.k);
            continue;
        };
        assert_eq!(qp.outcome, SolveOutcome::Optimal);
        let m0 = step.state.num_generators();
        let tube = PlannedTube {
            label: format!("{} k={}", run.scenario.name, step.k),
            state: &step.state,
            controls,
            sets: predicted
                .iter()
                .map(|z| PreparedSet::leading(z.clone(), m0))
                .collect(),
            h,
        };
        let columns = Sampler::new(&step.state).columns;
        let mut starts = vertex_coefficients(&columns, rng);
        let n_vertices = starts.len();
        starts.extend((0..RANDOM_SAMPLES).map(|_| uniform_coefficients(m0, rng)));
        let cross = if exact && named.contains(&step.k) {
            n_vertices + LP_RANDOM_SAMPLES
        } else {
            0
        };
        tube.check(&mut rep, &starts, cross, exact);
    }
    rep
}

// ---------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------

/// The reference solution itself: `flow` against classical RK4 with 400 sub-steps.
#[test]
fn exact_flow_matches_rk4() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0001);
    let h = 0.1;
    let n = 400;
    let mut worst = 0.0f64;
    for i in 0..2_000 {
        let x = State::new(
            rng.random_range(-1.0..=1.0),
            rng.random_range(-1.0..=1.0),
            rng.random_range(-PI..=PI),
        );
        let w = match i % 4 {
            0 => 0.0,
            1 => rng.random_range(-1e-6..=1e-6),
            _ => rng.random_range(-FRAC_PI_4..=FRAC_PI_4),
        };
        let u = Input::new(rng.random_range(0.0..=1.05), w);
        let dt = h / n as f64;
        let mut y = x;
        for _ in 0..n {
            let k1 = dynamics(&y, &u);
            let k2 = dynamics(&(y + 0.5 * dt * k1), &u);
            let k3 = dynamics(&(y + 0.5 * dt * k2), &u);
            let k4 = dynamics(&(y + dt * k3), &u);
            y += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        worst = worst.max((flow(&x, &u, h) - y).amax());
    }
    println!("flow vs RK4 (2000 samples): max |difference| = {worst:.3e}");
    assert!(worst < 1e-12, "flow differs from RK4 by {worst:e}");
}

/// Test 1: in sound mode the exact one-step error lies in L_{k+j} for states of T̃_{k+j}
/// (X_k for j = 0) and every input of U, at every step of every scenario.
#[test]
fn sound_one_step_error_inside_l() {
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0010);
    let mut total = 0;
    let mut overall = Worst::default();
    for run in runs(ErrorBoundMode::Sound) {
        let rep = one_step_check(run, &mut rng);
        println!(
            "[sound one-step] {:>9}: {} samples over {} steps × j=0..{}, outside L: {}, \
             max |e|/L = {:.4} (by j: {:?}), max |e_θ| = {:.1e}",
            run.scenario.name,
            rep.samples,
            run.steps.len(),
            run.spec.config.horizon,
            rep.outside,
            rep.worst.ratio,
            rep.by_j
                .iter()
                .map(|r| (r * 1e4).round() / 1e4)
                .collect::<Vec<_>>(),
            rep.max_theta_error
        );
        println!("    worst sample: {}", rep.worst.at);
        assert!(
            rep.outside == 0 && rep.worst.ratio <= 1.0,
            "{}: {} samples leave L; worst ratio {} at {}",
            run.scenario.name,
            rep.outside,
            rep.worst.ratio,
            rep.worst.at
        );
        assert!(rep.samples >= 10_000 * run.steps.len());
        total += rep.samples;
        if rep.worst.ratio > overall.ratio {
            overall = rep.worst.clone();
        }
    }
    println!(
        "[sound one-step] total {total} samples, all inside L; overall max |e|/L = {:.4} ({:.2} s)",
        overall.ratio,
        started.elapsed().as_secs_f64()
    );
}

/// Test 2: in sound mode every sampled start in X_k, driven by the planned inputs through
/// the exact flow, stays in the predicted sets X_{k+j}, j = 0..N, at every step.
#[test]
fn sound_planned_tube_contains_exact_trajectories() {
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0020);
    for run in runs(ErrorBoundMode::Sound) {
        let rep = tube_check(run, &mut rng, true);
        println!(
            "[sound tube] {:>9} (j = 0..{}): {}; steps without a plan {:?}",
            run.scenario.name,
            run.spec.config.horizon,
            rep.summary(),
            rep.skipped
        );
        // Every step of the three sound closed loops has a plan (measured: none infeasible),
        // so every step is checked, each with all its vertex starts and RANDOM_SAMPLES more.
        assert_eq!(
            rep.skipped,
            Vec::<usize>::new(),
            "{}: steps without a plan, not checked",
            run.scenario.name
        );
        assert_eq!(rep.steps, run.steps.len());
        assert!(
            rep.min_per_step() >= RANDOM_SAMPLES + 8,
            "{}: a step had only {} trajectories",
            run.scenario.name,
            rep.min_per_step()
        );
        rep.assert_all_inside(&format!("{}: the predicted tube", run.scenario.name));
    }
    println!(
        "[sound tube] done in {:.2} s",
        started.elapsed().as_secs_f64()
    );
}

/// Test 3: the `thesis` mode is not a valid bound: some sampled one-step error leaves L.
#[test]
fn thesis_mode_is_not_sound() {
    let started = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0030);
    let mut overall = Worst::default();
    let mut tube_outside = Vec::new();
    for run in runs(ErrorBoundMode::Thesis) {
        let rep = one_step_check(run, &mut rng);
        println!(
            "[thesis one-step] {:>9}: {} samples, {} outside L ({:.1} %), max |e|/L = {:.3} \
             (by j: {:?}); if the model kept the drift: max {:.3}",
            run.scenario.name,
            rep.samples,
            rep.outside,
            100.0 * rep.outside as f64 / rep.samples as f64,
            rep.worst.ratio,
            rep.by_j
                .iter()
                .map(|r| (r * 1e3).round() / 1e3)
                .collect::<Vec<_>>(),
            rep.worst_with_drift.ratio
        );
        println!(
            "    max |e|/L_k (j = 0) at k = {:?}: {:?}",
            named_steps(rep.by_k.len()),
            named_steps(rep.by_k.len())
                .iter()
                .map(|&k| (rep.by_k[k] * 1e3).round() / 1e3)
                .collect::<Vec<_>>()
        );
        println!("    worst sample: {}", rep.worst.at);
        println!("    worst with drift: {}", rep.worst_with_drift.at);
        assert!(
            rep.worst.ratio > 1.0,
            "{}: expected the thesis bound to be exceeded",
            run.scenario.name
        );
        if rep.worst.ratio > overall.ratio {
            overall = rep.worst.clone();
        }
        // The thesis-mode tube against exact trajectories. No LP: the points outside the
        // interval hull are certainly outside; the rest are not decided.
        let tube = tube_check(run, &mut rng, false);
        println!(
            "    thesis tube: {} of {} points certainly outside the predicted set (outside \
             its interval hull), {} undecided, steps without a plan {:?}; first: {}",
            tube.outside_hull,
            tube.points,
            tube.undecided,
            tube.skipped,
            tube.first_outside.as_deref().unwrap_or_default()
        );
        tube_outside.push((run.scenario.name, tube.outside_hull, tube.points));
    }
    println!(
        "[thesis one-step] overall max |e|/L = {:.3} — the thesis mode is not a bound ({:.2} s)",
        overall.ratio,
        started.elapsed().as_secs_f64()
    );
    // The thesis mode is not a valid bound on the tube either: exact trajectories driven by
    // its plans leave its predicted sets (outside their interval hulls, so certainly).
    println!("[thesis tube] (scenario, points outside the hull, points): {tube_outside:?}");
    for (name, outside, points) in &tube_outside {
        assert!(
            *outside > 0,
            "{name}: no exact trajectory left the thesis-mode tube ({points} points)"
        );
    }
}

/// Test 4: both modes keep every X_k (and every predicted X_{k+j}) clear of the wall.
#[test]
fn closed_loop_is_safe_in_both_modes() {
    for mode in [ErrorBoundMode::Sound, ErrorBoundMode::Thesis] {
        for run in runs(mode) {
            let x_max = run.scenario.x_max;
            let m = &run.outcome.metrics;
            assert!(run.outcome.completed);
            assert_eq!(run.steps.len(), run.spec.steps());
            assert_eq!(m.steps, run.spec.steps());
            assert_eq!(
                m.violations,
                0,
                "{} ({}): violations",
                run.scenario.name,
                mode.as_str()
            );
            let sets = run
                .steps
                .iter()
                .map(|s| &s.state)
                .chain(std::iter::once(&run.outcome.final_state));
            let mut min_clear = f64::INFINITY;
            for (k, set) in sets.enumerate() {
                let (_, hi) = set.interval_hull();
                let clear = x_max - hi[0];
                assert!(
                    clear >= 0.0,
                    "{} ({}): X_{k} reaches x = {} beyond the wall {x_max}",
                    run.scenario.name,
                    mode.as_str(),
                    hi[0]
                );
                min_clear = min_clear.min(clear);
            }
            let mut min_pred_clear = f64::INFINITY;
            for step in &run.steps {
                for (j, z) in step.plan.qp.predicted.iter().flatten().enumerate() {
                    let clear = x_max - z.interval_hull().1[0];
                    assert!(
                        clear >= 0.0,
                        "{} ({}): predicted X_{{{}+{j}}} crosses the wall by {}",
                        run.scenario.name,
                        mode.as_str(),
                        step.k,
                        -clear
                    );
                    min_pred_clear = min_pred_clear.min(clear);
                }
            }
            println!(
                "[safety] {:>9} ({:>6}): K = {}, violations 0, infeasible {}, min clearance of \
                 X_k {:.5} m (metrics {:.5}), of predicted sets {:.2e} m, e_p {:.5} at k = {}",
                run.scenario.name,
                mode.as_str(),
                m.steps,
                m.infeasible_steps,
                min_clear,
                m.min_clearance.unwrap_or(f64::NAN),
                min_pred_clear,
                m.min_position_error,
                m.min_error_step
            );
        }
    }
}
