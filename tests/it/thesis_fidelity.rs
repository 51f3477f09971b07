//! The `thesis` error-bound mode reproduces the thesis's Chapter 6 tables
//! (docs/thesis-reading.md) within the README's 1 %, and no scenario's set ever crosses a wall
//! in either mode; their metrics are, to the bit, those recorded before obstacles existed.

use zonoplan::core::config::QpSolverKind;
use zonoplan::core::session::SessionMetrics;
use zonoplan::service::scenarios;

use crate::support::requests::{
    scenario_request, serve_session, THESIS_E_P_TOLERANCE, THESIS_TABLES,
};

fn run(scenario: &str, mode: &str) -> SessionMetrics {
    serve_session(&scenario_request(scenario, Some(mode), None))
        .1
        .metrics
}

/// [`run`] on Clarabel, the solver the golden bits were recorded with (`auto` may pick
/// another, whose numbers agree only to its tolerance).
fn run_on_clarabel(scenario: &str, mode: &str) -> SessionMetrics {
    let mut req = scenario_request(scenario, Some(mode), None);
    req.spec.config.qp_solver = QpSolverKind::Clarabel;
    serve_session(&req).1.metrics
}

#[test]
fn thesis_mode_reproduces_tables_6_4_6_7_6_9_6_13() {
    let mut failures = Vec::new();
    let mut worst = 0.0f64;
    for &(name, table, e_p, t) in THESIS_TABLES {
        let m = run(name, "thesis");
        let rel = (m.min_position_error - e_p).abs() / e_p;
        worst = worst.max(rel);
        println!(
            "Table {table:<12} {name:<20} e_p {:.6} (thesis {e_p}, {:+.2} %) t(e_p) {} (thesis {t})",
            m.min_position_error,
            100.0 * (m.min_position_error - e_p) / e_p,
            m.min_error_step
        );
        if rel > THESIS_E_P_TOLERANCE || m.min_error_step != t {
            failures.push(format!(
                "{name}: e_p {} ({:+.2} %) t {}",
                m.min_position_error,
                100.0 * (m.min_position_error - e_p) / e_p,
                m.min_error_step
            ));
        }
    }
    println!(
        "largest |e_p − thesis| / thesis: {:.2} % (tolerance {} %)",
        100.0 * worst,
        100.0 * THESIS_E_P_TOLERANCE
    );
    assert!(failures.is_empty(), "off the thesis's tables: {failures:?}");
}

#[test]
fn table_6_13_row_1_is_a_copy_error() {
    // With q_x = 0.15 and less actuation the centre stays about 0.01 m or more off the
    // reference, so the printed 0.00184 cannot be right.
    let m = run("actuation-wall-0.15", "thesis");
    assert!(
        m.min_position_error > 0.01,
        "e_p = {}",
        m.min_position_error
    );
}

#[test]
fn no_scenario_crosses_a_wall_in_either_mode() {
    for mode in ["sound", "thesis"] {
        for name in scenarios::thesis_names() {
            let m = run(name, mode);
            assert_eq!(m.violations, 0, "{mode} {name}");
            if let Some(c) = m.min_clearance {
                assert!(c >= 0.0, "{mode} {name}: clearance {c}");
            }
        }
    }
}

/// Every f64 of a JSON value as its bit pattern, "f64:<16 hex digits>", so that recorded
/// numbers compare bit for bit whatever the JSON parser rounds.
fn as_bits(v: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Number(n) if n.is_f64() => {
            Value::String(format!("f64:{:016x}", n.as_f64().expect("f64").to_bits()))
        }
        Value::Array(a) => Value::Array(a.into_iter().map(as_bits).collect()),
        Value::Object(o) => Value::Object(o.into_iter().map(|(k, v)| (k, as_bits(v))).collect()),
        other => other,
    }
}

/// The metrics of one preset and mode as the golden file holds them.
fn golden_entry(name: &str, mode: &str) -> serde_json::Value {
    let metrics = run_on_clarabel(name, mode);
    let mut now =
        serde_json::to_value(zonoplan::api::render::metrics(&metrics)).expect("metrics serialise");
    let now_map = now.as_object_mut().expect("an object");
    for later in [
        "uncertified_steps",
        "elapsed_ms",
        "qp_solves",
        "qp_solves_by_solver",
        "qp_fallbacks",
    ] {
        now_map.remove(later);
    }
    as_bits(now)
}

