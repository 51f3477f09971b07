//! Acceleration limits (issue 28 part 3, docs/acceleration-limits.md): rows on consecutive
//! inputs, the first against the last applied one. Every input a session applies keeps
//! them (its fallbacks included), the sets still contain the true states, and without the
//! limits the same sessions jump; a plan request's first input keeps them against its
//! `previous_input`; the condensed active-set method and Clarabel agree on the rows; bad
//! limits are 422 naming the field (gRPC INVALID_ARGUMENT).

use serde_json::{json, Value};

use zonoplan::core::config::{AccelerationLimits, QpSolverKind};
use zonoplan::core::session::{SessionOutcome, SessionStep};
use zonoplan::core::unicycle::Input;

use crate::support::http::{ok, post};
use crate::support::requests::{plan_request, scenario_request, serve_session};
use crate::support::TestServer;

/// acados' diff_drive example: a in [−1, 0.3] m/s², |α| ≤ 2.84 rad/s².
const LIMITS: AccelerationLimits = AccelerationLimits {
    linear: [-1.0, 0.3],
    angular: 2.84,
};
const TOL: f64 = 1e-9;

fn session(
    name: &str,
    limits: Option<AccelerationLimits>,
    solver: QpSolverKind,
) -> (Vec<SessionStep>, SessionOutcome, f64, Input) {
    let mut req = scenario_request(name, Some("tight"), None);
    req.spec.config.acceleration_limits = limits;
    req.spec.config.qp_solver = solver;
    let (steps, outcome) = serve_session(&req);
    (
        steps,
        outcome,
        req.spec.config.step,
        req.spec.config.operating_input,
    )
}

/// The largest breach (m/s² or rad/s² beyond the limit) of any applied input against the
/// one before it (u* before the first).
fn worst_breach(steps: &[SessionStep], h: f64, start: Input) -> f64 {
    let mut last = start;
    let mut worst = f64::NEG_INFINITY;
    for s in steps {
        let (dv, dw) = ((s.control[0] - last[0]) / h, (s.control[1] - last[1]) / h);
        worst = worst
            .max(LIMITS.linear[0] - dv)
            .max(dv - LIMITS.linear[1])
            .max(dw.abs() - LIMITS.angular);
        last = s.control;
    }
    worst
}

#[test]
fn every_applied_input_keeps_the_limits_and_the_sets_hold_the_truth() {
    for name in ["default", "slalom", "disc-field", "thin-wall", "crossing"] {
        let (steps, outcome, h, start) = session(name, Some(LIMITS), QpSolverKind::Auto);
        let m = &outcome.metrics;
        let breach = worst_breach(&steps, h, start);
        println!(
            "{name}: {} steps, {} infeasible, {} uncertified, worst breach {breach:.3e}, \
             e_p {:.4}, {} violations, {} estimate misses",
            m.steps,
            m.infeasible_steps,
            m.uncertified_steps,
            m.min_position_error,
            m.violations,
            m.estimate_misses
        );
        assert!(breach <= TOL / h, "{name}: {breach}");
        assert_eq!(m.violations, 0, "{name}");
        assert_eq!(m.estimate_misses, 0, "{name}");
    }
}

#[test]
fn without_the_limits_the_same_sessions_jump() {
    let (steps, _, h, start) = session("default", None, QpSolverKind::Auto);
    let breach = worst_breach(&steps, h, start);
    println!("default without limits: worst breach {breach:.3} m/s^2 or rad/s^2");
    // The thesis's first input jumps from u* = 0.05 m/s to about 1 m/s within 0.1 s.
    assert!(breach > 5.0, "{breach}");
}

#[test]
fn the_active_set_method_and_clarabel_plan_the_same_limited_loops() {
    for name in ["default", "slalom"] {
        let (a, _, _, _) = session(name, Some(LIMITS), QpSolverKind::ActiveSet);
        let (c, _, _, _) = session(name, Some(LIMITS), QpSolverKind::Clarabel);
        assert_eq!(a.len(), c.len());
        let worst = a
            .iter()
            .zip(&c)
            .map(|(x, y)| (x.control - y.control).amax())
            .fold(0.0, f64::max);
        println!("{name}: active set vs Clarabel, largest input difference {worst:.2e}");
        assert!(worst < 1e-6, "{name}: {worst}");
    }
}

fn limited_plan(previous: Value) -> Value {
    let mut body = plan_request();
    body["config"]["acceleration_limits"] = json!({"linear": [-1.0, 0.3], "angular": 2.84});
    body["previous_input"] = previous;
    body
}

