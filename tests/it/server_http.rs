//! The REST API over a real socket with a real HTTP client (reqwest): every endpoint, the
//! NDJSON stream, each class of bad input, shedding, the compute budget, client disconnects
//! and graceful shutdown.

use std::time::Duration;

use crate::support::http::{assert_problem, client, pointers, post, PROBLEM};
use crate::support::server::eventually;
use crate::support::{plan_request, TestServer};
use serde_json::{json, Value};
use zonoplan::service::runner::RunnerLimits;

#[tokio::test]
async fn plan_returns_the_contract_fields() {
    let server = TestServer::default().await;
    let (status, ct, v) = post(&server, "/v1/plan", &plan_request()).await.parts();
    assert_eq!(status, 200, "{v}");
    assert!(ct.starts_with("application/json"), "{ct}");
    assert_eq!(v["status"], "optimal");
    assert_eq!(v["controls"].as_array().unwrap().len(), 4);
    assert_eq!(v["predicted"].as_array().unwrap().len(), 5);
    assert_eq!(v["model_error"].as_array().unwrap().len(), 5);
    assert_eq!(v["tightening"].as_array().unwrap().len(), 5);
    assert!(v["cost"].as_f64().unwrap() > 0.0);
    assert!(v["solver"]["iterations"].as_u64().unwrap() > 0);
    // The timings are of disjoint parts of the step: each part took time, and the total
    // covers both (1e-6 µs for the rounding of the sum).
    let t = |key: &str| v["timing_us"][key].as_f64().unwrap();
    let (estimation, solve, total) = (t("error_estimation"), t("solve"), t("total"));
    assert!(estimation > 0.0 && solve > 0.0, "{}", v["timing_us"]);
    assert!(total + 1e-6 >= estimation + solve, "{}", v["timing_us"]);
    // Controls lie in u* + U.
    for u in v["controls"].as_array().unwrap() {
        let (vel, w) = (u[0].as_f64().unwrap(), u[1].as_f64().unwrap());
        assert!((0.05..=1.05 + 1e-12).contains(&vel), "{vel}");
        assert!(w.abs() <= std::f64::consts::FRAC_PI_4 + 1e-12, "{w}");
    }
    server.stop().await;
}

#[tokio::test]
async fn a_set_already_across_a_wall_is_infeasible_not_an_error() {
    let server = TestServer::default().await;
    let mut req = plan_request();
    req["walls"]["x_max"] = json!(0.005);
    let (status, _, v) = post(&server, "/v1/plan", &req).await.parts();
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["status"], "infeasible");
    assert!(v["controls"].is_null());
    assert_eq!(v["model_error"].as_array().unwrap().len(), 5);
    server.stop().await;
}

/// Schemathesis's case LmFvA5: a zero input weight on v and a reference 1e6 m away make
/// Clarabel report an optimum with NaN inputs, which `tight` then clamped into its boxes (a
/// panic, a 500). A non-finite solution is a solver failure, and the reply says so.
#[tokio::test]
async fn a_solver_answer_with_nan_inputs_is_a_solver_failure_not_a_500() {
    let server = TestServer::default().await;
    let far = json!([1e6, -1.5423850563229738e-87]);
    let body = json!({
        "reference": [far, far, far, far],
        "config": {"weights": {"input": [0.0, 64.34769233191324]}, "qp_solver": "clarabel"},
        "warm_start": [[1.9391054620064807, 80.25450093374963],
                       [-3.201226420328085e-100, 64.34769233191324],
                       [2.220446049250313e-16, -78.77972328669571]],
        "state": {"center": [-6.0071291693916755e-137, 2.225073858507203e-309, 0.5]},
    });
    let (status, _, v) = post(&server, "/v1/plan", &body).await.parts();
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["status"], "solver_failure", "{v}");
    assert!(v["controls"].is_null());
    let mut verify = body.clone();
    verify["samples"] = json!(100);
    let (status, _, v) = post(&server, "/v1/verify", &verify).await.parts();
    assert_eq!(status, 200, "{v}");
    server.stop().await;
}

