//! The cost of obstacles in a plan step (see BENCHMARKS.md, "Obstacles"): one warm `tight`
//! plan step (`Planner::plan` with the planner reused and warm-started from its previous
//! plan, as in a session) among 0, 1, 8 and 32 polygons, at N = 4 and N = 16.
//!
//! Setting: the obstacle presets' vehicle (u* = 0, dv_max = 0.3 m/s, dω_max = π/4 rad/s),
//! X_k = (0.01·I3, [0, 0, 2π/5]), goal (0.15, 2). The polygons are 8 cm squares in two
//! columns beside the way (x ≤ −0.3 and x ≥ 0.45), so every step stays feasible and each
//! adds one QP row per predicted step that the solver must carry.
//!
//! `cargo bench --bench obstacles` (about a minute).

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DMatrix, DVector};

use zonoplan::core::config::{InputLimits, PlannerConfig, Walls};
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::planner::Planner;
use zonoplan::core::tight::shift_plan;
use zonoplan::core::unicycle::{Input, State};
use zonoplan::core::world::World;
use zonoplan::core::zonotope::Zonotope;

#[path = "common/squares.rs"]
mod squares;
use squares::squares;

const COUNTS: [usize; 4] = [0, 1, 8, 32];
const HORIZONS: [usize; 2] = [4, 16];

fn config(horizon: usize) -> PlannerConfig {
    PlannerConfig {
        horizon,
        operating_input: Input::new(0.0, 0.0),
        input_limits: InputLimits {
            dv_max: 0.3,
            dw_max: PI / 4.0,
        },
        ..PlannerConfig::default()
    }
}

fn bench_obstacles(c: &mut Criterion) {
    let state = Zonotope::new(
        DVector::from_vec(vec![0.0, 0.0, 2.0 * PI / 5.0]),
        DMatrix::from_diagonal_element(3, 3, 0.01),
    )
    .expect("3 x 3 generators");
    let x_op = State::new(0.0, 0.0, 2.0 * PI / 5.0);
    let mut group = c.benchmark_group("obstacles");
    for n in HORIZONS {
        for count in COUNTS {
            let world = World::new(Walls::default(), squares(count));
            let mut planner = Planner::new(config(n), [0.15, 2.0], world, QpSettings::default());
            // Reach the steady state once, and check that the step is a real plan.
            let first = planner.plan(&state, &x_op);
            assert_eq!(
                first.outcome(),
                SolveOutcome::Optimal,
                "N = {n}, {count} polygons"
            );
            let warm = shift_plan(first.qp.controls.as_deref().expect("a plan"));
            let id = BenchmarkId::new(format!("tight_plan/N{n}"), count);
            group.bench_with_input(id, &count, |b, _| {
                b.iter(|| {
                    planner.set_warm_start(Some(warm.clone()));
                    black_box(planner.plan(black_box(&state), &x_op))
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_obstacles);
criterion_main!(benches);
