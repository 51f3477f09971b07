//! Passive safety as a constraint for the omnidirectional base and the dynamic unicycle
//! (`core::generic::fail_safe`): plans whose every predicted set's continuation under a
//! failure is checked by Monte-Carlo sampling of the exact flow at instants between the
//! samples (`core::generic::verify::check_model_continuations`, which uses nothing of the
//! planner's bounds), against the same plans without the rows (the negative control); a
//! closed loop under it; and the REST contract.

use serde_json::{json, Value};

use zonoplan::api::json::PlanRequestJson;
use zonoplan::core::config::{FailureMode, PassiveSafety};
use zonoplan::core::continuation::ContinuationCheck;
use zonoplan::core::generic::planner::ModelPlanner;
use zonoplan::core::generic::verify::check_model_continuations;
use zonoplan::core::generic::Vehicle;
use zonoplan::core::model::omni::Omni;
use zonoplan::core::model::unicycle_dynamic::UnicycleDynamic;
use zonoplan::service::models::{self, ModelPlanInput, ModelPlanRequest};

use crate::support::http::{ok, pointers, post};
use crate::support::TestServer;

/// Starts per predicted set and instants per step of the continuation check.
const SAMPLES: usize = 40;
const INSTANTS: usize = 10;

/// The dynamic unicycle at 0.8 m/s toward a wall 2.5 m ahead, its target just short of it:
/// coasting (`zero`) from a plan that drives at the target runs into the wall. Its turn rate
/// changes slowly (|α| ≤ 0.2 rad/s²): a coast of T = 2 s must cover every heading the tube's
/// ω range turns it through, and under the preset's 2.84 rad/s² that range leaves no plan.
fn dynamic_body(passive: Option<Value>) -> Value {
    let mut g = vec![vec![0.0; 5]; 5];
    for (i, row) in g.iter_mut().enumerate() {
        row[i] = 0.01;
    }
    let mut config = json!({
        "model": {"kind": "unicycle_dynamic", "speed": [0.0, 1.0]},
        "input_bounds": {"lower": [-1.0, -0.2], "upper": [0.3, 0.2]},
        "horizon": 20,
    });
    if let Some(p) = passive {
        config["passive_safety"] = p;
    }
    json!({
        "state": {"center": [0.0, 0.0, 0.0, 0.8, 0.0], "generators": g},
        "reference": [2.3, 0.0],
        "walls": {"x_max": 2.5},
        "config": config,
    })
}

/// The omni base 1.2 m short of a box sideways, its target just short of it, planned over
/// the whole of U (`sound`; it turns little, |ω| ≤ 0.05): an actuator stuck at the speed
/// that gets it there carries it on into the box.
fn omni_body(passive: Option<Value>) -> Value {
    let mut config = json!({
        "model": {"kind": "omni"},
        "input_bounds": {"lower": [-1.0, -1.0, -0.05], "upper": [1.0, 1.0, 0.05]},
        "error_bound": "sound",
        "horizon": 20,
        "operating_point": {"input": [0.0, 0.0, 0.0]},
    });
    if let Some(p) = passive {
        config["passive_safety"] = p;
    }
    json!({
        "state": {"center": [0.0, 0.8, 0.0], "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        "reference": [0.0, 1.95],
        "obstacles": [{"kind": "polygon", "vertices": [[-1, 2.0], [1, 2.0], [1, 2.5], [-1, 2.5]]}],
        "config": config,
    })
}

fn input(body: &Value) -> ModelPlanRequest {
    let wire: PlanRequestJson = serde_json::from_value(body.clone()).unwrap();
    let kind = models::kind_of(wire.config.as_ref()).unwrap();
    models::plan_request(kind, &wire).expect("valid")
}

/// The plan of `p` and its continuations under `failures` over T = N·h.
fn continuations<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: &M,
    p: &ModelPlanInput<NX, NU>,
    failures: &[FailureMode],
) -> Vec<ContinuationCheck> {
    let mut planner = ModelPlanner::new(
        model.clone(),
        p.config.clone(),
        p.reference.clone(),
        p.world.clone(),
    );
    planner.set_previous_input(p.config.rates.and(p.previous_input));
    let step = planner.plan(&p.state);
    assert!(
        step.plan.predicted.is_some(),
        "no plan: {:?}",
        step.plan.outcome
    );
    let t = p.config.horizon as f64 * p.config.step;
    let passive = PassiveSafety::new(failures, t);
    check_model_continuations(
        model,
        &step,
        (&p.world, p.time),
        &p.config,
        p.previous_input,
        &passive,
        (SAMPLES, INSTANTS, 5),
    )
    .unwrap()
}

fn crossings(checks: &[ContinuationCheck]) -> Vec<(String, usize, f64)> {
    checks
        .iter()
        .map(|c| {
            (
                c.mode.as_str().to_string(),
                c.crossings,
                c.least_clearance.unwrap_or(f64::INFINITY),
            )
        })
        .collect()
}

