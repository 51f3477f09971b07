//! Absolute input bounds, `config.input_bounds` (issue 28 part 2, docs/api.md, "Input
//! bounds"): U stated as lower ≤ u ≤ upper instead of `input_limits` about u*. Bounds equal
//! to u* + U plan exactly as the limits do; bounds that allow reverse are planned soundly
//! (the remainder bound holds by Monte-Carlo over the exact unicycle, with a halved-bound
//! negative control; a session's sets hold the true states, every applied input keeps the
//! bounds and no wall is crossed); bad bounds are 422 naming the field, gRPC
//! INVALID_ARGUMENT.

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use zonoplan::core::config::{InputBounds, InputBox};
use zonoplan::core::session::{SessionOutcome, SessionStep};
use zonoplan::core::unicycle::{flow, Input, State};

use crate::support::http::{ok, post};
use crate::support::one_step::sound_one_step;
use crate::support::requests::{plan_request, scenario_request, serve_session, session_request};
use crate::support::sample::end_or_biased;
use crate::support::TestServer;

const TOL: f64 = 1e-9;

/// Bounds on u that reverse: v ∈ [−0.5, 0.5] m/s, ω ∈ [−0.6, 0.6] rad/s.
const REVERSE: InputBounds = InputBounds {
    lower: Input::new(-0.5, -0.6),
    upper: Input::new(0.5, 0.6),
};

#[test]
fn bounds_equal_to_u_star_plus_u_plan_as_the_limits_do() {
    let all: &[&str] = &["tight", "sound", "thesis"];
    for (name, modes) in [
        ("default", all),
        ("wall-0.15", all),
        ("passive-wall", &["tight"][..]),
        ("diff-drive-discs", &["tight"][..]),
    ] {
        for &mode in modes {
            let limited = scenario_request(name, Some(mode), None);
            let cfg = &limited.spec.config;
            let u = cfg.input_limits.input_box();
            let mut bounded = limited.clone();
            bounded.spec.config.input_bounds = Some(InputBounds {
                lower: cfg.operating_input + u.lo,
                upper: cfg.operating_input + u.hi,
            });
            let (a, ma) = serve_session(&limited);
            let (b, mb) = serve_session(&bounded);
            let worst = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x.control - y.control).amax())
                .fold(0.0, f64::max);
            println!(
                "{name} {mode}: e_p {:.6} / {:.6}, QPs {} / {}, largest input difference {worst:.1e}",
                ma.metrics.min_position_error,
                mb.metrics.min_position_error,
                ma.metrics.qp_solves,
                mb.metrics.qp_solves
            );
            assert_eq!(a.len(), b.len(), "{name} {mode}");
            assert!(worst <= TOL, "{name} {mode}: {worst}");
            assert!(
                (ma.metrics.min_position_error - mb.metrics.min_position_error).abs() <= TOL,
                "{name} {mode}"
            );
            assert_eq!(ma.metrics.infeasible_steps, mb.metrics.infeasible_steps);
        }
    }
}

