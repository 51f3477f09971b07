//! Paths at a speed (docs/api.md, "Paths at a speed"), measured: on a straight path the
//! reference of predicted step j of step k is exactly the point v·(k + j)·h along it, then
//! the path's end; a vehicle held back by a box is given references no farther ahead than it
//! can follow, not the schedule's; the `path-speed` preset reaches the path's end when the
//! speed says and sooner than the same waypoints followed one by one; the path metrics of a
//! run whose centres are known in closed form; the docs' worked example; every bad speed a
//! 422 and an INVALID_ARGUMENT naming the field; the preset and the metrics on the wire.

use serde_json::{json, Value};

use zonoplan::api::json::SessionRequestJson;
use zonoplan::core::config::Reference;
use zonoplan::core::path::{timed_arc_lengths, Polyline};
use zonoplan::core::session::SessionStep;
use zonoplan::grpc::{convert, pb};

use crate::support::grpc::{collect_session, planner};
use crate::support::http::{ok, post, post_text};
use crate::support::requests::{serve_session, session_request};
use crate::support::TestServer;

/// The waypoints of the `path-speed` preset.
const PRESET_WAYPOINTS: [[f64; 2]; 3] = [[0.3, 0.6], [0.0, 1.2], [0.3, 1.8]];

/// p_ref of predicted steps 1..=N of a session step at a speed.
#[track_caller]
fn per_step(step: &SessionStep) -> &[[f64; 2]] {
    match &step.reference {
        Reference::PerStep(list) => list,
        Reference::Point(p) => panic!("k = {}: one reference {p:?}, not one per step", step.k),
    }
}

#[test]
fn on_a_straight_path_step_j_aims_at_v_times_k_plus_j_h_then_at_the_end() {
    // From the start (0, 0) to (0, 2) at 0.2 m/s: the schedule reaches the end at 10 s; the
    // run lasts 12 s. u* = 0.05 m/s, dv_max = 1: the vehicle can keep up (v_max = 1.05).
    let (v, h, n, end) = (0.2, 0.1, 4, 2.0);
    let req = session_request(json!({
        "scenario": "no-wall", "duration": 12.0,
        "path": {"waypoints": [[0.0, end]], "speed": v}
    }));
    assert_eq!((req.spec.config.step, req.spec.config.horizon), (h, n));
    let (steps, outcome) = serve_session(&req);
    assert_eq!(steps.len(), 120);
    for s in &steps {
        let refs = per_step(s);
        assert_eq!(refs.len(), n, "k = {}", s.k);
        for (i, r) in refs.iter().enumerate() {
            let j = i + 1;
            let y = (v * ((s.k + j) as f64 * h)).min(end);
            assert_eq!(r[0], 0.0, "k = {} j = {j}: {r:?}", s.k);
            assert!(
                (r[1] - y).abs() <= 1e-12,
                "k = {} j = {j}: {r:?}, the schedule says y = {y}",
                s.k
            );
        }
        // The step's target is the terminal reference.
        assert_eq!(s.target, refs[n - 1], "k = {}", s.k);
        // The clamp: once the schedule has passed the end every reference is the end itself.
        if s.k >= 100 {
            assert!(
                refs.iter().all(|r| *r == [0.0, end]),
                "k = {}: {refs:?}",
                s.k
            );
        }
    }
    let m = outcome.metrics;
    let path = m.path.expect("path metrics");
    // Within switch_radius (0.05 m) of the end once the schedule is: (2 − 0.05) / 0.2.
    let t = path.time_to_end.expect("the end is reached");
    assert!((9.75..=10.5).contains(&t), "time to the end {t} s");
    assert_eq!(m.violations, 0);
}

