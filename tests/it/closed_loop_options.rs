//! The session options beyond the thesis's Chapter 6: actuation-failure injection and the
//! `intersect` measurement update (Algorithm 2 line 8), checked on the real closed loop.

use nalgebra::DVector;
use serde_json::json;

use zonoplan::api::json::SessionRequestJson;
use zonoplan::core::passive::passive_safety;
use zonoplan::core::session::{
    AppliedRule, FailureMode, MeasurementUpdate, SessionOutcome, SessionStep,
};
use zonoplan::core::unicycle::{flow, Input, State};
use zonoplan::service::request::SessionRequest;
use zonoplan::service::scenarios;

use crate::support::requests::{core_session, session_request};
use crate::support::sample::state_of;

fn request(body: serde_json::Value) -> SessionRequest {
    session_request(body)
}

fn run(req: &SessionRequest) -> (Vec<SessionStep>, SessionOutcome) {
    core_session(&req.spec)
}

fn centre(s: &SessionStep) -> State {
    state_of(s.state.center())
}

#[test]
fn each_failure_mode_applies_its_input_from_the_failure_step_on() {
    let at = 7;
    for mode in ["nominal", "zero", "stuck"] {
        let req =
            request(json!({"scenario": "wall-0.15", "failure": {"at_step": at, "mode": mode}}));
        let u_op = req.spec.config.operating_input;
        let (steps, outcome) = run(&req);
        assert_eq!(steps.len(), 30, "the run goes on for the whole duration");
        let before = steps[at - 1].control;
        for s in &steps[..at] {
            assert_ne!(s.applied, AppliedRule::Failure);
        }
        for s in &steps[at..] {
            assert_eq!(s.applied, AppliedRule::Failure, "{mode} at k = {}", s.k);
            let expected = match mode {
                "nominal" => u_op,
                "zero" => Input::zeros(),
                _ => before,
            };
            assert_eq!(s.control, expected, "{mode} at k = {}", s.k);
        }
        // The plant obeys the failed input: X_{k+1} is centred on the exact flow.
        for w in steps[at..].windows(2) {
            let next = flow(&centre(&w[0]), &w[0].control, req.spec.config.step);
            assert!((centre(&w[1]) - next).norm() < 1e-12);
        }
        let f = outcome.metrics.failure.expect("failure metrics");
        assert_eq!((f.at_step, f.mode.as_str()), (at, mode));
        assert!(f.min_clearance_horizon.is_some());
    }
}

#[test]
fn a_zero_failure_stops_the_vehicle_where_it_is() {
    let req = request(json!({"scenario": "default", "failure": {"at_step": 5, "mode": "zero"}}));
    let (steps, outcome) = run(&req);
    let stopped = centre(&steps[5]);
    for s in &steps[5..] {
        assert!((centre(s) - stopped).norm() < 1e-15, "moved at k = {}", s.k);
    }
    let c = outcome.final_state.center();
    assert!((DVector::from_column_slice(stopped.as_slice()) - c).norm() < 1e-15);
    // e_p is the closest approach, reached no later than the failure.
    assert!(outcome.metrics.min_error_step <= 5);
}

#[test]
fn a_failure_that_drives_into_the_wall_is_reported_at_its_step() {
    // Nominal (u* = 0.05 m/s straight ahead at θ = 72°) from k = 0: x grows by 0.0155 m/s,
    // so the vehicle reaches the wall x = 0.15 after about 9.7 s. The metrics must name the
    // first crossing, and it must agree with the states themselves.
    let req = request(json!({"scenario": "wall-0.15", "duration": 12.0,
        "failure": {"at_step": 0, "mode": "nominal"}}));
    let (steps, outcome) = run(&req);
    let f = outcome.metrics.failure.expect("failure metrics");
    let x_max = req.spec.walls.x_max.expect("a wall");
    let mut truth: Vec<State> = steps.iter().map(centre).collect();
    let c = outcome.final_state.center();
    truth.push(State::new(c[0], c[1], c[2]));
    let first = truth
        .iter()
        .enumerate()
        .skip(1)
        .find(|(_, x)| x[0] > x_max)
        .map(|(k, _)| k);
    assert!(matches!(first, Some(95..=99)), "{first:?}");
    assert_eq!(f.first_crossing_step, first);
    assert!(f.set_first_crossing_step.unwrap() < first.unwrap());
    let least = truth[1..=req.spec.config.horizon]
        .iter()
        .map(|x| x_max - x[0])
        .fold(f64::INFINITY, f64::min);
    let reported = f.min_true_clearance_horizon.expect("a wall");
    assert!((reported - least).abs() < 1e-12, "{reported} vs {least}");
}

#[test]
fn the_passive_report_has_a_row_per_failure_step_and_mode_and_agrees_with_single_runs() {
    let req = request(json!({"scenario": "wall-0.15", "duration": 1.0}));
    let report = passive_safety(&req.spec, Default::default(), &FailureMode::ALL);
    assert_eq!(report.rows.len(), 3 * 10);
    for row in report.rows.iter().step_by(7) {
        let single = request(json!({"scenario": "wall-0.15", "duration": 1.0,
            "failure": {"at_step": row.at_step, "mode": row.mode.as_str()}}));
        let f = run(&single).1.metrics.failure.expect("failure metrics");
        assert_eq!(f.min_true_clearance_horizon, row.min_true_clearance_horizon);
        assert_eq!(
            row.safe_horizon,
            f.min_true_clearance_horizon.is_none_or(|d| d >= 0.0)
        );
    }
    let summary = report.summary();
    assert_eq!(summary.len(), 3);
    assert!(summary.iter().all(|s| s.runs == 10));
}

