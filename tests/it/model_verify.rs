//! `POST /v1/verify` for the omnidirectional base and the dynamic unicycle
//! (`core::generic::verify`): over the real server, plans whose every sample stays in its
//! predicted sets and in the all-input tube; the coefficient proof against the exact LP
//! (sets whose columns it cannot read are decided by the LP alone, with the same counts);
//! halved remainders found; the failures' continuations, and the dynamic `brake`, which
//! stops the vehicle without reversing it.

use std::ops::ControlFlow;

use nalgebra::DMatrix;
use serde_json::{json, Value};

use zonoplan::api::json::{PlanRequestJson, SessionRequestJson};
use zonoplan::core::generic::planner::{ModelPlanner, ModelStep};
use zonoplan::core::generic::session::run_model_session;
use zonoplan::core::generic::verify::verify_model_plan;
use zonoplan::core::generic::Vehicle;
use zonoplan::core::model::omni::Omni;
use zonoplan::core::model::unicycle_dynamic::UnicycleDynamic;
use zonoplan::core::verify::{Sampling, VerifyReport};
use zonoplan::core::zonotope::Zonotope;
use zonoplan::service::models::{self, ModelPlanInput, ModelPlanRequest, ModelSession};
use zonoplan::service::AnySessionRequest;

use crate::support::http::{ok, pointers, post};
use crate::support::TestServer;

/// A verify request from one of examples/requests/diff_drive's sessions: its start, its
/// first waypoint as the reference, its discs and config.
fn verify_body(example: &str, samples: u64) -> Value {
    let path = format!(
        "{}/examples/requests/diff_drive/{example}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let s: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    json!({
        "state": s["initial_state"],
        "reference": s["path"]["waypoints"][0],
        "obstacles": s["obstacles"],
        "config": s["config"],
        "samples": samples,
        "seed": 7,
    })
}

fn plan_input(body: &Value) -> ModelPlanRequest {
    let wire: PlanRequestJson = serde_json::from_value(json!({
        "state": body["state"],
        "reference": body["reference"],
        "obstacles": body["obstacles"],
        "config": body["config"],
    }))
    .unwrap();
    let kind = models::kind_of(wire.config.as_ref()).expect("a generic model");
    models::plan_request(kind, &wire).expect("valid")
}

fn planned<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: &M,
    p: &ModelPlanInput<NX, NU>,
) -> ModelStep<NX, NU> {
    let mut planner = ModelPlanner::new(
        model.clone(),
        p.config.clone(),
        p.reference.clone(),
        p.world.clone(),
    );
    planner.plan(&p.state)
}

fn verify<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    p: &ModelPlanInput<NX, NU>,
    step: &ModelStep<NX, NU>,
    samples: usize,
) -> VerifyReport {
    let sampling = Sampling {
        samples,
        seed: 11,
        instants: 4,
    };
    verify_model_plan(
        model,
        (&p.state, &p.world, p.time),
        &p.config,
        step,
        sampling,
    )
    .expect("a report")
}

/// The plan's predicted sets with `f` applied to each (j ≥ 1).
fn with_sets<const NX: usize, const NU: usize>(
    step: &ModelStep<NX, NU>,
    f: impl Fn(usize, &Zonotope) -> Zonotope,
) -> ModelStep<NX, NU> {
    let mut s = step.clone();
    let sets = s.plan.predicted.as_mut().expect("a plan");
    for (j, z) in sets.iter_mut().enumerate().skip(1) {
        *z = f(j, z);
    }
    s
}

fn inside(report: &VerifyReport) -> Vec<f64> {
    report
        .by_j
        .iter()
        .map(|c| c.inside_planned.unwrap())
        .collect()
}

/// The generators of G_j with L_j's own columns (the last `NX` or fewer, those the previous
/// set does not have) scaled by `s`.
fn scaled_remainder(prev_columns: usize, z: &Zonotope, s: f64) -> Zonotope {
    let mut g = z.generators().clone();
    for c in prev_columns..g.ncols() {
        g.column_mut(c).scale_mut(s);
    }
    Zonotope::new(z.center().clone(), g).unwrap()
}

fn check_proof_against_lp<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: &M,
    p: &ModelPlanInput<NX, NU>,
) {
    let step = planned(model, p);
    let report = verify(model, p, &step, 60);
    let counts = inside(&report);
    assert!(counts.iter().all(|&f| f == 1.0), "{counts:?}");
    assert!(report.by_j.iter().all(|c| c.inside_tube == 1.0));
    // A column permutation and a duplicated, halved column keep each set as it is, but the
    // proof cannot read them: every sample goes to the LP, which must agree.
    let shuffled = with_sets(&step, |_, z| {
        let g = z.generators();
        let m = g.ncols();
        let mut out = DMatrix::zeros(NX, m + 1);
        for c in 0..m {
            out.set_column(c, &g.column(m - 1 - c));
        }
        let half = out.column(0) * 0.5;
        out.set_column(0, &half);
        out.set_column(m, &half);
        Zonotope::new(z.center().clone(), out).unwrap()
    });
    let by_lp = verify(model, p, &shuffled, 60);
    assert_eq!(inside(&by_lp), counts, "the LP and the proof disagree");
    let predicted = step.plan.predicted.as_ref().unwrap();
    // Halved remainders: the proof fails where the remainder was needed, and the LP confirms
    // the samples outside.
    let halved = with_sets(&step, |j, z| {
        scaled_remainder(predicted[j - 1].num_generators(), z, 0.5)
    });
    let report = verify(model, p, &halved, 60);
    let low = inside(&report);
    let outside = low.iter().filter(|&&f| f < 1.0).count();
    let worst = report
        .by_j
        .iter()
        .map(|c| c.excursion_planned.unwrap())
        .fold(0.0, f64::max);
    println!(
        "  {}: every j at 1.0 by the proof and by the LP; halved L: {outside} of {} sets short, least fraction {:.3}, largest excursion {worst:.2e} m",
        M::KIND,
        low.len(),
        low.iter().copied().fold(1.0, f64::min)
    );
    assert!(outside > 0, "{low:?}");
}

