//! Performance of one MPC control step and of a whole session (see BENCHMARKS.md).
//!
//! Scenario (thesis Table 6.1): X_0 = (0.01·I3, [0, 0, 2π/5]), x* = its centre,
//! p_ref = [0.15, 2], wall x ≤ 0.22, `PlannerConfig::default()` with error bound `sound`
//! and the horizon N varied. With the wall, the sound step is infeasible from N = 7 on (the
//! tightening r_N outgrows the room), so the `_nowall` groups repeat the measurement on the
//! same QP without the wall row, which is feasible at every N.
//!
//! Benchmarks (`{,_nowall}` = with the default wall / without a wall):
//! - `warm{,_nowall}/plan/N`: `Planner::plan` with the planner (and so its Clarabel solver)
//!   reused, as in a session: Algorithm 1 + QP assembly + `update_A/q/b` + solve + result
//!   building.
//! - `warm{,_nowall}/update_solve/N`: `update_A` + `update_q` + `update_b` + `solve()` on the
//!   identical QP built by [`QpReplica`], i.e. all the Clarabel work of a warm plan step.
//! - `warm{,_nowall}/solve/N`: only `solver.solve()` on that QP.
//!   [`QpReplica`] assembles it with `Mpc::solve`'s own `QpLayout::assemble`; start-up
//!   checks that it gives the planner's status, iteration count and first input.
//! - `cold/plan/N`: the first step of a fresh planner, which builds the Clarabel solver.
//! - `parts/estimate/N`: Algorithm 1 (`error_bound::estimate`) alone.
//! - `parts/generators/N`: `mpc::predicted_generators` (5.70) alone.
//! - `session/{sound,thesis,tight}`: the 30-step default session (`run_session`, N = 4);
//!   `session/tight_intersect` the same with `measurement.update = intersect`.
//!
//! `cargo bench --bench plan_step` runs everything in about three minutes; a filter
//! (`cargo bench --bench plan_step -- 'warm/'`) runs a subset.

use std::f64::consts::PI;
use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Duration;

use clarabel::solver::{DefaultSolver, IPSolver, SolverStatus};
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use nalgebra::{DMatrix, DVector};

use zonoplan::core::config::{ErrorBoundMode, PlannerConfig, Walls};
use zonoplan::core::conic::classify;
use zonoplan::core::error_bound::{estimate, estimate_step, ErrorBoundInput};
use zonoplan::core::mpc::{predicted_generators, QpLayout, QpSettings, StepData, StepModel};
use zonoplan::core::planner::Planner;
use zonoplan::core::session::{run_session, MeasurementUpdate, SessionSpec};
use zonoplan::core::unicycle::{discretize, Input, State};
use zonoplan::core::zonotope::Zonotope;

const HORIZONS: [usize; 5] = [4, 8, 16, 32, 64];
const REFERENCE: [f64; 2] = [0.15, 2.0];
const WALL_X_MAX: f64 = 0.22;

/// With the default wall x ≤ 0.22, or without any wall.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Wall {
    Default,
    None,
}

impl Wall {
    fn x_max(self) -> Option<f64> {
        match self {
            Wall::Default => Some(WALL_X_MAX),
            Wall::None => None,
        }
    }

    fn walls(self) -> Walls {
        Walls::new(None, self.x_max(), None, None)
    }

    /// Suffix of the group name.
    fn tag(self) -> &'static str {
        match self {
            Wall::Default => "",
            Wall::None => "_nowall",
        }
    }
}

fn initial_state() -> Zonotope {
    Zonotope::new(
        DVector::from_vec(vec![0.0, 0.0, 2.0 * PI / 5.0]),
        DMatrix::from_diagonal_element(3, 3, 0.01),
    )
    .expect("3 x 3 generators")
}

fn config(horizon: usize, mode: ErrorBoundMode) -> PlannerConfig {
    PlannerConfig {
        horizon,
        error_bound: mode,
        ..PlannerConfig::default()
    }
}

/// x* = the state centre (`Linearization::Current`, the default).
fn operating_state(state: &Zonotope) -> State {
    let c = state.center();
    State::new(c[0], c[1], c[2])
}

fn session_spec(mode: ErrorBoundMode) -> SessionSpec {
    SessionSpec {
        initial_state: initial_state(),
        reference: REFERENCE,
        walls: Wall::Default.walls(),
        obstacles: vec![],
        path: None,
        config: config(4, mode),
        duration: 3.0,
        measurement_generators: DMatrix::from_diagonal_element(3, 3, 0.01),
        update: MeasurementUpdate::Replace,
        measurement_seed: 0,
        failure: None,
    }
}

