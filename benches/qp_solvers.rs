//! The QP solvers side by side in one run (issue 11; BENCHMARKS.md, "QP solvers side by
//! side"): every benchmark is timed with `clarabel`, `active_set` and `riccati`, one after
//! the other within seconds, so that a shared machine's load hits them alike.
//!
//! Scenario (as `benches/plan_step.rs`, thesis Table 6.1): X_0 = (0.01·I3, [0, 0, 2π/5]),
//! x* = its centre, p_ref = [0.15, 2], wall x ≤ 0.22, `PlannerConfig::default()`.
//!
//! - `warm/{solver}/N`: `Planner::plan` with the planner reused (warm), `sound`, default
//!   wall. The QP is infeasible from N = 7 on (the tightening outgrows the room), so these
//!   time infeasibility detection at N ≥ 8.
//! - `warm_nowall/{solver}/N`: the same without the wall: feasible at every N, the cost of
//!   a long horizon; also at N = 24, 40, 48, 56, where the solvers cross over.
//! - `tight_step/{solver}/4`: one warm-started `tight` plan step of the default session at
//!   k = 10 (two QPs), as `benches/modes.rs` times it.
//! - `obstacles/{solver}/N{n}/M`: a warm `tight` plan step among M = 0, 8, 32 squares beside
//!   the way (the setting of `benches/obstacles.rs`), N = 4, 16, 32, 48, 64: each obstacle adds one
//!   row per predicted step, which is what `auto` weighs besides N.
//! - `session/{solver}`: the 30-step default session (`tight`, N = 4, `run_session`).
//! - `stateless/{solver}`: `PlannerService::plan` of the load test's request (default
//!   scenario state, `tight`, N = 4, no warm start: a fresh planner and the six-QP first-step
//!   schedule): the compute of one stateless `POST /v1/plan`.
//!
//! Before timing, each case is checked: both solvers give the same status, first inputs
//! within 1e-6, and the active-set runs really ran the active-set method (no fallback).
//!
//! `cargo bench --bench qp_solvers -- --warm-up-time 1 --measurement-time 3` takes about
//! five minutes.

use std::f64::consts::PI;
use std::hint::black_box;
use std::ops::ControlFlow;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DMatrix, DVector};

use zonoplan::core::config::{ErrorBoundMode, InputLimits, PlannerConfig, QpSolverKind, Walls};
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::planner::{PlanStep, Planner};
use zonoplan::core::session::{run_session, MeasurementUpdate, SessionSpec};
use zonoplan::core::tight::shift_plan;
use zonoplan::core::unicycle::{Input, State};
use zonoplan::core::world::World;
use zonoplan::core::zonotope::Zonotope;
use zonoplan::service::request::PlanRequest;
use zonoplan::service::PlannerService;

#[path = "common/squares.rs"]
mod squares;
use squares::squares;

const SOLVERS: [QpSolverKind; 3] = [
    QpSolverKind::Clarabel,
    QpSolverKind::ActiveSet,
    QpSolverKind::Riccati,
];
const HORIZONS: [usize; 6] = [4, 8, 16, 24, 32, 64];
/// The no-wall step also at 24 and between 32 and 64, where the solvers cross over
/// (`auto`'s rule).
const NOWALL_HORIZONS: [usize; 9] = [4, 8, 16, 24, 32, 40, 48, 56, 64];
const REFERENCE: [f64; 2] = [0.15, 2.0];
const WALL_X_MAX: f64 = 0.22;

fn initial_state() -> Zonotope {
    Zonotope::new(
        DVector::from_vec(vec![0.0, 0.0, 2.0 * PI / 5.0]),
        DMatrix::from_diagonal_element(3, 3, 0.01),
    )
    .expect("3 x 3 generators")
}

fn walls(with_wall: bool) -> Walls {
    Walls::new(None, with_wall.then_some(WALL_X_MAX), None, None)
}

fn config(horizon: usize, mode: ErrorBoundMode, solver: QpSolverKind) -> PlannerConfig {
    PlannerConfig {
        horizon,
        error_bound: mode,
        qp_solver: solver,
        ..PlannerConfig::default()
    }
}

fn centre(state: &Zonotope) -> State {
    let c = state.center();
    State::new(c[0], c[1], c[2])
}

/// The first inputs of two plans agree to 1e-6 (or neither has one), with the same status.
fn assert_same(what: &str, a: &PlanStep, b: &PlanStep) {
    assert_eq!(a.qp.outcome, b.qp.outcome, "{what}: statuses differ");
    match (&a.qp.controls, &b.qp.controls) {
        (Some(x), Some(y)) => {
            let d = (x[0] - y[0]).abs().max();
            assert!(d <= 1e-6, "{what}: first inputs differ by {d:e}");
        }
        (None, None) => {}
        _ => panic!("{what}: one plan has inputs, the other none"),
    }
}

