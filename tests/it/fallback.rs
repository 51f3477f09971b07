//! Certified fallbacks and clearance in continuous time (issue 26, parts 2 and 3): after an
//! infeasible step the session applies only certified inputs (the last plan's tail, then the
//! stop), `none` is counted where no certificate exists, and the vehicle's own path between
//! the samples stays clear.

use serde_json::{json, Value};

use zonoplan::core::certificate::segment_clearance;
use zonoplan::core::session::{AppliedRule, Certificate, SessionOutcome, SessionStep};
use zonoplan::core::unicycle::State;
use zonoplan::service::request::SessionRequest;

use crate::support::requests::{serve_session, session_request};

/// A 1 cm polygon across the way from the start to the goal, x ∈ [−1, 1], y ∈ [1, 1.01].
fn thin_wall() -> Value {
    json!({"kind": "polygon", "vertices": [[-1.0, 1.0], [1.0, 1.0], [1.0, 1.01], [-1.0, 1.01]]})
}

/// The angled half-plane of `diagonal-wall` and a disc crossing the way.
fn disc_and_half_plane() -> Value {
    json!([
        {"kind": "half_plane", "normal": [1.0, -0.075], "offset": 0.0225},
        {"kind": "disc", "center": [-0.6, 0.6], "radius": 0.1, "velocity": [0.25, 0.0]}
    ])
}

/// `diagonal-wall` (u* = 0, so U contains the stop) with other obstacles.
fn request(obstacles: Value, mode: &str, extra: Value) -> SessionRequest {
    let mut body = json!({
        "scenario": "diagonal-wall",
        "obstacles": obstacles,
        "config": {"error_bound": mode},
    });
    if let (Some(b), Some(e)) = (body.as_object_mut(), extra.as_object()) {
        for (k, v) in e {
            b.insert(k.clone(), v.clone());
        }
    }
    session_request(body)
}

fn summary(steps: &[SessionStep], outcome: &SessionOutcome) -> String {
    let m = &outcome.metrics;
    let rules: Vec<String> = steps
        .iter()
        .filter(|s| s.applied != AppliedRule::Plan)
        .map(|s| format!("{}:{}", s.k, s.certificate.as_str()))
        .collect();
    format!(
        "infeasible {} uncertified {} violations {} min_clearance {:?} e_p {:.4}; {}",
        m.infeasible_steps,
        m.uncertified_steps,
        m.violations,
        m.min_clearance,
        m.min_position_error,
        rules.join(" ")
    )
}

