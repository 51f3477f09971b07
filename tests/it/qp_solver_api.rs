//! `config.qp_solver` on the wire (issue 11): REST and gRPC accept `auto`, `clarabel` and
//! `active_set` and refuse anything else naming the field; the plan reply's `solver.name`
//! says which solver ran; sessions count QPs per solver and fallbacks, alike on both
//! transports; /metrics exports `zonoplan_qp_solves_total{solver}` and
//! `zonoplan_qp_fallbacks_total`; the CLI's `--qp-solver` reaches the planner.

use crate::support::cli::zonoplan;
use crate::support::grpc::{collect_session, default_plan, planner, violations};
use crate::support::http::{client, ok, pointers, post, PROBLEM};
use crate::support::{plan_request, TestServer};
use serde_json::{json, Value};
use zonoplan::core::config::{PlannerConfig, QpSolverKind};
use zonoplan::grpc::pb;

/// The solver `auto` resolves to for the default request (N = 4).
fn auto_name() -> &'static str {
    QpSolverKind::Auto.resolve(4).as_str()
}

/// The value of the sample `line` (a metric with its labels) in the text exposition.
fn sample(text: &str, line: &str) -> Option<u64> {
    text.lines()
        .find_map(|l| l.strip_prefix(line)?.strip_prefix(' ')?.parse().ok())
}

async fn metrics_text(server: &TestServer) -> String {
    let res = client().get(server.url("/metrics")).send().await.unwrap();
    assert_eq!(res.status(), 200);
    res.text().await.unwrap()
}

#[test]
fn auto_is_the_default() {
    assert_eq!(PlannerConfig::default().qp_solver, QpSolverKind::Auto);
}

#[tokio::test]
async fn plan_replies_name_the_solver_and_metrics_count_it() {
    let server = TestServer::default().await;
    let before = metrics_text(&server).await;
    for name in ["clarabel", "active_set"] {
        let line = format!("zonoplan_qp_solves_total{{solver=\"{name}\"}}");
        assert_eq!(sample(&before, &line), Some(0), "{line} in\n{before}");
    }
    for failed in ["active_set", "riccati"] {
        let line = format!("zonoplan_qp_fallbacks_total{{solver=\"{failed}\"}}");
        assert_eq!(sample(&before, &line), Some(0), "{line} in\n{before}");
    }

    let mut solved = std::collections::BTreeMap::<String, u64>::new();
    for (asked, ran) in [
        (None, auto_name()),
        (Some("auto"), auto_name()),
        (Some("clarabel"), "clarabel"),
        (Some("active_set"), "active_set"),
    ] {
        let mut req = plan_request();
        if let Some(asked) = asked {
            req["config"]["qp_solver"] = json!(asked);
        }
        let v = ok(&server, "/v1/plan", &req).await;
        assert_eq!(v["status"], "optimal", "{asked:?}: {v}");
        assert_eq!(v["solver"]["name"], ran, "{asked:?}");
        *solved.entry(ran.into()).or_default() += v["qp_solves"].as_u64().unwrap();
    }
    let after = metrics_text(&server).await;
    for name in ["clarabel", "active_set"] {
        let line = format!("zonoplan_qp_solves_total{{solver=\"{name}\"}}");
        assert_eq!(
            sample(&after, &line),
            Some(solved.get(name).copied().unwrap_or(0)),
            "{line} in\n{after}"
        );
    }
    // The default request plans without a numerical failure on either solver.
    for failed in ["active_set", "riccati"] {
        let line = format!("zonoplan_qp_fallbacks_total{{solver=\"{failed}\"}}");
        assert_eq!(sample(&after, &line), Some(0), "{line} in\n{after}");
    }
    server.stop().await;
}