#[test]
fn a_coasting_dynamic_unicycle_stays_clear_only_under_the_rows() {
    let failures = [FailureMode::Zero, FailureMode::Stuck, FailureMode::Nominal];
    let ModelPlanRequest::UnicycleDynamic(free) = input(&dynamic_body(None)) else {
        panic!()
    };
    let without = crossings(&continuations(&UnicycleDynamic, &free, &failures));
    let ModelPlanRequest::UnicycleDynamic(safe) = input(&dynamic_body(Some(json!({})))) else {
        panic!()
    };
    let with = crossings(&continuations(&UnicycleDynamic, &safe, &failures));
    println!("  unicycle_dynamic, without the rows: {without:?}\n  with them: {with:?}");
    assert!(without.iter().any(|(_, c, _)| *c > 0), "{without:?}");
    assert!(
        with.iter().all(|(_, c, d)| *c == 0 && *d >= 0.0),
        "{with:?}"
    );
}

#[test]
fn a_stuck_omni_base_stays_clear_only_under_the_rows() {
    let failures = [FailureMode::Stuck];
    let ModelPlanRequest::Omni(free) = input(&omni_body(None)) else {
        panic!()
    };
    let without = crossings(&continuations(&Omni, &free, &failures));
    let p = json!({"failures": ["stuck", "zero", "brake"]});
    let ModelPlanRequest::Omni(safe) = input(&omni_body(Some(p))) else {
        panic!()
    };
    let all = [FailureMode::Stuck, FailureMode::Zero, FailureMode::Brake];
    let with = crossings(&continuations(&Omni, &safe, &all));
    println!("  omni, without the rows: {without:?}\n  with them: {with:?}");
    assert!(without.iter().any(|(_, c, _)| *c > 0), "{without:?}");
    assert!(
        with.iter().all(|(_, c, d)| *c == 0 && *d >= 0.0),
        "{with:?}"
    );
}

/// `body` with its config changed by `edit`.
fn edited(mut body: Value, edit: impl FnOnce(&mut Value)) -> Value {
    edit(&mut body["config"]);
    body
}

/// The dynamic unicycle that brakes weakly (a ≥ −0.4 m/s²: 0.8 m from 0.8 m/s), and the omni
/// base under acceleration limits (|a| ≤ 0.5 m/s²): braking from a plan that drives at its
/// target runs on into the wall and the box; under the `brake` rows (`Vehicle::brake_motion`)
/// no braking continuation touches either over T = N·h, though the brake's input changes at
/// every step.
#[test]
fn a_braking_vehicle_stays_clear_only_under_the_brake_rows() {
    let brake = [FailureMode::Brake];
    let weak = |c: &mut Value| c["input_bounds"]["lower"][0] = json!(-0.4);
    let ModelPlanRequest::UnicycleDynamic(free) = input(&edited(dynamic_body(None), weak)) else {
        panic!()
    };
    let without = crossings(&continuations(&UnicycleDynamic, &free, &brake));
    let rows = Some(json!({"failures": ["brake"]}));
    let ModelPlanRequest::UnicycleDynamic(safe) = input(&edited(dynamic_body(rows), weak)) else {
        panic!()
    };
    let with = crossings(&continuations(&UnicycleDynamic, &safe, &brake));
    println!("  unicycle_dynamic brake, without the rows: {without:?}\n  with them: {with:?}");
    assert!(without.iter().any(|(_, c, _)| *c > 0), "{without:?}");
    assert!(
        with.iter().all(|(_, c, d)| *c == 0 && *d >= 0.0),
        "{with:?}"
    );

    // From standing (`previous_input`), so that the first input is limited too.
    let limited = |passive: Option<Value>| {
        let mut body = omni_body(passive);
        body["config"]["acceleration_limits"] = json!({"linear": [-0.5, 0.5], "angular": 1.0});
        body["previous_input"] = json!([0.0, 0.0, 0.0]);
        body
    };
    let ModelPlanRequest::Omni(free) = input(&limited(None)) else {
        panic!()
    };
    let without = crossings(&continuations(&Omni, &free, &brake));
    let rows = Some(json!({"failures": ["brake"]}));
    let ModelPlanRequest::Omni(safe) = input(&limited(rows)) else {
        panic!()
    };
    let with = crossings(&continuations(&Omni, &safe, &brake));
    println!("  omni + limits brake, without the rows: {without:?}\n  with them: {with:?}");
    assert!(without.iter().any(|(_, c, _)| *c > 0), "{without:?}");
    assert!(
        with.iter().all(|(_, c, d)| *c == 0 && *d >= 0.0),
        "{with:?}"
    );
}