#[test]
fn the_coefficient_proof_agrees_with_the_lp_and_finds_halved_remainders() {
    let body = verify_body("omni", 60);
    let ModelPlanRequest::Omni(p) = plan_input(&body) else {
        panic!()
    };
    check_proof_against_lp(&Omni, &p);
    let body = verify_body("unicycle_dynamic", 60);
    let ModelPlanRequest::UnicycleDynamic(p) = plan_input(&body) else {
        panic!()
    };
    check_proof_against_lp(&UnicycleDynamic, &p);
}

#[test]
fn a_wider_x_k_than_the_plan_was_made_for_is_found_outside() {
    // The plan for X_k, checked from a start set twice as wide: the samples leave its sets.
    let body = verify_body("omni", 60);
    let ModelPlanRequest::Omni(p) = plan_input(&body) else {
        panic!()
    };
    let step = planned(&Omni, &p);
    let mut wide = p.clone();
    wide.state = Zonotope::new(p.state.center().clone(), p.state.generators() * 2.0).unwrap();
    let report = verify(&Omni, &wide, &step, 60);
    let fractions = inside(&report);
    println!("  a start set twice as wide: fractions inside {fractions:.3?}");
    assert!(fractions[0] < 1.0 && fractions[1..].iter().any(|&f| f < 1.0));
}

#[tokio::test]
async fn verify_over_rest_for_both_models_with_their_continuations() {
    let server = TestServer::default().await;
    for (example, failures) in [("omni", 4), ("omni_limits", 4), ("unicycle_dynamic", 4)] {
        let mut body = verify_body(example, 100);
        body["passive"] = json!(true);
        body["instants"] = json!(5);
        let r = ok(&server, "/v1/verify", &body).await;
        let n = body["config"]["horizon"].as_u64().unwrap() as usize;
        assert_eq!(r["plan"]["status"], "optimal", "{example}");
        assert_eq!(r["tube_error_bound"], "sound");
        let per_step = r["per_step"].as_array().unwrap();
        assert_eq!(per_step.len(), n + 1);
        for c in per_step {
            assert_eq!(c["inside_planned"], 1.0, "{example} {c}");
            assert_eq!(c["inside_tube"], 1.0, "{example} {c}");
        }
        assert_eq!(r["wall_crossings_planned"], 0, "{example}");
        let passive = r["passive"].as_array().unwrap();
        assert_eq!(passive.len(), failures);
        let names: Vec<&str> = passive
            .iter()
            .map(|c| c["failure"].as_str().unwrap())
            .collect();
        assert_eq!(names, ["nominal", "zero", "stuck", "brake"]);
        for c in passive {
            assert!(c["trajectories"].as_u64().unwrap() >= 100 * n as u64, "{c}");
        }
        let controls = r["plan"]["controls"].as_array().unwrap();
        let inputs = if example.starts_with("omni") { 3 } else { 2 };
        assert!(controls
            .iter()
            .all(|u| u.as_array().unwrap().len() == inputs));
        println!(
            "  {example}: {} sets at 1.0 planned and tube, {} tube crossings, passive least clearance {}",
            per_step.len(),
            r["wall_crossings_tube"],
            passive
                .iter()
                .map(|c| format!("{}={:.3}", c["failure"], c["least_clearance"].as_f64().unwrap()))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    // Faults name their fields; the work limit names /samples.
    let mut body = verify_body("unicycle_dynamic", 0);
    body["config"]["model"]["wheelbase"] = json!(0.3);
    let reply = post(&server, "/v1/verify", &body).await;
    let fields = pointers(&reply.json());
    assert_eq!(reply.parts().0, 422);
    assert!(fields.contains(&"/samples".to_string()), "{fields:?}");
    assert!(
        fields.contains(&"/config/model/wheelbase".to_string()),
        "{fields:?}"
    );
    let mut body = verify_body("unicycle_dynamic", 100_000);
    body["instants"] = json!(1000);
    let reply = post(&server, "/v1/verify", &body).await;
    assert_eq!(reply.parts().0, 422);
    assert_eq!(pointers(&reply.json()), ["/samples"]);
}

#[test]
fn the_dynamic_brake_stops_without_reversing() {
    let r: SessionRequestJson = serde_json::from_value(json!({
        "scenario": "dynamic-discs",
        "failure": {"at_step": 30, "mode": "brake"},
        "measurement": {"update": "intersect", "seed": 3},
        "duration": 6.0,
    }))
    .unwrap();
    let AnySessionRequest::Model {
        session: ModelSession::UnicycleDynamic(spec),
        ..
    } = AnySessionRequest::from_json(r).unwrap()
    else {
        panic!("dynamic-discs is the dynamic unicycle's")
    };
    let mut speeds = Vec::new();
    run_model_session(&UnicycleDynamic, &spec, |s| {
        if s.k >= 30 {
            speeds.push(s.true_state.unwrap()[3]);
        }
        ControlFlow::Continue(())
    });
    let before = speeds[0];
    let least = speeds.iter().copied().fold(f64::INFINITY, f64::min);
    let last = *speeds.last().unwrap();
    println!("  brake from v = {before:.3} m/s: least v {least:.2e}, last {last:.2e}");
    assert!(before > 0.3, "{before}");
    assert!(least >= -1e-12, "reversed: {least}");
    assert!(last.abs() <= 1e-12, "still moving: {last}");
}