#[tokio::test]
async fn an_unknown_solver_is_refused_naming_the_field_over_rest_and_grpc() {
    let server = TestServer::default().await;
    for bad in [json!("nope"), json!("Clarabel"), json!("")] {
        let mut req = plan_request();
        req["config"]["qp_solver"] = bad.clone();
        let (status, ct, v) = post(&server, "/v1/plan", &req).await.parts();
        assert_eq!(status, 422, "{bad} -> {v}");
        assert_eq!(ct, PROBLEM);
        assert!(
            pointers(&v).iter().any(|p| p == "/config/qp_solver"),
            "{bad}: {v}"
        );
    }
    // Not a string at all: malformed, still naming the field.
    let mut req = plan_request();
    req["config"]["qp_solver"] = json!(3);
    let (status, _, v) = post(&server, "/v1/plan", &req).await.parts();
    assert_eq!(status, 400, "{v}");
    assert!(pointers(&v).iter().any(|p| p == "/config/qp_solver"), "{v}");
    let session = json!({"scenario": "default", "config": {"qp_solver": "nope"}});
    let problem = post(&server, "/v1/sessions", &session).await.problem(422);
    assert!(
        problem.iter().any(|(p, _)| p == "/config/qp_solver"),
        "{problem:?}"
    );
    // gRPC: the solver is named, an unknown one is INVALID_ARGUMENT naming the field.
    let mut client = planner(&server).await;
    let plan = client.plan(default_plan()).await.unwrap().into_inner();
    assert_eq!(plan.solver.unwrap().name, auto_name());
    let mut req = default_plan();
    req.config.as_mut().unwrap().qp_solver = Some("active_set".into());
    let plan = client.plan(req).await.unwrap().into_inner();
    assert_eq!(plan.solver.unwrap().name, "active_set");

    let mut req = default_plan();
    req.config.as_mut().unwrap().qp_solver = Some("nope".into());
    let status = client.plan(req).await.unwrap_err();
    let fields = violations(&status);
    assert!(
        fields.iter().any(|f| f.starts_with("config.qp_solver")),
        "{fields:?}"
    );
    server.stop().await;
}

/// The session's QP counts over REST, and that they add up.
fn rest_counts(v: &Value) -> (u64, u64, u64, u64) {
    let m = &v["metrics"];
    let by = &m["qp_solves_by_solver"];
    let counts = (
        m["qp_solves"].as_u64().unwrap(),
        by["clarabel"].as_u64().unwrap(),
        by["active_set"].as_u64().unwrap(),
        m["qp_fallbacks"].as_u64().unwrap(),
    );
    assert_eq!(counts.0, counts.1 + counts.2, "{m}");
    counts
}

#[tokio::test]
async fn sessions_count_qps_per_solver_alike_over_rest_and_grpc() {
    let server = TestServer::default().await;
    let mut grpc = planner(&server).await;
    for name in ["clarabel", "active_set"] {
        let rest = ok(
            &server,
            "/v1/sessions",
            &json!({"scenario": "default", "config": {"qp_solver": name}}),
        )
        .await;
        let (total, clarabel, active_set, fallbacks) = rest_counts(&rest);
        assert!(total >= 30, "{total}");
        assert_eq!(fallbacks, 0);
        let own = if name == "clarabel" {
            clarabel
        } else {
            active_set
        };
        assert_eq!(own, total, "{name}: every QP on the named solver");

        let (_, summary) = collect_session(
            &mut grpc,
            pb::SessionRequest {
                scenario: Some("default".into()),
                config: Some(pb::Config {
                    qp_solver: Some(name.into()),
                    ..Default::default()
                }),
                ..Default::default()
            },
        )
        .await
        .unwrap();
        let m = summary.unwrap().metrics.unwrap();
        let by = m.qp_solves_by_solver.unwrap();
        assert_eq!(
            (m.qp_solves, by.clarabel, by.active_set, m.qp_fallbacks),
            (total, clarabel, active_set, fallbacks),
            "{name}"
        );
    }
    server.stop().await;
}

#[test]
fn the_cli_flag_reaches_the_planner() {
    for name in ["clarabel", "active_set"] {
        let (code, out, err) =
            zonoplan(&["simulate", "--scenario", "default", "--qp-solver", name]);
        assert_eq!(code, 0, "{err}");
        let line = out
            .lines()
            .find(|l| l.starts_with("QP solver "))
            .unwrap_or_else(|| panic!("no QP line: {out}"));
        assert!(line.starts_with(&format!("QP solver {name}: ")), "{line}");
        let other = if name == "clarabel" {
            "active_set"
        } else {
            "clarabel"
        };
        // Every QP on the named solver: the other's count is 0, its own is not.
        assert!(line.contains(&format!("{other} 0")), "{line}");
        assert!(!line.contains(&format!("{name} 0")), "{line}");
        assert!(line.ends_with(", 0 fallbacks to clarabel"), "{line}");
    }
    // `plan --request`: the flag wins over the request's config.
    let path = std::env::temp_dir().join(format!("zonoplan-qp-{}.json", std::process::id()));
    let mut req = plan_request();
    req["config"]["qp_solver"] = json!("clarabel");
    std::fs::write(&path, req.to_string()).unwrap();
    let file = path.to_str().unwrap();
    let (code, out, err) = zonoplan(&["plan", "--request", file, "--qp-solver", "active_set"]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["solver"]["name"], "active_set");
    let (code, out, err) = zonoplan(&["plan", "--request", file]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["solver"]["name"], "clarabel");
    std::fs::remove_file(&path).ok();
    // A value clap does not know: a one-line usage error, exit 2.
    let (code, _, err) = zonoplan(&["simulate", "--qp-solver", "nope"]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