#[tokio::test]
async fn passive_safety_over_rest_for_the_models() {
    let server = TestServer::default().await;
    // A plan under the rows, and a session of the dynamic preset under them.
    let r = ok(
        &server,
        "/v1/plan",
        &dynamic_body(Some(json!({"failures": ["zero"]}))),
    )
    .await;
    assert_eq!(r["status"], "optimal");
    // The preset's |α| ≤ 2.84 rad/s² turns the tube's ω range fast; with α's trust-region
    // basis at 2 rad/s² and the cold start lifted into v ≥ 0, a coast of T = 2 s stays
    // plannable at every step (before them, every step of T ≥ 1 s was infeasible,
    // docs/motion-models.md).
    let session = json!({
        "scenario": "dynamic-discs",
        "duration": 6.0,
        "include_plans": true,
        "config": {"passive_safety": {"failures": ["zero", "stuck"], "horizon": 2.0}},
    });
    let s = ok(&server, "/v1/sessions", &session).await;
    let m = &s["metrics"];
    println!(
        "  dynamic-discs under zero and stuck over 2 s: violations {}, infeasible {}, uncertified {}, least clearance {}",
        m["violations"], m["infeasible_steps"], m["uncertified_steps"], m["min_clearance"]
    );
    assert_eq!(
        (
            &m["violations"],
            &m["infeasible_steps"],
            &m["uncertified_steps"]
        ),
        (&json!(0), &json!(0), &json!(0))
    );
    assert_eq!(
        s["steps"][0]["plan"]["passive_safety"]["failures"],
        json!(["zero", "stuck"])
    );
    assert_eq!(s["passive_safety"]["horizon"], 2.0);
    // One mean width per state: x, y, θ, v, ω.
    let widths = m["mean_width"].as_array().unwrap();
    assert_eq!(widths.len(), 5, "{widths:?}");
    assert!(widths.iter().all(|w| w.as_f64().unwrap() > 0.0));
    // Faults name their fields; `brake` is one of the failures.
    let body = dynamic_body(Some(
        json!({"failures": ["sideways", "brake"], "horizon": -1}),
    ));
    let reply = post(&server, "/v1/plan", &body).await;
    assert_eq!(reply.parts().0, 422);
    assert_eq!(
        pointers(&reply.json()),
        [
            "/config/passive_safety/failures/0",
            "/config/passive_safety/horizon"
        ]
    );
    let r = ok(
        &server,
        "/v1/plan",
        &dynamic_body(Some(json!({"failures": ["brake", "zero"]}))),
    )
    .await;
    assert_eq!(r["status"], "optimal");
    assert_eq!(r["passive_safety"]["failures"], json!(["zero", "brake"]));
    // 2 failures (zero and nominal at u* = 0 are one) × 64 steps × (3 walls × 12 + 1 box × 22).
    let mut body = omni_body(Some(json!({"horizon": 6.4})));
    body["config"]["horizon"] = json!(64);
    body["walls"] = json!({"x_min": -3.0, "x_max": 3.0, "y_min": -3.0});
    let reply = post(&server, "/v1/plan", &body).await;
    assert_eq!(reply.parts().0, 422);
    assert_eq!(pointers(&reply.json()), ["/config/passive_safety"]);
}

#[test]
fn the_passive_report_runs_every_failure_step_of_a_model_s_session() {
    use zonoplan::api::json::SessionRequestJson;
    use zonoplan::core::generic::passive::model_passive_report;
    use zonoplan::service::models::ModelSession;
    use zonoplan::service::AnySessionRequest;

    let session = |body: Value| match AnySessionRequest::from_json(
        serde_json::from_value::<SessionRequestJson>(body).unwrap(),
    )
    .unwrap()
    {
        AnySessionRequest::Model { session, .. } => session,
        AnySessionRequest::Unicycle(_) => panic!("a model's preset"),
    };
    // The omni base in the doorway: standing or stuck, it touches nothing for N steps.
    let ModelSession::Omni(spec) = session(json!({"scenario": "omni-doorway", "duration": 3.0}))
    else {
        panic!()
    };
    let modes = [FailureMode::Zero, FailureMode::Stuck];
    let r = model_passive_report(&Omni, &spec, &modes);
    assert_eq!((r.steps, r.horizon, r.rows.len()), (30, 20, 60));
    for s in r.summary() {
        println!(
            "  omni-doorway / {}: safe for N in {} of {} runs, least clearance {:?}",
            s.mode.as_str(),
            s.safe_horizon,
            s.runs,
            s.min_true_clearance_horizon
        );
        assert_eq!((s.safe_horizon, s.covered), (s.runs, 0));
    }
    // The dynamic unicycle planned to survive a coast and a stuck actuator for 0.5 s: every
    // run is covered by a plan (but `stuck` at k_f = 0, which holds u*, no plan's input), and
    // none of them is unsafe over its window.
    let body = json!({
        "scenario": "dynamic-discs",
        "duration": 3.0,
        "config": {"passive_safety": {"failures": ["zero", "stuck"], "horizon": 0.5}},
    });
    let ModelSession::UnicycleDynamic(spec) = session(body) else {
        panic!()
    };
    let r = model_passive_report(&UnicycleDynamic, &spec, &modes);
    assert_eq!((r.horizon, r.failure_horizon), (5, Some(0.5)));
    for s in r.summary() {
        println!(
            "  dynamic-discs + passive / {}: covered {} of {}, unsafe {}, least clearance {:?}",
            s.mode.as_str(),
            s.covered,
            s.runs,
            s.covered_unsafe,
            s.min_true_clearance_horizon
        );
        let at_start = usize::from(s.mode == FailureMode::Stuck);
        assert_eq!((s.covered + at_start, s.covered_unsafe), (s.runs, 0));
    }
}