#[tokio::test]
async fn a_plan_keeps_its_first_input_within_reach_of_the_previous_one() {
    let server = TestServer::default().await;
    let prev = [0.5, 0.2];
    let reply = ok(&server, "/v1/plan", &limited_plan(json!(prev))).await;
    assert_eq!(reply["status"], "optimal", "{reply}");
    let h = 0.1;
    let mut last = prev;
    for u in reply["controls"].as_array().unwrap() {
        let u = [u[0].as_f64().unwrap(), u[1].as_f64().unwrap()];
        let (dv, dw) = ((u[0] - last[0]) / h, (u[1] - last[1]) / h);
        assert!(
            (-1.0 - 1e-7..=0.3 + 1e-7).contains(&dv),
            "{u:?} after {last:?}"
        );
        assert!(dw.abs() <= 2.84 + 1e-7, "{u:?} after {last:?}");
        last = u;
    }

    // Bad limits name their field; a named riccati solver cannot take the rows.
    for (limits, solver, field) in [
        (
            json!({"linear": [0.1, 0.3], "angular": 1.0}),
            "auto",
            "/config/acceleration_limits/linear",
        ),
        (
            json!({"linear": [-1.0], "angular": 1.0}),
            "auto",
            "/config/acceleration_limits/linear",
        ),
        (
            json!({"linear": [-1.0, 0.3], "angular": -1.0}),
            "auto",
            "/config/acceleration_limits/angular",
        ),
        (
            json!({"linear": [-1.0, 0.3], "angular": 1.0}),
            "riccati",
            "/config/acceleration_limits",
        ),
    ] {
        let mut body = limited_plan(json!(prev));
        body["config"]["acceleration_limits"] = limits.clone();
        body["config"]["qp_solver"] = json!(solver);
        let problem = post(&server, "/v1/plan", &body).await.problem(422);
        assert!(
            problem.iter().any(|(p, _)| p == field),
            "{limits}: {problem:?}"
        );
    }
    let problem = post(&server, "/v1/plan", &limited_plan(json!([0.5, f64::MAX])))
        .await
        .problem(422);
    assert!(
        problem.iter().any(|(p, _)| p == "/previous_input/1"),
        "{problem:?}"
    );

    // gRPC: the same request, the same first input.
    let mut grpc = crate::support::grpc::planner(&server).await;
    let mut req = crate::support::grpc::default_plan();
    req.config
        .get_or_insert_with(Default::default)
        .acceleration_limits = Some(zonoplan::grpc::pb::AccelerationLimits {
        linear: vec![-1.0, 0.3],
        angular: 2.84,
        lateral: vec![],
    });
    req.previous_input = prev.to_vec();
    let g = grpc.plan(req.clone()).await.expect("a plan").into_inner();
    let first = &g.controls[0].values;
    let rest = reply["controls"][0].as_array().unwrap();
    assert_eq!(first[0], rest[0].as_f64().unwrap());
    assert_eq!(first[1], rest[1].as_f64().unwrap());
    req.config.as_mut().unwrap().acceleration_limits =
        Some(zonoplan::grpc::pb::AccelerationLimits {
            linear: vec![0.5, 0.3],
            angular: 2.84,
            lateral: vec![],
        });
    let status = grpc.plan(req).await.expect_err("refused");
    assert_eq!(status.code(), tonic::Code::InvalidArgument);
    assert!(
        status.message().contains("acceleration_limits"),
        "{status:?}"
    );
    server.stop().await;
}

/// From every applied plan's last set X_{k+N}, the vehicle brakes at a_min per step from
/// the plan's last input (ω brought to 0 at α_max), the exact unicycle between, then holds
/// still to the stop horizon: no state (extremal and random vertices) touches a wall or an
/// obstacle, moving ones included, at 21 instants per step. The braking rows make it so.
/// One step of h from `x` (advanced to its end) under `u` from time t, the exact unicycle
/// checked at 21 instants against every wall and obstacle: whether it touched.
fn step_touches(
    spec: &zonoplan::core::session::SessionSpec,
    x: &mut zonoplan::core::unicycle::State,
    u: &Input,
    t: f64,
    drawn: &mut usize,
) -> bool {
    use zonoplan::core::unicycle::flow;

    use crate::support::collide::point_violates;

    let h = spec.config.step;
    let mut hit = false;
    for i in 0..=20 {
        let tau = h * i as f64 / 20.0;
        let p = flow(x, u, tau);
        *drawn += 1;
        hit |= point_violates([p[0], p[1]], &spec.walls, &spec.obstacles, t + tau);
    }
    *x = flow(x, u, h);
    hit
}

fn braking_touches(name: &str, planned_with: Option<AccelerationLimits>) -> (usize, usize) {
    use rand::SeedableRng;
    use zonoplan::core::session::Certificate;

    use crate::support::sample::starts;

    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x28a);
    {
        let mut req = scenario_request(name, Some("tight"), None);
        req.spec.config.acceleration_limits = planned_with;
        let spec = req.spec.clone();
        let (steps, _) = serve_session(&req);
        let h = spec.config.step;
        let n = spec.config.horizon;
        let (mut drawn, mut touching) = (0usize, 0usize);
        for s in steps.iter().filter(|s| s.certificate == Certificate::Plan) {
            let (Some(predicted), Some(controls)) = (&s.plan.qp.predicted, &s.plan.qp.controls)
            else {
                continue;
            };
            let t_n = s.time + n as f64 * h;
            for x0 in starts(&predicted[n], &mut rng, 10, 0) {
                let mut x = x0;
                let mut u = controls[n - 1];
                let mut t = t_n;
                let end = t_n + n as f64 * h + u[0].abs() / -LIMITS.linear[0] + 2.0 * h;
                let mut hit = false;
                while t < end {
                    u = LIMITS.reachable(&Input::zeros(), &u, h);
                    hit |= step_touches(&spec, &mut x, &u, t, &mut drawn);
                    t += h;
                }
                touching += usize::from(hit);
            }
        }
        (drawn, touching)
    }
}