/// The QP that `Mpc::solve` builds for one step (`QpLayout::assemble`, the planner's P, q,
/// A, b, cones and Clarabel settings) in a solver of its own, so that `solve()` can be timed
/// alone.
struct QpReplica {
    solver: DefaultSolver<f64>,
    a_nzval: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    /// Index of du_0 in z.
    u_offset: usize,
}

impl QpReplica {
    fn new(
        cfg: &PlannerConfig,
        wall: Wall,
        state: &Zonotope,
        x_op: &State,
        settings: &QpSettings,
    ) -> Self {
        let model = discretize(x_op, &cfg.operating_input, cfg.step);
        let model_error = estimate_step(cfg, state, x_op, &model, cfg.error_bound);
        let models = vec![StepModel::constant(&model, cfg.error_bound.keeps_drift()); cfg.horizon];
        let layout = QpLayout::new(
            cfg.horizon,
            &wall.walls().into(),
            cfg.weights,
            cfg.input_set(),
            settings.wall_margin,
        )
        .with_swept(cfg.swept_rows());
        let step = StepData {
            state,
            x_op,
            u_op: &cfg.operating_input,
            models: &models,
            model_error: &model_error,
            input_bounds: None,
            passive_bounds: None,
            passive_rooms: None,
            passive_flows: None,
            time: 0.0,
            step: cfg.step,
            expected: None,
            nominal: None,
        };
        let problem = layout.assemble(&step, &REFERENCE.into());
        let solver = layout
            .solver(
                &step,
                &problem,
                settings.clarabel().expect("valid settings"),
            )
            .expect("valid QP data");
        Self {
            solver,
            a_nzval: layout.a_matrix(&step, &problem).nzval,
            q: problem.q,
            b: problem.b,
            u_offset: layout.input_index(0),
        }
    }

    /// du_0 as the planner applies it (clamped to U) plus u*.
    fn first_control(&self, cfg: &PlannerConfig) -> [f64; 2] {
        let x = &self.solver.solution.x;
        let i = self.u_offset;
        let du = cfg.input_set().clamp(&Input::new(x[i], x[i + 1]));
        [
            du[0] + cfg.operating_input[0],
            du[1] + cfg.operating_input[1],
        ]
    }

    fn status(&self) -> SolverStatus {
        self.solver.solution.status
    }
}

/// Checks once that the replica is the planner's QP: same outcome, iteration count and
/// first input.
fn check_replica(n: usize, wall: Wall) {
    let cfg = config(n, ErrorBoundMode::Sound);
    let state = initial_state();
    let x_op = operating_state(&state);
    let mut planner = Planner::new(cfg.clone(), REFERENCE, wall.walls(), QpSettings::default());
    let step = planner.plan(&state, &x_op);
    let mut replica = QpReplica::new(&cfg, wall, &state, &x_op, &QpSettings::default());
    replica.solver.solve();
    assert_eq!(step.qp.outcome, classify(replica.status()), "N = {n}");
    assert_eq!(
        step.qp.iterations, replica.solver.solution.iterations,
        "N = {n}, {wall:?}: replica iterations differ from the planner's"
    );
    if let Some(controls) = step.qp.controls {
        let u0 = replica.first_control(&cfg);
        assert!(
            (controls[0][0] - u0[0]).abs() < 1e-12 && (controls[0][1] - u0[1]).abs() < 1e-12,
            "N = {n}, {wall:?}: replica input {u0:?} differs from the planner's {:?}",
            controls[0]
        );
    }
    eprintln!(
        "N = {n:2}{:8}: {:?} after {} Clarabel iterations ({} variables, {} rows)",
        wall.tag(),
        step.qp.outcome,
        step.qp.iterations,
        5 * n + 3,
        replica.b.len()
    );
}

/// For each N, side by side (so that the three run within seconds of each other on a
/// shared machine): the warm plan step, the Clarabel work it contains, and the bare solve.
fn bench_warm(c: &mut Criterion) {
    let state = initial_state();
    let x_op = operating_state(&state);
    for wall in [Wall::Default, Wall::None] {
        let mut group = c.benchmark_group(format!("warm{}", wall.tag()));
        for &n in &HORIZONS {
            check_replica(n, wall);
            let cfg = config(n, ErrorBoundMode::Sound);
            let mut planner =
                Planner::new(cfg.clone(), REFERENCE, wall.walls(), QpSettings::default());
            // The first call builds the solver; every timed call updates and re-solves it.
            planner.plan(&state, &x_op);
            group.bench_with_input(BenchmarkId::new("plan", n), &n, |b, _| {
                b.iter(|| planner.plan(black_box(&state), black_box(&x_op)))
            });

            let mut replica = QpReplica::new(&cfg, wall, &state, &x_op, &QpSettings::default());
            group.bench_with_input(BenchmarkId::new("update_solve", n), &n, |b, _| {
                b.iter(|| {
                    let QpReplica {
                        solver,
                        a_nzval,
                        q,
                        b,
                        ..
                    } = &mut replica;
                    solver.update_A(&*a_nzval).expect("same pattern");
                    solver.update_q(&*q).expect("same length");
                    solver.update_b(&*b).expect("same length");
                    solver.solve();
                })
            });

            let mut replica = QpReplica::new(&cfg, wall, &state, &x_op, &QpSettings::default());
            group.bench_with_input(BenchmarkId::new("solve", n), &n, |b, _| {
                b.iter(|| replica.solver.solve())
            });
        }
        group.finish();
    }
}