#[tokio::test]
async fn health_readiness_metrics_openapi_and_scenarios() {
    let server = TestServer::default().await;
    let c = client();
    let health = c.get(server.url("/healthz")).send().await.unwrap();
    assert_eq!(health.status(), 200);
    let ready = c.get(server.url("/readyz")).send().await.unwrap();
    assert_eq!(ready.status(), 200);
    post(&server, "/v1/plan", &plan_request()).await;
    let metrics = c.get(server.url("/metrics")).send().await.unwrap();
    assert!(metrics.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("text/plain"));
    let text = metrics.text().await.unwrap();
    for name in [
        "zonoplan_http_requests_total{method=\"POST\",route=\"/v1/plan\",status=\"200\"} 1",
        "zonoplan_http_request_duration_seconds_bucket{method=\"POST\",route=\"/v1/plan\",le=\"0.001\"}",
        "zonoplan_solver_iterations_bucket",
        "zonoplan_solver_outcomes_total{status=\"optimal\"} 1",
        "zonoplan_requests_in_flight",
    ] {
        assert!(text.contains(name), "missing {name} in\n{text}");
    }
    let spec = c.get(server.url("/openapi.yaml")).send().await.unwrap();
    assert_eq!(spec.status(), 200);
    assert!(spec.text().await.unwrap().contains("openapi:"));
    let list: Value = c
        .get(server.url("/v1/scenarios"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let all = list["scenarios"].as_array().unwrap();
    assert_eq!(all.len(), 32);
    assert_eq!(all[0]["name"], "default");
    assert_eq!(all[0]["walls"]["x_max"], 0.22);
    let one = c
        .get(server.url("/v1/scenarios/wall-0.15"))
        .send()
        .await
        .unwrap();
    assert_eq!(one.status(), 200);
    let one: Value = one.json().await.unwrap();
    assert_eq!(one["config"]["horizon"], 4);
    let missing = c
        .get(server.url("/v1/scenarios/nope"))
        .send()
        .await
        .unwrap();
    assert_problem(&missing, 404);
    server.stop().await;
}

#[tokio::test]
async fn sessions_whole_and_streamed() {
    let server = TestServer::default().await;
    let (status, _, v) = post(
        &server,
        "/v1/sessions",
        &json!({"scenario": "wall-0.15", "config": {"error_bound": "thesis"}}),
    )
    .await
    .parts();
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["steps"].as_array().unwrap().len(), 30);
    assert_eq!(v["metrics"]["steps"], 30);
    assert_eq!(v["metrics"]["min_error_step"], 25);
    assert!((v["metrics"]["min_position_error"].as_f64().unwrap() - 0.0749).abs() < 0.0015);
    assert!(v["steps"][0].get("plan").is_none());

    let res = client()
        .post(server.url("/v1/sessions"))
        .header("accept", "application/x-ndjson")
        .json(&json!({"scenario": "default", "include_plans": true}))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    assert_eq!(res.headers()["content-type"], "application/x-ndjson");
    let text = res.text().await.unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 31);
    assert_eq!(lines[0]["k"], 0);
    assert_eq!(lines[0]["plan"]["predicted"].as_array().unwrap().len(), 5);
    assert_eq!(lines[30]["metrics"]["steps"], 30);
    assert_eq!(lines[30]["metrics"]["violations"], 0);
    server.stop().await;
}