/// The least clearance of the vehicle's own path (`replace`: the centres), between the
/// samples included (the chord minus the arc's bulge, in each moving obstacle's frame).
fn vehicle_path_clearance(
    req: &SessionRequest,
    steps: &[SessionStep],
    end: &SessionOutcome,
) -> f64 {
    let world = req.spec.world();
    let h = req.spec.config.step;
    let centres: Vec<State> = steps
        .iter()
        .map(|s| &s.state)
        .chain(std::iter::once(&end.final_state))
        .map(|z| State::new(z.center()[0], z.center()[1], z.center()[2]))
        .collect();
    steps
        .iter()
        .map(|s| {
            segment_clearance(
                &world,
                s.time,
                &centres[s.k],
                &centres[s.k + 1],
                &s.control,
                h,
            )
            .expect("obstacles give a clearance")
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn where_the_qp_runs_out_every_fallback_is_certified_and_the_vehicle_stays_clear() {
    let mut fallbacks = 0;
    for (name, obstacles) in [
        ("thin wall", json!([thin_wall()])),
        ("disc and half-plane", disc_and_half_plane()),
    ] {
        for mode in ["tight", "sound"] {
            let req = request(obstacles.clone(), mode, json!({}));
            let (steps, outcome) = serve_session(&req);
            let m = &outcome.metrics;
            println!("{name} {mode}: {}", summary(&steps, &outcome));
            for s in &steps {
                assert_eq!(
                    s.certificate.certified(),
                    s.certificate != Certificate::None
                );
                match s.applied {
                    AppliedRule::Plan => assert_eq!(s.certificate, Certificate::Plan),
                    AppliedRule::PreviousPlan => {
                        assert_eq!(s.certificate, Certificate::PreviousPlan)
                    }
                    AppliedRule::Stop => {
                        assert_eq!(s.certificate, Certificate::Stop);
                        assert_eq!(s.control, zonoplan::core::unicycle::Input::zeros());
                    }
                    other => panic!("{name} {mode} k = {}: {other:?}", s.k),
                }
            }
            fallbacks += steps
                .iter()
                .filter(|s| s.applied != AppliedRule::Plan)
                .count();
            assert_eq!(m.uncertified_steps, 0, "{name} {mode}");
            assert_eq!(m.violations, 0, "{name} {mode}");
            let d = vehicle_path_clearance(&req, &steps, &outcome);
            assert!(d >= 0.0, "{name} {mode}: the vehicle's path reaches {d}");
            // Nothing gets past the thin wall: the vehicle ends in front of it.
            if name == "thin wall" {
                assert!(outcome.final_state.center()[1] < 1.0, "{name} {mode}");
            }
        }
    }
    // Measured: 1 + 8 + 0 + 80 fallbacks (tail and stop both used).
    assert!(fallbacks >= 9, "{fallbacks}");
}

#[test]
fn a_tail_is_used_in_tight_and_a_stop_follows_it() {
    let req = request(disc_and_half_plane(), "tight", json!({}));
    let (steps, _) = serve_session(&req);
    let tail = steps
        .iter()
        .filter(|s| s.certificate == Certificate::PreviousPlan)
        .count();
    let stops = steps
        .iter()
        .filter(|s| s.certificate == Certificate::Stop)
        .count();
    assert!(tail > 0 && stops > 0, "tail {tail}, stops {stops}");
    // The tail is at most N − 1 inputs long after its plan.
    let n = req.spec.config.horizon;
    let mut run = 0;
    for s in &steps {
        run = if s.certificate == Certificate::PreviousPlan {
            run + 1
        } else {
            0
        };
        assert!(run < n, "k = {}", s.k);
    }
}

#[test]
fn a_moving_obstacle_bearing_down_on_the_vehicle_leaves_no_certificate() {
    // A large disc coming head-on at 1 m/s, 0.5 m ahead: no plan (the vehicle cannot
    // reverse), no earlier plan, and a stop would be run into within N h = 0.6 s.
    let req = request(
        json!([{"kind": "disc", "center": [0.15, 0.8], "radius": 0.3, "velocity": [-0.25, -1.0]}]),
        "tight",
        json!({"duration": 0.3}),
    );
    let (steps, outcome) = serve_session(&req);
    println!("bearing down: {}", summary(&steps, &outcome));
    assert_eq!(steps[0].certificate, Certificate::None);
    assert!(!steps[0].certificate.certified());
    assert_eq!(steps[0].applied, AppliedRule::OperatingInput);
    let none = steps
        .iter()
        .filter(|s| s.certificate == Certificate::None)
        .count();
    assert_eq!(outcome.metrics.uncertified_steps, none);
    assert!(none >= 1);
}

#[test]
fn failure_steps_are_neither_certified_nor_counted() {
    let req = request(
        json!([thin_wall()]),
        "tight",
        json!({"failure": {"at_step": 5, "mode": "nominal"}}),
    );
    let (steps, outcome) = serve_session(&req);
    for s in &steps[5..] {
        assert_eq!(s.certificate, Certificate::Failure, "k = {}", s.k);
        assert!(!s.certificate.certified());
    }
    assert_eq!(outcome.metrics.uncertified_steps, 0);
    // Where nothing would have been certified either (the disc bearing down), a failed
    // actuator's steps are still not counted.
    let req = request(
        json!([{"kind": "disc", "center": [0.15, 0.8], "radius": 0.3, "velocity": [-0.25, -1.0]}]),
        "tight",
        json!({"duration": 0.3, "failure": {"at_step": 1, "mode": "zero"}}),
    );
    let (steps, outcome) = serve_session(&req);
    assert_eq!(steps[0].certificate, Certificate::None);
    assert!(steps[1..]
        .iter()
        .all(|s| s.certificate == Certificate::Failure));
    assert_eq!(outcome.metrics.uncertified_steps, 1);
}

/// The thesis's configuration (u* = (0.05, 0), dv ≥ 0: U has no stop, the braking input
/// creeps at 5 mm per step) in front of the thin wall: reported, not asserted beyond the
/// counts agreeing.
#[test]
fn with_the_thesis_inputs_the_creep_is_certified_until_it_is_not() {
    for mode in ["tight", "sound"] {
        let req = session_request(json!({
            "scenario": "default",
            "obstacles": [thin_wall()],
            "config": {"error_bound": mode},
        }));
        let (steps, outcome) = serve_session(&req);
        println!("default + thin wall {mode}: {}", summary(&steps, &outcome));
        let none = steps
            .iter()
            .filter(|s| s.certificate == Certificate::None)
            .count();
        assert_eq!(outcome.metrics.uncertified_steps, none);
    }
}