/// Writes the `sound` and `tight` entries the golden test would compare to
/// `$ZONOPLAN_GOLDEN_OUT` (the `thesis` entries are never re-recorded): how the golden file
/// was re-recorded when the swept rows changed what `sound` and `tight` plan.
#[test]
#[ignore = "records golden values; run on purpose with ZONOPLAN_GOLDEN_OUT set"]
fn record_sound_and_tight_golden_entries() {
    let Ok(out) = std::env::var("ZONOPLAN_GOLDEN_OUT") else {
        return;
    };
    let mut all = serde_json::Map::new();
    for name in scenarios::thesis_names() {
        let mut modes = serde_json::Map::new();
        for mode in ["sound", "tight"] {
            modes.insert(mode.into(), golden_entry(name, mode));
        }
        all.insert(name.into(), serde_json::Value::Object(modes));
    }
    std::fs::write(out, serde_json::Value::Object(all).to_string()).expect("written");
}

/// The metrics of every thesis preset in every mode, recorded (elapsed time aside) by the
/// release before obstacles were added (`tests/it/golden/thesis_metrics.json`: `zonoplan
/// simulate --json` at commit ceb5014, each f64 as its bits): obstacles, paths and
/// per-step references change nothing for a run without them, to the last bit. Pinned to
/// Clarabel; the QP counts (added after the golden file) are left out. The `tight` entries
/// were re-recorded once, on purpose, when guess and check changed what `tight` plans
/// (only e_p and the least clearance moved; RESULTS.md has the new figures). All entries
/// were re-recorded again, on purpose, when Clarabel's answers began to be polished on
/// their active set (issue 11, branch `riccati`): again only e_p and the least clearance
/// moved (83 of their 87 values), by 4e-14 to 3e-5, and every moved value is closer to the
/// dual active-set method's exact answer to the same QPs than the unpolished one was: 63
/// of them within 1e-12 of it, all within 4e-7 (the five beyond 1e-9: `sound` of
/// `default`, `uncertainty-0.005` and `actuation-wall-0.15`, `thesis` of the last). And
/// once more when the polishes Clarabel refused began to be finished by the dual method
/// from Clarabel's active set (issue 11): 30 of the 231 values moved, by 3.9e-7 at most,
/// 24 of them towards the dual method's answer, 21 to within 1e-12 of it, all within
/// 1.9e-9 of it. The `sound` and `tight` entries were re-recorded once more (issue 26,
/// `record_sound_and_tight_golden_entries`) when the swept rows put the arc's bulge on every
/// wall row: e_p and the least clearance moved in 9 `sound` and 8 `tight` entries (e_p by
/// −0.005 to +0.198 mm in `tight`, +0.26 to +21.1 mm in `sound`); the `thesis`
/// entries, which have no swept rows, are the bits they were.
#[test]
fn thesis_presets_give_exactly_the_metrics_they_gave_before_obstacles() {
    let golden: serde_json::Value =
        serde_json::from_str(include_str!("golden/thesis_metrics.json")).expect("golden JSON");
    let mut compared = 0;
    for name in scenarios::thesis_names() {
        for mode in ["thesis", "sound", "tight"] {
            let mut now = golden_entry(name, mode);
            let now_map = now.as_object_mut().expect("an object");
            // Since issue 26 the least clearance and the violations are measured on each
            // step's swept set (continuous time): a lower bound of the sample-time figures
            // the golden file holds. `sound` and `tight` plan with the swept rows, so they
            // still have no violation; `thesis` checks the samples only and may have more.
            let swept = now_map.remove("min_clearance").and_then(from_bits);
            let violations = now_map.remove("violations").and_then(|v| v.as_u64());
            let mut then = golden[name][mode].clone();
            let then_map = then.as_object_mut().expect("an object");
            let sampled = then_map.remove("min_clearance").and_then(from_bits);
            let then_violations = then_map.remove("violations").and_then(|v| v.as_u64());
            if let (Some(swept), Some(sampled)) = (swept, sampled) {
                assert!(swept <= sampled, "{name} {mode}: {swept} > {sampled}");
            }
            if mode == "thesis" {
                assert!(violations >= then_violations, "{name} {mode}");
            } else {
                assert_eq!(violations, Some(0), "{name} {mode}");
            }
            assert_eq!(now, then, "{name} {mode}");
            compared += 1;
        }
    }
    assert_eq!(compared, 48);
}

/// The f64 a recorded "f64:<16 hex digits>" stands for (None for null).
fn from_bits(v: serde_json::Value) -> Option<f64> {
    let hex = v.as_str()?.strip_prefix("f64:")?;
    Some(f64::from_bits(u64::from_str_radix(hex, 16).ok()?))
}