/// The one-step remainder of Algorithm 1 in `sound` over a U that reverses, against the
/// exact unicycle: every sampled (x, u) of T_k × U lands within L_k of the linear model;
/// halved, the bound is broken (it is not loose by a factor of two).
#[test]
fn the_sound_remainder_holds_over_reverse_inputs_and_halved_it_does_not() {
    let mut rng = ChaCha8Rng::seed_from_u64(28);
    let h = 0.1;
    let mut worst_ratio: f64 = 0.0;
    for case in 0..200 {
        let x_op = State::new(0.0, 0.0, rng.random_range(-3.0..3.0));
        let u_op = Input::new(rng.random_range(-0.3..0.3), rng.random_range(-0.5..0.5));
        let u = InputBox {
            lo: REVERSE.lower - u_op,
            hi: REVERSE.upper - u_op,
        };
        let spread = DVector::from_vec(vec![0.01, 0.01, rng.random_range(0.01..0.3)]);
        let (model, bound) = sound_one_step(&x_op, &u_op, u, &spread, h);
        for s in 0..400 {
            // Corners of T_k × U first (where the remainder peaks), then inside.
            let pick = |lo: f64, hi: f64, rng: &mut ChaCha8Rng| end_or_biased(lo, hi, s < 64, rng);
            let dx = State::new(
                pick(-spread[0], spread[0], &mut rng),
                pick(-spread[1], spread[1], &mut rng),
                pick(-spread[2], spread[2], &mut rng),
            );
            let du = Input::new(
                pick(u.lo[0], u.hi[0], &mut rng),
                pick(u.lo[1], u.hi[1], &mut rng),
            );
            let exact = flow(&(x_op + dx), &(u_op + du), h);
            let linear = x_op + model.drift + model.a * dx + model.b * du;
            for i in 0..2 {
                let e = (exact[i] - linear[i]).abs();
                assert!(
                    e <= bound[i],
                    "case {case}: |e_{i}| = {e:e} > {:e}",
                    bound[i]
                );
                if bound[i] > 0.0 {
                    worst_ratio = worst_ratio.max(e / bound[i]);
                }
            }
        }
    }
    println!("largest |e| / L over the samples: {worst_ratio:.3}");
    assert!(
        worst_ratio > 0.5,
        "halved, the bound still held: {worst_ratio}"
    );
}

fn reverse_session(mode: &str) -> (Vec<SessionStep>, SessionOutcome) {
    // Facing +y with the goal 0.6 m behind and a wall 0.15 m past it: turning round at
    // 0.6 rad/s takes 5.2 s, backing up at 0.5 m/s 1.2 s.
    serve_session(&session_request(json!({
        "scenario": "default",
        "initial_state": {
            "center": [0.0, 0.0, std::f64::consts::FRAC_PI_2],
            "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]
        },
        "reference": [0.0, -0.6],
        "walls": {"x_min": null, "x_max": 0.1, "y_min": -0.75, "y_max": null},
        "duration": 3.0,
        "config": {
            "error_bound": mode,
            "operating_point": {"input": [0.0, 0.0]},
            "input_bounds": {"lower": [-0.5, -0.6], "upper": [0.5, 0.6]}
        }
    })))
}