#[test]
fn bad_failure_and_measurement_fields_are_named() {
    for (body, pointer) in [
        (
            json!({"failure": {"at_step": 30, "mode": "zero"}}),
            "/failure/at_step",
        ),
        (
            json!({"failure": {"at_step": 3, "mode": "off"}}),
            "/failure/mode",
        ),
        (
            json!({"measurement": {"update": "fuse"}}),
            "/measurement/update",
        ),
    ] {
        let wire: SessionRequestJson = serde_json::from_value(body.clone()).unwrap();
        let err = SessionRequest::from_json(wire).expect_err("invalid");
        let text = err.to_string();
        assert!(text.contains(pointer), "{body}: {text}");
    }
    // 29 is the last step of the 30-step default run.
    request(json!({"failure": {"at_step": 29, "mode": "zero"}}));
}

#[test]
fn intersect_repeats_with_its_seed_and_differs_across_seeds() {
    let a = run(&request(
        json!({"measurement": {"update": "intersect", "seed": 11}}),
    ));
    let b = run(&request(
        json!({"measurement": {"update": "intersect", "seed": 11}}),
    ));
    let c = run(&request(
        json!({"measurement": {"update": "intersect", "seed": 12}}),
    ));
    let trace = |steps: &[SessionStep]| -> Vec<_> {
        steps
            .iter()
            .map(|s| (s.state.clone(), s.control, s.true_state, s.measurement))
            .collect()
    };
    assert_eq!(trace(&a.0), trace(&b.0));
    assert_ne!(a.0[3].measurement, c.0[3].measurement);
    assert_eq!(a.0[0].true_state.map(|x| x[0]), Some(0.0));
}

/// Algorithm 2 line 8 stays sound: in every Chapter 6 scenario, both planning modes that
/// matter here, the true state lies in X_k at every step, the measurement is within G_M
/// of it, and the sets are no wider than the measurement set.
#[test]
fn intersect_keeps_the_true_state_in_every_set_of_every_scenario() {
    let mut checked = 0;
    for s in scenarios::all().iter().filter(|s| s.is_thesis()) {
        for mode in ["tight", "thesis"] {
            let req = request(json!({"scenario": s.name, "config": {"error_bound": mode},
                "measurement": {"update": "intersect", "seed": 5}}));
            assert_eq!(req.spec.update, MeasurementUpdate::Intersect);
            let (steps, outcome) = run(&req);
            let g = &req.spec.measurement_generators;
            for st in &steps {
                let x = st.true_state.expect("true state");
                let y = st.measurement.expect("measurement");
                let p = DVector::from_column_slice(x.as_slice());
                assert!(
                    st.state.contains(&p, 1e-7).unwrap(),
                    "{} {mode}: x_k outside X_k at k = {}",
                    s.name,
                    st.k
                );
                // |y − x| ≤ Σ|g| component-wise: y is in M = (G_M, x).
                let r: Vec<f64> = (0..3).map(|i| g.row(i).abs().sum()).collect();
                for i in 0..3 {
                    assert!((y[i] - x[i]).abs() <= r[i] + 1e-15);
                }
                checked += 1;
            }
            assert_eq!(outcome.metrics.estimate_misses, 0, "{} {mode}", s.name);
            assert_eq!(outcome.metrics.estimate_resets, 0, "{} {mode}", s.name);
            let widths = outcome.metrics.mean_width;
            for i in 0..3 {
                let m = 2.0 * g.row(i).abs().sum();
                assert!(widths[i] <= m + 1e-9, "{} {mode}: width {i}", s.name);
            }
        }
    }
    assert!(checked > 1000);
}

/// (5.72) at the applied input: every exact successor of a state in X_k lies in X̂_{k+1},
/// for planned-looking inputs, the failure inputs (v = 0 is outside U) and wide headings.
#[test]
fn the_prediction_contains_every_exact_successor() {
    use rand::{Rng, SeedableRng};
    use zonoplan::core::estimator::predict;
    use zonoplan::core::zonotope::Zonotope;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut worst: f64 = 0.0;
    for case in 0..60 {
        let spread = [0.01, 0.05, 0.3][case % 3];
        let g = nalgebra::DMatrix::from_fn(3, 4, |_, _| spread * (rng.random::<f64>() - 0.5));
        let c = DVector::from_vec(vec![
            rng.random::<f64>(),
            rng.random::<f64>(),
            6.0 * rng.random::<f64>(),
        ]);
        let set = Zonotope::new(c, g.clone()).unwrap();
        let u = match case % 4 {
            0 => Input::zeros(),
            1 => Input::new(0.05, 0.0),
            _ => Input::new(2.0 * rng.random::<f64>(), 1.6 * (rng.random::<f64>() - 0.5)),
        };
        let next = predict(&set, &u, 0.1);
        for s in 0..400 {
            // Vertices first (the extreme headings), then interior points.
            let xi: Vec<f64> = (0..4)
                .map(|i| {
                    if s < 16 {
                        if (s >> i) & 1 == 1 {
                            1.0
                        } else {
                            -1.0
                        }
                    } else {
                        2.0 * rng.random::<f64>() - 1.0
                    }
                })
                .collect();
            let x = set.point_at(&DVector::from_vec(xi));
            let y = flow(&State::new(x[0], x[1], x[2]), &u, 0.1);
            let norm = next
                .containment_norm(&DVector::from_column_slice(y.as_slice()))
                .unwrap();
            worst = worst.max(norm);
            assert!(norm <= 1.0 + 1e-9, "case {case}: ‖ξ‖ = {norm}");
        }
    }
    // The bound is not loose: some successor uses most of the set.
    assert!(worst > 0.9, "{worst}");
}
