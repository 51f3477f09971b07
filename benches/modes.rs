//! Time per control step of the error-bound modes (issue: `tight` within 2.5× of `sound`):
//! whole closed-loop sessions of Chapter 6 scenarios, divided by their step count in the
//! report, plus one warm-started `tight` plan step against one `sound` plan step; each with
//! both QP solvers (`active_set`, which `auto` picks at these horizons, and `clarabel`).

use std::ops::ControlFlow;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use zonoplan::api::json::{ConfigJson, SessionRequestJson};
use zonoplan::core::planner::Planner;
use zonoplan::core::session::run_session;
use zonoplan::service::request::SessionRequest;

const SOLVERS: [&str; 2] = ["active_set", "clarabel"];

fn session(scenario: &str, mode: &str, solver: &str) -> SessionRequest {
    SessionRequest::from_json(SessionRequestJson {
        scenario: Some(scenario.into()),
        config: Some(ConfigJson {
            error_bound: Some(mode.into()),
            qp_solver: Some(solver.into()),
            ..ConfigJson::default()
        }),
        ..SessionRequestJson::default()
    })
    .expect("valid preset")
}

fn sessions(c: &mut Criterion) {
    let mut group = c.benchmark_group("session_by_mode");
    group.sample_size(30);
    for scenario in ["default", "wall-0.15", "horizon6-wall-0.15"] {
        for mode in ["sound", "tight", "thesis"] {
            for solver in SOLVERS {
                let req = session(scenario, mode, solver);
                let id = BenchmarkId::new(format!("{mode}/{solver}"), scenario);
                group.bench_with_input(id, &req, |b, req| {
                    b.iter(|| {
                        run_session(&req.spec, Default::default(), |_| ControlFlow::Continue(()))
                            .metrics
                            .qp_solves
                    })
                });
            }
        }
    }
    group.finish();
}

/// One plan step in the middle of the default run, warm-started as a session would be.
fn plan_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan_step_by_mode");
    for (mode, solver) in ["sound", "tight"]
        .into_iter()
        .flat_map(|m| SOLVERS.map(|s| (m, s)))
    {
        let req = session("default", mode, solver);
        // Run ten steps to reach a representative state and warm start.
        let mut state = None;
        let mut warm = None;
        run_session(&req.spec, Default::default(), |step| {
            if step.k == 10 {
                state = Some(step.state.clone());
                warm = step.plan.qp.controls.clone();
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        });
        let (state, warm) = (state.expect("step 10"), warm.expect("a plan at step 10"));
        let cfg = req.spec.config.clone();
        let mut planner = Planner::new(cfg, req.spec.reference, req.spec.walls, Default::default());
        let x_op = planner.operating_state(&state, None);
        let id = BenchmarkId::new(format!("{mode}/{solver}"), "default k=10");
        group.bench_function(id, |b| {
            b.iter(|| {
                planner.set_warm_start(Some(warm.clone()));
                planner.plan(&state, &x_op).qp_solves
            })
        });
    }
    group.finish();
}

criterion_group!(benches, sessions, plan_steps);
criterion_main!(benches);