#[test]
fn a_session_that_backs_up_keeps_its_bounds_and_its_sets_hold_the_truth() {
    for mode in ["tight", "sound"] {
        let (steps, outcome) = reverse_session(mode);
        let m = &outcome.metrics;
        let slowest = steps
            .iter()
            .map(|s| s.control[0])
            .fold(f64::INFINITY, f64::min);
        let outside = steps
            .iter()
            .map(|s| {
                (0..2)
                    .map(|i| (REVERSE.lower[i] - s.control[i]).max(s.control[i] - REVERSE.upper[i]))
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        println!(
            "reverse {mode}: {} steps, e_p {:.4} m, least v {slowest:.3} m/s, worst excess over \
             the bounds {outside:.1e}, {} violations, {} estimate misses, {} infeasible, min \
             clearance {:?}",
            m.steps,
            m.min_position_error,
            m.violations,
            m.estimate_misses,
            m.infeasible_steps,
            m.min_clearance
        );
        assert!(slowest < -0.2, "{mode}: it never backed up ({slowest})");
        assert!(outside <= TOL, "{mode}: {outside}");
        assert_eq!(m.violations, 0, "{mode}");
        assert_eq!(m.estimate_misses, 0, "{mode}");
        assert!(
            m.min_position_error < 0.05,
            "{mode}: {}",
            m.min_position_error
        );
    }
}

fn bounded_plan(bounds: Value) -> Value {
    let mut body = plan_request();
    body["config"]["input_bounds"] = bounds;
    body
}

#[tokio::test]
async fn plans_keep_the_bounds_and_bad_bounds_are_422_naming_the_field() {
    let server = TestServer::default().await;
    let bounds = json!({"lower": [0.02, -0.3], "upper": [0.4, 0.3]});
    let reply = ok(&server, "/v1/plan", &bounded_plan(bounds)).await;
    let controls = reply["controls"].as_array().expect("controls");
    for u in controls {
        let (v, w) = (u[0].as_f64().unwrap(), u[1].as_f64().unwrap());
        assert!((0.02 - TOL..=0.4 + TOL).contains(&v), "{reply}");
        assert!((-0.3 - TOL..=0.3 + TOL).contains(&w), "{reply}");
    }
    for (bounds, field) in [
        (
            json!({"lower": [0.5, -0.3], "upper": [0.4, 0.3]}),
            "/config/input_bounds/lower",
        ),
        (
            json!({"lower": [0.0, 0.3], "upper": [0.4, -0.3]}),
            "/config/input_bounds/lower",
        ),
        (
            json!({"lower": [0.0], "upper": [0.4, 0.3]}),
            "/config/input_bounds/lower",
        ),
        (
            json!({"lower": [0.0, -0.3], "upper": [0.4, 1e9]}),
            "/config/input_bounds/upper/1",
        ),
    ] {
        let problem = post(&server, "/v1/plan", &bounded_plan(bounds.clone()))
            .await
            .problem(422);
        assert!(
            problem.iter().any(|(p, _)| p == field),
            "{bounds}: {problem:?}"
        );
    }
    // A missing half is the body's shape, as every missing required field: 400 naming it.
    let body = bounded_plan(json!({"lower": [0.0, -0.3]}));
    let problem = post(&server, "/v1/plan", &body).await.problem(400);
    assert!(
        problem
            .iter()
            .any(|(p, _)| p == "/config/input_bounds/upper"),
        "{problem:?}"
    );

    // gRPC: the same bounds, the same first input; bad ones INVALID_ARGUMENT.
    let mut grpc = crate::support::grpc::planner(&server).await;
    let mut req = crate::support::grpc::default_plan();
    req.config.get_or_insert_with(Default::default).input_bounds =
        Some(zonoplan::grpc::pb::InputBounds {
            lower: vec![0.02, -0.3],
            upper: vec![0.4, 0.3],
        });
    let g = grpc.plan(req.clone()).await.expect("a plan").into_inner();
    assert_eq!(
        g.controls[0].values,
        vec![
            controls[0][0].as_f64().unwrap(),
            controls[0][1].as_f64().unwrap()
        ]
    );
    if let Some(c) = req.config.as_mut() {
        c.input_bounds = Some(zonoplan::grpc::pb::InputBounds {
            lower: vec![0.5, -0.3],
            upper: vec![0.4, 0.3],
        });
    }
    let status = grpc.plan(req).await.expect_err("reversed bounds");
    assert_eq!(status.code(), tonic::Code::InvalidArgument, "{status:?}");
    assert!(status.message().contains("input_bounds"), "{status:?}");
    server.stop().await;
}

/// A preset's `input_limits` no longer apply once `input_bounds` is given: the U the
/// planner uses is the bounds' (here narrower than the preset's dv_max = 1).
#[test]
fn bounds_replace_a_presets_limits() {
    let mut req = scenario_request("default", Some("tight"), None);
    req.spec.config.input_bounds = Some(InputBounds {
        lower: Input::new(0.05, -0.2),
        upper: Input::new(0.3, 0.2),
    });
    let u = req.spec.config.input_set();
    assert!((u.hi[0] - 0.25).abs() < 1e-15 && (u.hi[1] - 0.2).abs() < 1e-15);
    let (steps, outcome) = serve_session(&req);
    let fastest = steps.iter().map(|s| s.control[0]).fold(0.0, f64::max);
    let turn = steps.iter().map(|s| s.control[1].abs()).fold(0.0, f64::max);
    println!(
        "default with v <= 0.3, |w| <= 0.2: fastest {fastest:.4}, largest |w| {turn:.4}, e_p {:.4}",
        outcome.metrics.min_position_error
    );
    assert!(fastest <= 0.3 + TOL && turn <= 0.2 + TOL);
    assert_eq!(outcome.metrics.violations, 0);
}