#[test]
fn a_vehicle_held_back_by_a_box_is_not_given_a_reference_running_away() {
    // A box across the whole way at y = 1: the schedule (0.25 m/s) passes it at 4 s and is
    // at the end (0, 2) from 8 s on, but the vehicle (u* = 0, dv_max = 0.3: v_max = 0.3)
    // cannot pass. N = 6, h = 0.1.
    let (v, h, n, v_max, end) = (0.25, 0.1, 6, 0.3, 2.0);
    let req = session_request(json!({
        "scenario": "doorway", "duration": 10.0,
        "obstacles": [{"kind": "polygon",
                       "vertices": [[-1.5, 1.0], [1.5, 1.0], [1.5, 1.1], [-1.5, 1.1]]}],
        "path": {"waypoints": [[0.0, end]], "speed": v}
    }));
    assert_eq!((req.spec.config.step, req.spec.config.horizon), (h, n));
    let (steps, outcome) = serve_session(&req);
    assert_eq!(outcome.metrics.violations, 0);
    // The progress s_k on the straight path: the centre's y, never back, within [0, L].
    let mut progress = 0.0f64;
    let mut capped = 0;
    for s in &steps {
        let c = s.state.center();
        assert!(c[1] < 1.0, "k = {}: the centre passed the box at {c}", s.k);
        progress = c[1].clamp(progress, end);
        for (i, r) in per_step(s).iter().enumerate() {
            let j = i + 1;
            let scheduled = v * ((s.k + j) as f64 * h);
            let followable = progress + j as f64 * h * v_max;
            let want = scheduled.min(followable).min(end);
            assert!(
                (r[1] - want).abs() <= 1e-12 && r[0] == 0.0,
                "k = {} j = {j}: {r:?}, want y = {want}",
                s.k
            );
            if followable < scheduled.min(end) {
                capped += 1;
            }
        }
    }
    assert!(capped > 100, "the follow limit bound {capped} times only");
    // The last step: the schedule alone would aim at the end, 2 m; the reference is within
    // N h v_max of where the held vehicle is, short of y = 1 + 0.18.
    let last = steps.last().unwrap();
    assert_eq!((v * ((last.k + n) as f64 * h)).min(end), end);
    assert!(
        last.target[1] <= 1.0 + n as f64 * h * v_max,
        "{:?}",
        last.target
    );
    assert_eq!(outcome.metrics.path.unwrap().time_to_end, None);
}

/// L of the preset's polyline, from the start (0, 0) (m).
fn preset_length() -> f64 {
    let line = Polyline::new([0.0, 0.0], &PRESET_WAYPOINTS);
    line.length()
}

#[test]
fn the_path_speed_preset_keeps_to_its_schedule_and_beats_waypoint_by_waypoint() {
    // switch_radius 0.1: the end counts as reached 0.1 m before it.
    let (l, r) = (preset_length(), 0.1);
    assert!((l - 3.0 * 0.45f64.sqrt()).abs() < 1e-12);
    let mut at_speed = Vec::new();
    for v in [0.2, 0.4] {
        let req = session_request(json!({
            "scenario": "path-speed", "duration": 12.0,
            "path": {"waypoints": PRESET_WAYPOINTS, "switch_radius": r, "speed": v}
        }));
        let m = serve_session(&req).1.metrics;
        assert_eq!(m.violations, 0, "{v} m/s");
        let path = m.path.expect("path metrics");
        let t = path.time_to_end.expect("the end is reached");
        // The schedule is there at (L − r) / v; the vehicle half a second later at most.
        let due = (l - r) / v;
        assert!(
            (due..=due + 0.5).contains(&t),
            "{v} m/s: at the end at {t} s, due at {due} s"
        );
        at_speed.push(t);
    }
    // The preset as shipped is the 0.4 m/s run.
    let shipped = serve_session(&session_request(
        json!({"scenario": "path-speed", "duration": 12.0}),
    ));
    assert_eq!(
        shipped.1.metrics.path.unwrap().time_to_end,
        Some(at_speed[1])
    );
    // The same waypoints one by one: u* = 0 and each waypoint a target in turn; the run
    // reaches the end more than a second later than at 0.4 m/s.
    let req = session_request(json!({
        "scenario": "path-speed", "duration": 12.0,
        "path": {"waypoints": PRESET_WAYPOINTS, "switch_radius": r}
    }));
    let (steps, outcome) = serve_session(&req);
    assert!(steps
        .iter()
        .all(|s| matches!(s.reference, Reference::Point(p) if p == s.target)));
    let t = outcome.metrics.path.unwrap().time_to_end.expect("reached");
    assert!(
        t > at_speed[1] + 1.0,
        "one by one {t} s, at 0.4 m/s {} s",
        at_speed[1]
    );
}