#[test]
fn every_terminal_set_can_brake_clear_under_the_limits() {
    for name in ["thin-wall", "crossing", "thin-post"] {
        let (drawn, touching) = braking_touches(name, Some(LIMITS));
        println!("{name}: {drawn} braking points, {touching} braking trajectories touched");
        assert!(drawn > 10_000, "{name}");
        assert_eq!(touching, 0, "{name}");
    }
}

#[test]
fn planned_as_if_it_could_stop_at_once_the_braking_vehicle_hits_the_wall() {
    let (drawn, touching) = braking_touches("thin-wall", None);
    println!("thin-wall planned without limits: {drawn} braking points, {touching} touched");
    assert!(touching > 0);
}

/// Brake continuations of every predicted set X_{k+j} of every applied plan: the inputs go
/// from u_{k+j−1} toward 0 within the limits, step by step, through the exact unicycle, for
/// the failure horizon (21 instants per step): (points drawn, trajectories that touched).
fn brake_continuations(name: &str, passive: bool) -> (usize, usize) {
    use rand::SeedableRng;
    use zonoplan::core::config::{FailureMode, PassiveSafety};
    use zonoplan::core::session::Certificate;

    use crate::support::sample::starts;

    let mut req = scenario_request(name, Some("tight"), None);
    req.spec.config.acceleration_limits = Some(LIMITS);
    let horizon = 1.0;
    req.spec.config.passive_safety =
        passive.then(|| PassiveSafety::new(&[FailureMode::Brake], horizon));
    let spec = req.spec.clone();
    let (steps, _) = serve_session(&req);
    let h = spec.config.step;
    let window = (horizon / h).round() as usize;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x28b);
    let (mut drawn, mut touching) = (0, 0);
    let mut last_applied = spec.config.operating_input;
    for s in &steps {
        let before = last_applied;
        last_applied = s.control;
        if s.certificate != Certificate::Plan {
            continue;
        }
        let (Some(predicted), Some(controls)) = (&s.plan.qp.predicted, &s.plan.qp.controls) else {
            continue;
        };
        for (j, set) in predicted.iter().enumerate() {
            let from = if j == 0 { before } else { controls[j - 1] };
            for x0 in starts(set, &mut rng, 2, 0) {
                let mut x = x0;
                let mut u = from;
                let mut hit = false;
                for step in 0..window {
                    u = LIMITS.reachable(&Input::zeros(), &u, h);
                    let t = s.time + (j + step) as f64 * h;
                    hit |= step_touches(&spec, &mut x, &u, t, &mut drawn);
                }
                touching += usize::from(hit);
            }
        }
    }
    (drawn, touching)
}

#[test]
fn with_passive_brake_every_predicted_set_brakes_clear() {
    for name in ["thin-wall", "crossing"] {
        let (drawn, touching) = brake_continuations(name, true);
        println!("{name} with brake: {drawn} points, {touching} trajectories touched");
        assert!(drawn > 10_000, "{name}");
        assert_eq!(touching, 0, "{name}");
    }
    let (drawn, touching) = brake_continuations("thin-wall", false);
    println!("thin-wall without: {drawn} points, {touching} trajectories touched");
    assert!(touching > 0);
}

#[tokio::test]
async fn brake_needs_acceleration_limits() {
    let server = TestServer::default().await;
    let mut body = plan_request();
    body["config"]["passive_safety"] = json!({"failures": ["brake"]});
    let problem = post(&server, "/v1/plan", &body).await.problem(422);
    assert!(
        problem
            .iter()
            .any(|(p, _)| p == "/config/passive_safety/failures/0"),
        "{problem:?}"
    );
    // With them: planned, echoed, and /v1/verify runs the brake from every predicted set.
    body["config"]["acceleration_limits"] = json!({"linear": [-1.0, 0.3], "angular": 2.84});
    body["previous_input"] = json!([0.3, 0.0]);
    let reply = ok(&server, "/v1/plan", &body).await;
    assert_eq!(
        reply["passive_safety"]["failures"],
        json!(["brake"]),
        "{reply}"
    );
    body["samples"] = json!(200);
    body["passive"] = json!(true);
    let reply = ok(&server, "/v1/verify", &body).await;
    let checks = reply["passive"].as_array().expect("passive checks");
    assert_eq!(checks.len(), 1);
    assert_eq!(checks[0]["failure"], "brake", "{reply}");
    assert_eq!(checks[0]["crossings"], 0, "{reply}");
    server.stop().await;
}
