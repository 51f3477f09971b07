//! The Ackermann model (issue 28 part 2, docs/ackermann.md): its flow against Dormand–Prince
//! on the single-track ODE, its Jacobians in (v, δ) against finite differences, the `sound`
//! remainder over its inputs by Monte-Carlo (halved, it fails), sessions whose every applied
//! input keeps the steering limit and whose sets hold the true states, where the unicycle on
//! the same world turns tighter than the least radius; reverse; the wire.

use nalgebra::{DVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

use zonoplan::core::config::{InputBounds, InputBox};
use zonoplan::core::motion::MotionModel;
use zonoplan::core::session::{SessionOutcome, SessionStep};
use zonoplan::core::unicycle::{Input, State};

use crate::support::http::{ok, post};
use crate::support::one_step::sound_one_step;
use crate::support::requests::{plan_request, scenario_request, serve_session};
use crate::support::sample::end_or_biased;
use crate::support::TestServer;
use crate::unicycle::integrate;

const CAR: MotionModel = MotionModel::Ackermann {
    wheelbase: 0.25,
    max_steering: 0.55,
};

/// The single-track ODE under constant (v, δ): ẋ = v cos θ, ẏ = v sin θ, θ̇ = v tan δ / L.
fn single_track(x: &State, v: f64, delta: f64, h: f64) -> State {
    integrate(
        |s: &Vector3<f64>| Vector3::new(v * s[2].cos(), v * s[2].sin(), v * delta.tan() / 0.25),
        x,
        h,
    )
}

#[test]
fn the_flow_is_the_single_track_odes_and_the_jacobians_its_derivatives() {
    let mut worst: (f64, f64) = (0.0, 0.0);
    for x in [
        State::new(0.0, 0.0, 1.2),
        State::new(-1.0, 2.0, -2.8),
        State::new(0.4, -0.3, 0.0),
    ] {
        for v in [-0.8, -0.05, 0.0, 0.3, 1.2] {
            for delta in [-0.55, -0.2, 0.0, 1e-7, 0.37, 0.55] {
                for h in [0.05, 0.1, 0.4] {
                    let u = Input::new(v, delta);
                    let (next, a, b) = CAR.flow_and_jacobians(&x, &u, h);
                    let ode = single_track(&x, v, delta, h);
                    worst.0 = worst.0.max((next - ode).amax());
                    // Central differences of the flow itself.
                    let e = 1e-6;
                    for i in 0..3 {
                        let mut d = State::zeros();
                        d[i] = e;
                        let fd = (CAR.flow_and_jacobians(&(x + d), &u, h).0
                            - CAR.flow_and_jacobians(&(x - d), &u, h).0)
                            / (2.0 * e);
                        worst.1 = worst.1.max((fd - a.column(i)).amax());
                    }
                    for i in 0..2 {
                        let mut d = Input::zeros();
                        d[i] = e;
                        let fd = (CAR.flow_and_jacobians(&x, &(u + d), h).0
                            - CAR.flow_and_jacobians(&x, &(u - d), h).0)
                            / (2.0 * e);
                        worst.1 = worst.1.max((fd - b.column(i)).amax());
                    }
                }
            }
        }
    }
    println!(
        "flow vs Dormand-Prince {:.1e}, Jacobians vs differences {:.1e}",
        worst.0, worst.1
    );
    assert!(worst.0 <= 1e-10, "{worst:?}");
    assert!(worst.1 <= 1e-8, "{worst:?}");
}

/// Algorithm 1 in `sound` bounds the remainder over U's (v, ω) box, which holds every
/// (v, v tan δ / L) the steering can give at the speeds of U: sampled in (v, δ) against the
/// exact flow, no error leaves L; halved, the bound is broken.
#[test]
fn the_sound_remainder_holds_over_the_steering_and_halved_it_does_not() {
    let kappa = CAR.curvature_limit().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(280);
    let h = 0.1;
    let mut worst: f64 = 0.0;
    for case in 0..200 {
        let x_op = State::new(0.0, 0.0, rng.random_range(-3.0..3.0));
        let v_max = rng.random_range(0.1..1.0);
        let u_op = Input::new(rng.random_range(0.0..0.05), 0.0);
        // U: v ∈ [0, v_max], ω ∈ ±κ v_max, as a config states it for this car.
        let u = InputBox {
            lo: Input::new(-u_op[0], -kappa * v_max),
            hi: Input::new(v_max - u_op[0], kappa * v_max),
        };
        let spread = DVector::from_vec(vec![0.01, 0.01, rng.random_range(0.01..0.2)]);
        let (model, bound) = sound_one_step(&x_op, &u_op, u, &spread, h);
        for s in 0..300 {
            let end = |lo: f64, hi: f64, rng: &mut ChaCha8Rng| end_or_biased(lo, hi, s < 100, rng);
            let dx = State::new(
                end(-spread[0], spread[0], &mut rng),
                end(-spread[1], spread[1], &mut rng),
                end(-spread[2], spread[2], &mut rng),
            );
            let (v, delta) = (end(0.0, v_max, &mut rng), end(-0.55, 0.55, &mut rng));
            let (exact, _, _) = CAR.flow_and_jacobians(&(x_op + dx), &Input::new(v, delta), h);
            let du = CAR.unicycle_input(&Input::new(v, delta)) - u_op;
            let linear = x_op + model.drift + model.a * dx + model.b * du;
            for i in 0..2 {
                let e = (exact[i] - linear[i]).abs();
                assert!(
                    e <= bound[i],
                    "case {case}: |e_{i}| = {e:e} > {:e}",
                    bound[i]
                );
                worst = worst.max(e / bound[i]);
            }
        }
    }
    println!("largest |e| / L over the steering: {worst:.3}");
    assert!(worst > 0.5, "halved, the bound still held: {worst}");
}

/// The largest |ω| − κ|v| of the applied inputs (≤ 0: every one within the steering).
fn worst_turn(steps: &[SessionStep], kappa: f64) -> f64 {
    steps
        .iter()
        .map(|s| s.control[1].abs() - kappa * s.control[0].abs())
        .fold(f64::NEG_INFINITY, f64::max)
}

fn turn_session(model: MotionModel, mode: &str) -> (Vec<SessionStep>, SessionOutcome) {
    let mut req = scenario_request("ackermann-turn", Some(mode), None);
    req.spec.config.model = model;
    serve_session(&req)
}

#[test]
fn the_ackermann_vehicle_arcs_round_where_the_unicycle_turns_on_the_spot() {
    let kappa = CAR.curvature_limit().unwrap();
    for mode in ["tight", "sound"] {
        let (steps, outcome) = turn_session(CAR, mode);
        let m = &outcome.metrics;
        let worst = worst_turn(&steps, kappa);
        let steering = steps
            .iter()
            .map(|s| s.steering.expect("an ackermann step reports δ").abs())
            .fold(0.0, f64::max);
        println!(
            "ackermann-turn {mode}: e_p {:.4} m, {} infeasible, {} violations, {} estimate \
             misses, min clearance {:?}, largest |δ| {steering:.4} rad, worst |ω| − κ|v| \
             {worst:.2e}",
            m.min_position_error,
            m.infeasible_steps,
            m.violations,
            m.estimate_misses,
            m.min_clearance
        );
        assert!(worst <= 1e-9, "{mode}: {worst}");
        assert!(steering <= 0.55 + 1e-12, "{mode}: {steering}");
        assert_eq!(m.violations, 0, "{mode}");
        assert_eq!(m.estimate_misses, 0, "{mode}");
        if mode == "tight" {
            assert!(m.min_position_error < 0.05, "{}", m.min_position_error);
        }
    }
    // The unicycle on the same world turns tighter than the car's least radius.
    let (steps, _) = turn_session(MotionModel::Unicycle, "tight");
    let worst = worst_turn(&steps, kappa);
    println!("the unicycle there: worst |ω| − κ|v| {worst:.3} rad/s");
    assert!(worst > 0.1, "{worst}");
    assert!(steps.iter().all(|s| s.steering.is_none()));
}

#[test]
fn with_reverse_in_u_the_car_backs_up_to_a_goal_behind_it() {
    let kappa = CAR.curvature_limit().unwrap();
    let mut req = scenario_request("ackermann-turn", Some("tight"), None);
    req.spec.reference = [0.1, -0.6];
    req.spec.obstacles.clear();
    req.spec.config.input_bounds = Some(InputBounds {
        lower: Input::new(-0.3, -0.6),
        upper: Input::new(0.3, 0.6),
    });
    let (steps, outcome) = serve_session(&req);
    let m = &outcome.metrics;
    let slowest = steps
        .iter()
        .map(|s| s.control[0])
        .fold(f64::INFINITY, f64::min);
    let worst = worst_turn(&steps, kappa);
    println!(
        "reverse: e_p {:.4} m, least v {slowest:.3}, worst |ω| − κ|v| {worst:.2e}, {} \
         estimate misses",
        m.min_position_error, m.estimate_misses
    );
    assert!(slowest < -0.1, "{slowest}");
    assert!(worst <= 1e-9, "{worst}");
    assert_eq!(m.estimate_misses, 0);
    assert!(m.min_position_error < 0.05, "{}", m.min_position_error);
}

#[tokio::test]
async fn the_wire_takes_the_model_reports_the_steering_and_refuses_bad_models() {
    let server = TestServer::default().await;
    let car = json!({"kind": "ackermann", "wheelbase": 0.25, "max_steering": 0.55});
    let mut body = plan_request();
    body["config"]["model"] = car.clone();
    let reply = ok(&server, "/v1/plan", &body).await;
    let steering = reply["steering"].as_array().expect("steering per control");
    let controls = reply["controls"].as_array().expect("controls");
    assert_eq!(steering.len(), controls.len());
    for (d, u) in steering.iter().zip(controls) {
        let (d, v, w) = (
            d.as_f64().unwrap(),
            u[0].as_f64().unwrap(),
            u[1].as_f64().unwrap(),
        );
        assert!((CAR.yaw_rate(v, d) - w).abs() <= 1e-9, "{reply}");
    }
    let unicycle = ok(&server, "/v1/plan", &plan_request()).await;
    assert!(unicycle.get("steering").is_none(), "{unicycle}");

    for (model, field) in [
        (json!({"kind": "bicycle"}), "/config/model/kind"),
        (
            json!({"kind": "ackermann", "wheelbase": 0.0, "max_steering": 0.5}),
            "/config/model/wheelbase",
        ),
        (
            json!({"kind": "ackermann", "wheelbase": 0.25, "max_steering": 1.6}),
            "/config/model/max_steering",
        ),
        (
            json!({"kind": "ackermann", "max_steering": 0.5}),
            "/config/model/wheelbase",
        ),
        (
            json!({"kind": "unicycle", "wheelbase": 0.25}),
            "/config/model/wheelbase",
        ),
    ] {
        let mut body = plan_request();
        body["config"]["model"] = model.clone();
        let problem = post(&server, "/v1/plan", &body).await.problem(422);
        assert!(
            problem.iter().any(|(p, _)| p == field),
            "{model}: {problem:?}"
        );
    }
    // u* must be an input the steering allows; the riccati solver takes no steering rows.
    let mut body = plan_request();
    body["config"]["model"] = car.clone();
    body["config"]["operating_point"] = json!({"input": [0.05, 0.5]});
    let problem = post(&server, "/v1/plan", &body).await.problem(422);
    assert!(
        problem
            .iter()
            .any(|(p, _)| p == "/config/operating_point/input"),
        "{problem:?}"
    );
    let mut body = plan_request();
    body["config"]["model"] = car;
    body["config"]["qp_solver"] = json!("riccati");
    let problem = post(&server, "/v1/plan", &body).await.problem(422);
    assert!(
        problem.iter().any(|(p, _)| p == "/config/model"),
        "{problem:?}"
    );

    // gRPC: the same plan, its steering; a bad model INVALID_ARGUMENT.
    let mut grpc = crate::support::grpc::planner(&server).await;
    let mut req = crate::support::grpc::default_plan();
    req.config.get_or_insert_with(Default::default).model = Some(zonoplan::grpc::pb::Model {
        kind: "ackermann".into(),
        wheelbase: Some(0.25),
        max_steering: Some(0.55),
        bounds: None,
    });
    let g = grpc.plan(req.clone()).await.expect("a plan").into_inner();
    assert_eq!(g.steering.len(), g.controls.len());
    assert_eq!(g.steering[0], steering[0].as_f64().unwrap());
    if let Some(m) = req.config.as_mut().and_then(|c| c.model.as_mut()) {
        m.wheelbase = Some(-1.0);
    }
    let status = grpc.plan(req).await.expect_err("a negative wheelbase");
    assert_eq!(status.code(), tonic::Code::InvalidArgument, "{status:?}");
    server.stop().await;
}