#[tokio::test]
async fn each_class_of_bad_input_is_a_problem_naming_the_field() {
    let server = TestServer::default().await;
    let c = client();
    // Malformed JSON.
    let res = c
        .post(server.url("/v1/plan"))
        .body("{not json")
        .send()
        .await
        .unwrap();
    assert_problem(&res, 400);
    // A number JSON cannot hold as f64.
    let res = c
        .post(server.url("/v1/plan"))
        .body(r#"{"state": {"center": [0, 0, 1e999]}, "reference": [0, 1]}"#)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 400);
    let v: Value = res.json().await.unwrap();
    assert_eq!(pointers(&v), ["/state/center/2"]);

    let with_config = |config: Value| json!({"state": {"center": [0, 0, 0]}, "reference": [0, 1], "config": config});
    let cases: Vec<(Value, u16, &str)> = vec![
        (
            json!({"state": {"center": [0, 0, 0]}, "reference": [0, 1], "extra": 1}),
            400,
            "/extra",
        ),
        (
            json!({"state": {"center": [0, 0]}, "reference": [0, 1]}),
            422,
            "/state/center",
        ),
        (
            json!({"state": {"center": [0, 0, 0], "generators": [[1, 0]]}, "reference": [0, 1]}),
            422,
            "/state/generators/0",
        ),
        (
            json!({"state": {"center": [0, 0, 0]}, "reference": [0, 1, 2]}),
            422,
            "/reference",
        ),
        (
            json!({"state": {"center": [2e6, 0, 0]}, "reference": [0, 1]}),
            422,
            "/state/center/0",
        ),
        (with_config(json!({"step": 0})), 422, "/config/step"),
        (with_config(json!({"step": -1})), 422, "/config/step"),
        (with_config(json!({"horizon": 0})), 422, "/config/horizon"),
        (with_config(json!({"horizon": 65})), 422, "/config/horizon"),
        (with_config(json!({"horizon": -1})), 400, "/config/horizon"),
        (
            with_config(json!({"error_bound": "loose"})),
            422,
            "/config/error_bound",
        ),
        (
            with_config(json!({"input_limits": {"dv_max": 0}})),
            422,
            "/config/input_limits/dv_max",
        ),
        (
            with_config(json!({"weights": {"input": [-1, 0]}})),
            422,
            "/config/weights/input",
        ),
        (
            json!({"state": {"center": [0, 0, 0]}, "reference": [0, 1], "walls": {"x_min": 1, "x_max": 0}}),
            422,
            "/walls/x_min",
        ),
        (
            json!({"state": {"center": [0, 0, 0]}, "reference": [0, 1], "walls": {"x_max": 5e6}}),
            422,
            "/walls/x_max",
        ),
    ];
    for (body, status, pointer) in cases {
        let (s, ct, v) = post(&server, "/v1/plan", &body).await.parts();
        assert_eq!(s, status, "{body} -> {v}");
        assert_eq!(ct, PROBLEM, "{body}");
        assert!(
            pointers(&v).iter().any(|p| p == pointer),
            "{body}: want {pointer} in {v}"
        );
        assert_eq!(v["status"], status);
    }
    // Several bad fields are all named.
    let (_, _, v) = post(
        &server,
        "/v1/plan",
        &json!({"state": {"center": [0, 0]}, "reference": [0], "config": {"horizon": 99}}),
    )
    .await
    .parts();
    assert_eq!(pointers(&v).len(), 3, "{v}");

    let session_cases: Vec<(Value, &str)> = vec![
        (json!({"scenario": "nope"}), "/scenario"),
        (json!({"duration": 1e5}), "/duration"),
        (json!({"duration": 0}), "/duration"),
        (
            json!({"measurement": {"update": "blend"}}),
            "/measurement/update",
        ),
        (
            json!({"measurement": {"generators": [[0.01, 0]]}}),
            "/measurement/generators/0",
        ),
    ];
    for (body, pointer) in session_cases {
        let (s, ct, v) = post(&server, "/v1/sessions", &body).await.parts();
        assert_eq!(s, 422, "{body} -> {v}");
        assert_eq!(ct, PROBLEM);
        assert!(
            pointers(&v).iter().any(|p| p == pointer),
            "{body}: want {pointer} in {v}"
        );
    }
    // Wrong method, unknown route.
    let res = c.delete(server.url("/v1/plan")).send().await.unwrap();
    assert_problem(&res, 405);
    let res = c.get(server.url("/v2/plan")).send().await.unwrap();
    assert_problem(&res, 404);
    server.stop().await;
}

#[tokio::test]
async fn size_limits_hold_at_and_beyond_the_boundary() {
    let server = TestServer::default().await;
    // Maximum horizon and generator count are accepted; one more is refused.
    let mut req = plan_request();
    // No wall: at N = 64 the sound tube is wider than any nearby wall allows.
    req["walls"] = json!({});
    req["config"]["horizon"] = json!(64);
    let gens: Vec<Value> = (0..64)
        .map(|i| {
            json!([
                1e-4 * (i % 3 == 0) as u8 as f64,
                1e-4 * (i % 3 == 1) as u8 as f64,
                1e-4 * (i % 3 == 2) as u8 as f64
            ])
        })
        .collect();
    req["state"]["generators"] = json!(gens);
    let (s, _, v) = post(&server, "/v1/plan", &req).await.parts();
    assert_eq!(s, 200, "{v}");
    assert_eq!(v["status"], "optimal", "{v}");
    assert_eq!(v["predicted"].as_array().unwrap().len(), 65);
    let mut more = req.clone();
    more["config"]["horizon"] = json!(65);
    let (s, _, v) = post(&server, "/v1/plan", &more).await.parts();
    assert_eq!(s, 422);
    assert!(
        v["detail"].as_str().unwrap().contains("64"),
        "the limit is stated: {v}"
    );
    let mut more = req.clone();
    more["state"]["generators"]
        .as_array_mut()
        .unwrap()
        .push(json!([0, 0, 0]));
    let (s, _, v) = post(&server, "/v1/plan", &more).await.parts();
    assert_eq!(s, 422);
    assert!(v["detail"].as_str().unwrap().contains("at most 64"), "{v}");
    // Steps: 10,000 accepted (h = 0.1, 1000 s), one more step refused.
    let (s, _, v) = post(&server, "/v1/sessions", &json!({"duration": 1000.1}))
        .await
        .parts();
    assert_eq!(s, 422, "{}", v["detail"]);
    assert!(v["detail"].as_str().unwrap().contains("10000"), "{v}");
    // The body limit.
    let big = format!(
        r#"{{"scenario": "default", "pad": "{}"}}"#,
        "x".repeat(1 << 20)
    );
    let res = client()
        .post(server.url("/v1/sessions"))
        .body(big)
        .send()
        .await
        .unwrap();
    assert_problem(&res, 413);
    let v: Value = res.json().await.unwrap();
    assert!(v["detail"].as_str().unwrap().contains("1048576"), "{v}");
    server.stop().await;
}

#[tokio::test]
async fn excess_load_is_shed_at_once_with_503() {
    let server = TestServer::one_slot().await;
    // Hold the only slot with a streamed session held at its second step.
    server.gate.allow(1);
    let res = client()
        .post(server.url("/v1/sessions"))
        .header("accept", "application/x-ndjson")
        .json(&json!({"scenario": "step-0.05", "duration": 400}))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    assert!(server.steps_held(1).await);
    let started = std::time::Instant::now();
    let shed = client()
        .post(server.url("/v1/plan"))
        .json(&plan_request())
        .send()
        .await
        .unwrap();
    assert_eq!(shed.status(), 503);
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "shed at once, not queued"
    );
    assert_eq!(shed.headers()["retry-after"], "1");
    assert_eq!(shed.headers()["content-type"], PROBLEM);
    drop(res);
    // The disconnected stream stops within a step and frees the slot.
    assert!(server.in_flight_reaches(0).await);
    let ok = client()
        .post(server.url("/v1/plan"))
        .json(&plan_request())
        .send()
        .await
        .unwrap();
    assert_eq!(ok.status(), 200);
    let metrics = client()
        .get(server.url("/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        metrics.contains("zonoplan_requests_shed_total{transport=\"http\"} 1"),
        "{metrics}"
    );
    server.stop().await;
}

#[tokio::test]
async fn the_compute_budget_ends_long_work_with_504() {
    let limits = RunnerLimits {
        budget: Duration::from_millis(50),
        ..RunnerLimits::default()
    };
    let server = TestServer::start(limits, Duration::ZERO).await;
    // The run is held at its first step, so its budget ends it whatever the machine's speed.
    server.gate.allow(0);
    let started = std::time::Instant::now();
    let (s, ct, v) = post(
        &server,
        "/v1/sessions",
        &json!({"scenario": "step-0.05", "duration": 500}),
    )
    .await
    .parts();
    assert_eq!(s, 504, "{v}");
    assert_eq!(ct, PROBLEM);
    assert!(started.elapsed() < Duration::from_secs(5));
    // A streamed run ends with a problem line.
    let text = client()
        .post(server.url("/v1/sessions"))
        .header("accept", "application/x-ndjson")
        .json(&json!({"scenario": "step-0.05", "duration": 500}))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let last: Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(last["error"]["status"], 504, "{last}");
    server.stop().await;
}

#[tokio::test]
async fn a_disconnected_whole_json_session_stops() {
    let server = TestServer::default().await;
    server.gate.allow(0);
    let url = server.url("/v1/sessions");
    let request = tokio::spawn(async move {
        client()
            .post(url)
            .json(&json!({"scenario": "step-0.05", "duration": 500}))
            .send()
            .await
    });
    // The run is in flight, held at its first step until its client leaves.
    assert!(server.steps_held(1).await);
    request.abort();
    assert!(request.await.unwrap_err().is_cancelled());
    assert!(server.in_flight_reaches(0).await);
    assert_eq!(server.gate.held(), 0, "the held run has stopped");
    server.stop().await;
}

/// A 1,200-step whole-JSON session, held at its first step on the server's gate.
async fn held_session(server: &TestServer) -> tokio::task::JoinHandle<reqwest::Response> {
    server.gate.allow(0);
    let url = server.url("/v1/sessions");
    let in_flight = tokio::spawn(async move {
        client()
            .post(url)
            .json(&json!({"scenario": "step-0.05", "duration": 60}))
            .send()
            .await
            .unwrap()
    });
    assert!(server.steps_held(1).await);
    in_flight
}

/// During the drain pause only readiness says no: work is still admitted and served. The
/// pause is far longer than the test (so no request of the test can outlast it, however
/// slow the machine); the test leaves before it ends.
#[tokio::test]
async fn during_the_drain_pause_readiness_says_no_and_work_is_served() {
    // Two compute slots whatever the cores: the held session keeps one, the plan takes the other.
    let limits = RunnerLimits {
        compute_threads: 2,
        ..RunnerLimits::default()
    };
    let server = TestServer::start(limits, Duration::from_secs(15)).await;
    let in_flight = held_session(&server).await;
    server.state.begin_shutdown();
    let ready = client().get(server.url("/readyz")).send().await.unwrap();
    assert_problem(&ready, 503);
    let served = client()
        .post(server.url("/v1/plan"))
        .json(&plan_request())
        .send()
        .await
        .unwrap();
    assert_eq!(served.status(), 200);
    server.gate.release();
    let res = in_flight.await.unwrap();
    assert_eq!(res.status(), 200, "in-flight work finishes");
    let v: Value = res.json().await.unwrap();
    assert_eq!(v["metrics"]["steps"], 1200);
    server.task.abort();
}

/// Once the listeners close, work in flight still finishes and is answered, then the server
/// exits cleanly: the session is held on the gate across the close and let go after it.
#[tokio::test]
async fn shutdown_drains_in_flight_work_and_exits() {
    let server = TestServer::start(RunnerLimits::default(), Duration::ZERO).await;
    let in_flight = held_session(&server).await;
    server.state.begin_shutdown();
    // The listeners close at once (no pause): a new connection is refused.
    let http = server.http;
    assert!(
        eventually(Duration::from_secs(20), || std::net::TcpStream::connect(
            http
        )
        .is_err())
        .await,
        "the REST listener closed"
    );
    server.gate.release();
    let res = in_flight.await.unwrap();
    assert_eq!(res.status(), 200, "in-flight work finishes");
    let v: Value = res.json().await.unwrap();
    assert_eq!(v["metrics"]["steps"], 1200);
    tokio::time::timeout(Duration::from_secs(20), server.task)
        .await
        .unwrap()
        .unwrap()
        .unwrap();
}

#[tokio::test]
async fn a_panicking_handler_answers_problem_json_500() {
    use axum::routing::get;
    use tower::ServiceExt;
    let state = zonoplan::service::AppState::new(
        zonoplan::service::PlannerService::default(),
        RunnerLimits::default(),
    );
    let routes = axum::Router::new().route(
        "/boom",
        get(|| async {
            if true {
                panic!("boom");
            }
            "unreachable"
        }),
    );
    let app = zonoplan::http::with_middleware(routes, state);
    let res = app
        .oneshot(
            axum::http::Request::get("/boom")
                .body(axum::body::Body::empty())
                .unwrap(),
        )
        .await
        .unwrap();
    assert_eq!(res.status(), 500);
    assert_eq!(res.headers()["content-type"], PROBLEM);
    let body = http_body_util::BodyExt::collect(res.into_body())
        .await
        .unwrap()
        .to_bytes();
    let v: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(v["status"], 500);
    assert!(
        !v["detail"].as_str().unwrap().contains("boom"),
        "no internals leak: {v}"
    );
}

/// A session whose vehicle starts across the wall has no plan and nothing certified at any
/// step: each is answered `certificate: none` and counted in
/// `zonoplan_uncertified_steps_total`, which starts at 0.
#[tokio::test]
async fn uncertified_session_steps_are_counted_in_prometheus() {
    let server = TestServer::default().await;
    let c = client();
    let read = || async {
        c.get(server.url("/metrics"))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap()
    };
    let before = read().await;
    assert!(
        before.contains("zonoplan_uncertified_steps_total{transport=\"http\"} 0"),
        "{before}"
    );
    let (status, _, v) = post(
        &server,
        "/v1/sessions",
        &json!({
            "scenario": "default",
            "duration": 0.3,
            "initial_state": {"center": [0.25, 0.0, 1.2566370614359172],
                              "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        }),
    )
    .await
    .parts();
    assert_eq!(status, 200, "{v}");
    for step in v["steps"].as_array().unwrap() {
        assert_eq!(step["certificate"], "none", "{step}");
        assert_eq!(step["certified"], false, "{step}");
        assert_eq!(step["applied"], "operating_input", "{step}");
    }
    assert_eq!(v["metrics"]["uncertified_steps"], 3);
    let after = read().await;
    assert!(
        after.contains("zonoplan_uncertified_steps_total{transport=\"http\"} 3"),
        "{after}"
    );
    server.stop().await;
}