#[test]
fn the_path_metrics_of_a_straight_run_are_known_in_closed_form() {
    // The actuator fails at step 0 with `nominal`: u = u* = (0.05, 0) throughout, so the
    // centres run straight along the initial heading θ_0, c_k = 0.005 k (cos θ_0, sin θ_0).
    // The path ends at c_20 with switch_radius 0.007: c_19 (5 mm from it) is the first
    // within; up to c_20 the centres lie on the polyline, after it 0.005 (k − 20) from its end.
    let theta: f64 = 1.2566370614359172;
    let c = |k: f64| [0.005 * k * theta.cos(), 0.005 * k * theta.sin()];
    let req = session_request(json!({
        "scenario": "no-wall", "duration": 3.0,
        "failure": {"at_step": 0, "mode": "nominal"},
        "path": {"waypoints": [c(20.0)], "switch_radius": 0.007}
    }));
    let (steps, outcome) = serve_session(&req);
    for s in &steps {
        let x = s.state.center();
        let want = c(s.k as f64);
        assert!((x[0] - want[0]).abs() < 1e-12 && (x[1] - want[1]).abs() < 1e-12);
    }
    let path = outcome.metrics.path.expect("path metrics");
    assert_eq!(path.time_to_end, Some(19.0 * 0.1));
    // States 0..=30: the distances 0 (k ≤ 20), then 0.005, ..., 0.05.
    assert!((path.max_distance - 0.05).abs() < 1e-12, "{path:?}");
    assert!(
        (path.mean_distance - 0.005 * 55.0 / 31.0).abs() < 1e-12,
        "{path:?}"
    );
    // A session without a path has none.
    let plain = serve_session(&session_request(
        json!({"scenario": "no-wall", "duration": 0.5}),
    ));
    assert_eq!(plain.1.metrics.path, None);
}

#[test]
fn the_worked_example_of_the_docs() {
    // docs/api.md, "Paths at a speed": start (0, 0), waypoint (0, 2), v = 0.4 m/s,
    // h = 0.1 s, N = 4, v_max = 0.05 + 1.
    let line = Polyline::new([0.0, 0.0], &[[0.0, 2.0]]);
    let sigma = |k: usize, centre: [f64; 2]| -> Vec<f64> {
        let (s_k, _) = line.project(centre, 0.0);
        timed_arc_lengths(&line, 0.4, 0.05 + 1.0, (k, s_k), 0.1, 4).collect()
    };
    for (k, centre, want) in [
        (10, [0.01, 0.38], [0.44, 0.48, 0.52, 0.56]),
        (30, [0.0, 0.9], [1.005, 1.11, 1.215, 1.32]),
        (50, [0.0, 1.96], [2.0; 4]),
    ] {
        let got = sigma(k, centre);
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "k = {k}: {got:?} against {want:?}");
        }
        for (s, w) in got.iter().zip(want) {
            let p = line.point_at(*s);
            assert!(p[0] == 0.0 && (p[1] - w).abs() < 1e-12, "k = {k}: {p:?}");
        }
    }
}

#[tokio::test]
async fn every_bad_speed_is_a_422_and_an_invalid_argument_naming_path_speed() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    let with_speed = |speed: f64| pb::SessionRequest {
        path: Some(pb::Path {
            waypoints: vec![pb::Vector {
                values: vec![0.0, 1.0],
            }],
            switch_radius: None,
            speed: Some(speed),
        }),
        ..Default::default()
    };
    for speed in [0.0, -0.4, 100.5, 1e300] {
        let body = json!({"path": {"waypoints": [[0, 1]], "speed": speed}});
        let problems = post(&server, "/v1/sessions", &body).await.problem(422);
        assert!(
            problems
                .iter()
                .any(|(p, d)| p == "/path/speed" && d.contains("at most 100")),
            "{speed}: {problems:?}"
        );
        let wire: SessionRequestJson = serde_json::from_value(body).unwrap();
        let status = collect_session(&mut client, convert::session_request_out(&wire))
            .await
            .unwrap_err();
        assert_eq!(status.code(), tonic::Code::InvalidArgument, "{speed}");
        assert!(crate::support::grpc::violations(&status).contains(&"path.speed".to_string()));
    }
    // Not a number over JSON: the body does not parse, and the reply is a problem naming no
    // panic; non-finite numbers only travel over gRPC.
    let reply = post_text(
        &server,
        "/v1/sessions",
        r#"{"path": {"waypoints": [[0, 1]], "speed": "fast"}}"#.into(),
        None,
    )
    .await;
    assert!(reply.status == 400 || reply.status == 422, "{}", reply.text);
    for speed in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let status = collect_session(&mut client, with_speed(speed))
            .await
            .unwrap_err();
        let fields = crate::support::grpc::violations(&status);
        assert!(
            fields.contains(&"path.speed".to_string()),
            "{speed}: {fields:?}"
        );
    }
    // The limit itself is a speed.
    let (steps, summary) = collect_session(&mut client, with_speed(100.0))
        .await
        .unwrap();
    assert_eq!(steps.len(), 30);
    assert!(summary.unwrap().metrics.unwrap().path.is_some());
    server.stop().await;
}

