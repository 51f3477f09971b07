//! Every endpoint stops at its deadline (504, its compute slot freed), and metric labels
//! stay within fixed sets whatever a client sends.

use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use http_body_util::BodyExt;
use serde_json::{json, Value};
use tower::ServiceExt;
use zonoplan::service::gate::StepGate;
use zonoplan::service::runner::RunnerLimits;
use zonoplan::service::{AppState, PlannerService};

use crate::support::requests::plan_request;

/// One compute slot with `budget`, and a gate that holds every computation at its start
/// until its deadline has passed (so the deadline is met whatever the machine's speed).
fn state(budget: Duration) -> (AppState, Arc<StepGate>) {
    let gate = StepGate::closed();
    (open_state(budget).with_work_gate(gate.clone()), gate)
}

/// The same limits with nothing held.
fn open_state(budget: Duration) -> AppState {
    AppState::new(
        PlannerService::default(),
        RunnerLimits {
            max_in_flight: 8,
            compute_threads: 1,
            budget,
        },
    )
}

async fn call(
    state: &AppState,
    method: Method,
    path: &str,
    body: &Value,
    accept: &str,
) -> (StatusCode, Value, Duration) {
    let req = Request::builder()
        .method(method)
        .uri(path)
        .header("content-type", "application/json")
        .header("accept", accept)
        .body(Body::from(body.to_string()))
        .unwrap();
    let started = Instant::now();
    let res = zonoplan::http::router(state.clone())
        .oneshot(req)
        .await
        .unwrap();
    let status = res.status();
    let bytes = res.into_body().collect().await.unwrap().to_bytes();
    let v = serde_json::from_slice(&bytes).unwrap_or(Value::Null);
    (status, v, started.elapsed())
}

fn plan_body(horizon: u64) -> Value {
    let mut body = plan_request();
    body["config"]["horizon"] = json!(horizon);
    body
}

/// A 64-generator position set under 64 constraints: each of its 512 directions is one
/// conic program of milliseconds, far beyond the budgets below.
fn heavy_propagate() -> Value {
    let n = 64;
    let generators: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let a = i as f64 * 0.37;
            [0.002 * a.cos(), 0.002 * a.sin()]
        })
        .collect();
    let matrix: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row = vec![0.0; n];
            row[i] = 1.0;
            row[(i + 1) % n] = -0.5;
            row
        })
        .collect();
    json!({
        "position_set": {"center": [0, 0], "generators": generators,
                         "constraints": {"matrix": matrix, "vector": vec![0.1; n]}},
        "heading": {"nominal": 0.6, "deviation": 0.3},
        "input": [1.0, 0.78], "step": 0.5, "model": "exact", "directions": 512
    })
}

/// After a deadline: nothing in flight, and the one compute slot serves the next request
/// (with the gate open, so the plan runs within the same short budget).
async fn slot_freed(state: &AppState, gate: &StepGate) {
    assert_eq!(state.runner.in_flight(), 0);
    gate.release();
    let (status, v, _) = call(
        state,
        Method::POST,
        "/v1/plan",
        &plan_body(4),
        "application/json",
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{v}");
}

fn assert_deadline(status: StatusCode, v: &Value, elapsed: Duration, budget: Duration) {
    assert_eq!(status, StatusCode::GATEWAY_TIMEOUT, "{v}");
    assert_eq!(v["type"], "urn:zonoplan:problem:deadline-exceeded", "{v}");
    // Stopped at the deadline, not at the end of the work (which takes seconds): the work
    // was held at its start until the deadline had passed, so a reply that is not a 504
    // means the work ignored its deadline.
    assert!(elapsed < budget + Duration::from_millis(900), "{elapsed:?}");
}

#[tokio::test]
async fn plan_stops_at_the_deadline() {
    let budget = Duration::from_nanos(1);
    let (s, _held) = state(budget);
    for accept in ["application/json", "image/svg+xml"] {
        let (status, v, elapsed) = call(&s, Method::POST, "/v1/plan", &plan_body(64), accept).await;
        assert_deadline(status, &v, elapsed, budget);
    }
    assert_eq!(s.runner.in_flight(), 0);
}

#[tokio::test]
async fn propagate_stops_at_the_deadline_and_frees_its_slot() {
    let budget = Duration::from_millis(40);
    let (s, gate) = state(budget);
    for accept in ["application/json", "image/svg+xml"] {
        let (status, v, elapsed) = call(
            &s,
            Method::POST,
            "/v1/propagate",
            &heavy_propagate(),
            accept,
        )
        .await;
        assert_deadline(status, &v, elapsed, budget);
    }
    slot_freed(&s, &gate).await;
    // With time enough, the same request succeeds: the 504 was the budget, not the input.
    let roomy = open_state(Duration::from_secs(120));
    let (status, v, _) = call(
        &roomy,
        Method::POST,
        "/v1/propagate",
        &heavy_propagate(),
        "application/json",
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{v}");
}

#[tokio::test]
async fn verify_stops_at_the_deadline_and_frees_its_slot() {
    let budget = Duration::from_millis(20);
    let (s, gate) = state(budget);
    let mut body = json!({ "samples": 100_000, "seed": 1 });
    for (k, v) in plan_body(16).as_object().unwrap() {
        body[k] = v.clone();
    }
    let (status, v, elapsed) =
        call(&s, Method::POST, "/v1/verify", &body, "application/json").await;
    assert_deadline(status, &v, elapsed, budget);
    slot_freed(&s, &gate).await;
}

#[tokio::test]
async fn sessions_stop_at_the_deadline_and_free_their_slot() {
    let budget = Duration::from_millis(30);
    let (s, gate) = state(budget);
    let body = json!({"duration": 1000});
    for accept in ["application/json", "image/svg+xml"] {
        let (status, v, elapsed) = call(&s, Method::POST, "/v1/sessions", &body, accept).await;
        assert_deadline(status, &v, elapsed, budget);
    }
    slot_freed(&s, &gate).await;
}

#[tokio::test]
async fn made_up_methods_do_not_mint_metric_series() {
    let s = open_state(Duration::from_secs(5));
    for i in 0..20 {
        let method = Method::from_bytes(format!("BOGUS{i}").as_bytes()).unwrap();
        let (status, _, _) = call(&s, method, "/v1/plan", &json!({}), "application/json").await;
        assert_eq!(status, StatusCode::METHOD_NOT_ALLOWED);
    }
    let text = s.metrics_text();
    assert!(
        !text.contains("BOGUS"),
        "a client-chosen method became a label"
    );
    let other = text
        .lines()
        .find(|l| l.starts_with("zonoplan_http_requests_total") && l.contains("method=\"other\""))
        .expect("the made-up methods are counted as other");
    assert!(other.ends_with(" 20"), "{other}");
}