/// The step ran on `kind` with no fallback.
fn assert_ran(what: &str, step: &PlanStep, kind: QpSolverKind) {
    assert_eq!(step.qp_counts.fallbacks, 0, "{what}: fell back");
    assert_eq!(
        step.qp_counts.by(kind),
        u64::from(step.qp_solves),
        "{what}: not every QP ran on {}",
        kind.as_str()
    );
}

/// The first plans of the solvers (`SOLVERS` order) agree with Clarabel's, and each ran on
/// its own solver only; prints what they were.
fn assert_pair(what: &str, first: &[PlanStep]) {
    for other in &first[1..] {
        assert_same(what, &first[0], other);
    }
    for (step, kind) in first.iter().zip(SOLVERS) {
        assert_ran(what, step, kind);
    }
    eprintln!(
        "{what}: {:?}, {} QPs; iterations clarabel {}, active_set {}, riccati {}",
        first[0].qp.outcome,
        first[0].qp_solves,
        first[0].total_iterations,
        first[1].total_iterations,
        first[2].total_iterations
    );
}

fn bench_warm(c: &mut Criterion) {
    let state = initial_state();
    let x_op = centre(&state);
    for with_wall in [true, false] {
        let name = if with_wall { "warm" } else { "warm_nowall" };
        let mut group = c.benchmark_group(name);
        let horizons: &[usize] = if with_wall {
            &HORIZONS
        } else {
            &NOWALL_HORIZONS
        };
        for &n in horizons {
            let mut planners: Vec<Planner> = SOLVERS
                .iter()
                .map(|&kind| {
                    Planner::new(
                        config(n, ErrorBoundMode::Sound, kind),
                        REFERENCE,
                        walls(with_wall),
                        QpSettings::default(),
                    )
                })
                .collect();
            // The first plan builds the solvers; the timed ones reuse them.
            let first: Vec<PlanStep> = planners.iter_mut().map(|p| p.plan(&state, &x_op)).collect();
            let what = format!("{name} N = {n}");
            assert_pair(&what, &first);
            for (planner, kind) in planners.iter_mut().zip(SOLVERS) {
                group.bench_with_input(BenchmarkId::new(kind.as_str(), n), &n, |b, _| {
                    b.iter(|| planner.plan(black_box(&state), black_box(&x_op)))
                });
            }
        }
        group.finish();
    }
}

fn bench_obstacles(c: &mut Criterion) {
    let state = initial_state();
    let x_op = centre(&state);
    let mut group = c.benchmark_group("obstacles");
    // Steps of up to 15 ms at N = 64: 20 samples keep the group near two minutes.
    group.sample_size(20);
    for n in [4, 16, 32, 48, 64] {
        for count in [0, 8, 32] {
            // The obstacle presets' vehicle: u* = 0, dv_max = 0.3 m/s.
            let cfg = |kind| PlannerConfig {
                operating_input: Input::new(0.0, 0.0),
                input_limits: InputLimits {
                    dv_max: 0.3,
                    dw_max: PI / 4.0,
                },
                ..config(n, ErrorBoundMode::Tight, kind)
            };
            let mut planners: Vec<Planner> = SOLVERS
                .iter()
                .map(|&kind| {
                    let world = World::new(Walls::default(), squares(count));
                    Planner::new(cfg(kind), REFERENCE, world, QpSettings::default())
                })
                .collect();
            let what = format!("obstacles N = {n}, M = {count}");
            let first: Vec<PlanStep> = planners.iter_mut().map(|p| p.plan(&state, &x_op)).collect();
            assert_eq!(first[0].outcome(), SolveOutcome::Optimal, "{what}");
            for other in &first[1..] {
                assert_same(&what, &first[0], other);
            }
            let warm = shift_plan(first[0].qp.controls.as_deref().expect("a plan"));
            for (planner, kind) in planners.iter_mut().zip(SOLVERS) {
                planner.set_warm_start(Some(warm.clone()));
                let step = planner.plan(&state, &x_op);
                assert_ran(&what, &step, kind);
                let id = BenchmarkId::new(format!("{}/N{n}", kind.as_str()), count);
                group.bench_with_input(id, &count, |b, _| {
                    b.iter(|| {
                        planner.set_warm_start(Some(warm.clone()));
                        planner.plan(black_box(&state), black_box(&x_op))
                    })
                });
            }
        }
    }
    group.finish();
}