/// The first step of a fresh planner: builds the Clarabel solver (`DefaultSolver::new`:
/// equilibration, KKT assembly, AMD ordering, symbolic factorisation) and solves once.
/// `Planner::new` runs in the untimed set-up.
fn bench_cold(c: &mut Criterion) {
    let state = initial_state();
    let x_op = operating_state(&state);
    let mut group = c.benchmark_group("cold");
    for n in [4, 64] {
        let cfg = config(n, ErrorBoundMode::Sound);
        group.bench_with_input(BenchmarkId::new("plan", n), &n, |b, _| {
            b.iter_batched(
                || {
                    Planner::new(
                        cfg.clone(),
                        REFERENCE,
                        Wall::Default.walls(),
                        QpSettings::default(),
                    )
                },
                |mut planner| {
                    let step = planner.plan(black_box(&state), black_box(&x_op));
                    (planner, step)
                },
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

fn bench_parts(c: &mut Criterion) {
    let state = initial_state();
    let x_op = operating_state(&state);
    let mut estimate_group = c.benchmark_group("parts/estimate");
    for &n in &HORIZONS {
        let cfg = config(n, ErrorBoundMode::Sound);
        let model = discretize(&x_op, &cfg.operating_input, cfg.step);
        let delta_set = state.translate(&-DVector::from_column_slice(x_op.as_slice()));
        let input = ErrorBoundInput {
            delta_set: &delta_set,
            x_op: &x_op,
            u_op: &cfg.operating_input,
            limits: cfg.input_set(),
            model: &model,
            step: cfg.step,
            horizon: n,
            mode: cfg.error_bound,
        };
        estimate_group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| estimate(black_box(&input)))
        });
    }
    estimate_group.finish();

    let mut group = c.benchmark_group("parts/generators");
    for &n in &HORIZONS {
        let cfg = config(n, ErrorBoundMode::Sound);
        let model = discretize(&x_op, &cfg.operating_input, cfg.step);
        let half_widths = estimate_step(&cfg, &state, &x_op, &model, cfg.error_bound);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                predicted_generators(
                    black_box(state.generators()),
                    black_box(&model.a),
                    black_box(&half_widths),
                )
            })
        });
    }
    group.finish();
}

fn bench_session(c: &mut Criterion) {
    let mut group = c.benchmark_group("session");
    // `tight` (now `PlannerConfig::default()`'s mode, about 2 QPs per step) for comparison.
    for mode in [
        ErrorBoundMode::Sound,
        ErrorBoundMode::Thesis,
        ErrorBoundMode::Tight,
    ] {
        let spec = session_spec(mode);
        let check = run_session(&spec, QpSettings::default(), |_| ControlFlow::Continue(()));
        assert_eq!(check.metrics.steps, 30);
        eprintln!(
            "session {}: {} steps, {} QPs, {} infeasible, e_p = {:.5} at t = {}",
            mode.as_str(),
            check.metrics.steps,
            check.metrics.qp_solves,
            check.metrics.infeasible_steps,
            check.metrics.min_position_error,
            check.metrics.min_error_step
        );
        group.bench_function(mode.as_str(), |b| {
            b.iter(|| {
                run_session(black_box(&spec), QpSettings::default(), |_| {
                    ControlFlow::Continue(())
                })
            })
        });
    }
    // The same `tight` session with the measurement intersection (Algorithm 2 line 8):
    // the difference is the prediction (5.72), the CCG intersection and its enclosure.
    let mut spec = session_spec(ErrorBoundMode::Tight);
    spec.update = MeasurementUpdate::Intersect;
    spec.measurement_seed = 1;
    let check = run_session(&spec, QpSettings::default(), |_| ControlFlow::Continue(()));
    assert_eq!(check.metrics.estimate_misses, 0);
    group.bench_function("tight_intersect", |b| {
        b.iter(|| {
            run_session(black_box(&spec), QpSettings::default(), |_| {
                ControlFlow::Continue(())
            })
        })
    });
    group.finish();
}

/// Short runs: the whole bench takes about three minutes on a 2-core machine.
fn short() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_millis(1500))
        .sample_size(50)
}

criterion_group! {
    name = benches;
    config = short();
    targets = bench_warm, bench_cold, bench_parts, bench_session
}
criterion_main!(benches);