#[tokio::test]
async fn the_preset_its_speed_and_the_path_metrics_on_the_wire() {
    let server = TestServer::default().await;
    let mut client = planner(&server).await;
    // The preset lists its speed over REST and gRPC.
    let one: Value = reqwest::get(server.url("/v1/scenarios/path-speed"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(one["path"]["speed"], 0.4);
    assert_eq!(one["path"]["waypoints"], json!(PRESET_WAYPOINTS));
    let list = client
        .list_scenarios(pb::ListScenariosRequest {})
        .await
        .unwrap()
        .into_inner();
    let preset = list
        .scenarios
        .iter()
        .find(|s| s.name == "path-speed")
        .expect("listed");
    assert_eq!(preset.path.as_ref().unwrap().speed, Some(0.4));
    // A shortened run: the same bits over REST and gRPC, path metrics included; the end is
    // not reached in 2 s, so `time_to_path_end` is present and null.
    let body = json!({"scenario": "path-speed", "duration": 2.0});
    let rest: Value = ok(&server, "/v1/sessions", &body).await;
    let m = &rest["metrics"];
    assert!(
        m["time_to_path_end"].is_null() && m.as_object().unwrap().contains_key("time_to_path_end")
    );
    assert!(m["max_path_distance"].as_f64().unwrap() > 0.0);
    assert!(m["mean_path_distance"].as_f64().unwrap() <= m["max_path_distance"].as_f64().unwrap());
    // Each step's target is its plan's terminal reference, moving along the path.
    let ys: Vec<f64> = rest["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["target"][1].as_f64().unwrap())
        .collect();
    assert!(ys.windows(2).all(|w| w[1] >= w[0]) && ys[0] > 0.0, "{ys:?}");
    let wire: SessionRequestJson = serde_json::from_value(body.clone()).unwrap();
    let (_, summary) = collect_session(&mut client, convert::session_request_out(&wire))
        .await
        .unwrap();
    let mut grpc = summary.unwrap().metrics.unwrap();
    let mut rest_m = convert::metrics(&serde_json::from_value(m.clone()).unwrap());
    (grpc.elapsed_ms, rest_m.elapsed_ms) = (0.0, 0.0);
    assert_eq!(grpc, rest_m);
    let path = grpc.path.expect("path metrics over gRPC");
    assert_eq!(path.time_to_path_end, None);
    assert_eq!(
        Some(path.max_path_distance),
        m["max_path_distance"].as_f64()
    );
    // The NDJSON summary carries them; a session without a path has none of them.
    let text = post_text(
        &server,
        "/v1/sessions",
        body.to_string(),
        Some("application/x-ndjson"),
    )
    .await
    .text;
    let summary: Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(
        summary["metrics"]["max_path_distance"],
        m["max_path_distance"]
    );
    assert!(summary["metrics"]
        .as_object()
        .unwrap()
        .contains_key("time_to_path_end"));
    let plain: Value = ok(&server, "/v1/sessions", &json!({"scenario": "default"})).await;
    for key in [
        "time_to_path_end",
        "max_path_distance",
        "mean_path_distance",
    ] {
        assert!(
            !plain["metrics"].as_object().unwrap().contains_key(key),
            "{key}"
        );
    }
    server.stop().await;
}