fn session_spec(solver: QpSolverKind) -> SessionSpec {
    SessionSpec {
        initial_state: initial_state(),
        reference: REFERENCE,
        walls: walls(true),
        obstacles: vec![],
        path: None,
        config: config(4, ErrorBoundMode::Tight, solver),
        duration: 3.0,
        measurement_generators: DMatrix::from_diagonal_element(3, 3, 0.01),
        update: MeasurementUpdate::Replace,
        measurement_seed: 0,
        failure: None,
    }
}

/// The set and the warm start of step k = 10 of the default `tight` session (Clarabel's).
fn step_ten() -> (Zonotope, Vec<Input>) {
    let (mut state, mut warm) = (None, None);
    run_session(
        &session_spec(QpSolverKind::Clarabel),
        QpSettings::default(),
        |step| {
            if step.k == 10 {
                state = Some(step.state.clone());
                warm = step.plan.qp.controls.clone();
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        },
    );
    (state.expect("step 10"), warm.expect("a plan at step 10"))
}

fn bench_tight_step(c: &mut Criterion) {
    let (state, warm) = step_ten();
    let x_op = centre(&state);
    let mut group = c.benchmark_group("tight_step");
    let mut planners: Vec<Planner> = SOLVERS
        .iter()
        .map(|&kind| {
            Planner::new(
                config(4, ErrorBoundMode::Tight, kind),
                REFERENCE,
                walls(true),
                QpSettings::default(),
            )
        })
        .collect();
    let first: Vec<PlanStep> = planners
        .iter_mut()
        .map(|p| {
            p.set_warm_start(Some(warm.clone()));
            p.plan(&state, &x_op)
        })
        .collect();
    assert_pair("tight step k = 10", &first);
    for (planner, kind) in planners.iter_mut().zip(SOLVERS) {
        group.bench_with_input(BenchmarkId::new(kind.as_str(), 4), &4, |b, _| {
            b.iter(|| {
                planner.set_warm_start(Some(warm.clone()));
                planner.plan(black_box(&state), black_box(&x_op))
            })
        });
    }
    group.finish();
}

fn bench_session(c: &mut Criterion) {
    let mut group = c.benchmark_group("session");
    let specs: Vec<SessionSpec> = SOLVERS.iter().map(|&k| session_spec(k)).collect();
    let runs: Vec<_> = specs
        .iter()
        .map(|s| run_session(s, QpSettings::default(), |_| ControlFlow::Continue(())))
        .collect();
    for (run, kind) in runs.iter().zip(SOLVERS) {
        let m = &run.metrics;
        assert_eq!(m.steps, 30);
        assert_eq!(
            m.qp_counts.fallbacks,
            0,
            "session {}: fell back",
            kind.as_str()
        );
        assert_eq!(m.qp_counts.by(kind), m.qp_solves as u64);
        eprintln!(
            "session {}: {} QPs, {} infeasible, e_p = {:.6} at t = {}",
            kind.as_str(),
            m.qp_solves,
            m.infeasible_steps,
            m.min_position_error,
            m.min_error_step
        );
    }
    for run in &runs[1..] {
        let (a, b) = (&runs[0].final_state, &run.final_state);
        let d = (a.center() - b.center()).amax();
        assert!(d <= 1e-6, "sessions end {d:e} m apart");
    }
    for (spec, kind) in specs.iter().zip(SOLVERS) {
        group.bench_function(kind.as_str(), |b| {
            b.iter(|| {
                run_session(black_box(spec), QpSettings::default(), |_| {
                    ControlFlow::Continue(())
                })
            })
        });
    }
    group.finish();
}

/// The load test's request with `config.qp_solver` set.
fn stateless_request(kind: QpSolverKind) -> PlanRequest {
    let mut wire = zonoplan::loadtest::default_plan_request();
    if let Some(config) = wire.config.as_mut() {
        config.qp_solver = Some(kind.as_str().into());
    }
    PlanRequest::try_from(wire).expect("a valid request")
}

fn bench_stateless(c: &mut Criterion) {
    let service = PlannerService::default();
    let mut group = c.benchmark_group("stateless");
    let requests: Vec<PlanRequest> = SOLVERS.iter().map(|&k| stateless_request(k)).collect();
    let first: Vec<PlanStep> = requests
        .iter()
        .map(|r| service.plan(r).expect("a plan"))
        .collect();
    assert_pair("stateless tight plan", &first);
    for (req, kind) in requests.iter().zip(SOLVERS) {
        group.bench_function(kind.as_str(), |b| b.iter(|| service.plan(black_box(req))));
    }
    group.finish();
}

criterion_group!(
    benches,
    bench_warm,
    bench_tight_step,
    bench_obstacles,
    bench_session,
    bench_stateless
);
criterion_main!(benches);
