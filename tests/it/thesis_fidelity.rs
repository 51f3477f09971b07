//! The `thesis` error-bound mode reproduces the thesis's Chapter 6 tables (INTERPRETATION.md),
//! and no scenario's set ever crosses a wall in either mode.

use std::ops::ControlFlow;

use zonoplan::api::json::{ConfigJson, SessionRequestJson};
use zonoplan::core::session::SessionMetrics;
use zonoplan::service::request::SessionRequest;
use zonoplan::service::{scenarios, PlannerService};

fn run(scenario: &str, mode: &str) -> SessionMetrics {
    let req = SessionRequest::from_json(SessionRequestJson {
        scenario: Some(scenario.into()),
        config: Some(ConfigJson {
            error_bound: Some(mode.into()),
            ..ConfigJson::default()
        }),
        ..SessionRequestJson::default()
    })
    .expect("valid scenario request");
    PlannerService::default()
        .run_session(&req, |_| ControlFlow::Continue(()))
        .expect("session runs")
        .metrics
}

/// (scenario, table, e_p (m), t(e_p)) as printed in the thesis. Left out, as
/// INTERPRETATION.md explains: Table 6.2 (repeats Table 6.4's q_x = 0.15 row) and Table
/// 6.13 row 1 (repeats 0.00184 by mistake; with that wall the centre cannot come closer
/// than about 0.01 m).
const TABLES: &[(&str, &str, f64, usize)] = &[
    ("default", "6.4 default", 0.00184, 24),
    ("wall-0.15", "6.4 #1", 0.0749, 25),
    ("wall-0.19", "6.4 #2", 0.0240, 24),
    ("no-wall", "6.4 #3", 0.00991, 24),
    ("horizon6-wall-0.15", "6.7 x<0.15", 0.141, 29),
    ("horizon6-wall-0.19", "6.7 x<0.19", 0.101, 27),
    ("horizon6-wall-0.22", "6.7 x<0.22", 0.0706, 25),
    ("horizon6-no-wall", "6.7 no wall", 0.00102, 25),
    ("uncertainty-0.05", "6.9 0.05 I3", 0.0543, 24),
    ("uncertainty-0.005", "6.9 0.005 I3", 0.00991, 24),
    ("actuation-wall-0.19", "6.13 #2", 0.000755, 40),
    ("actuation-wall-0.22", "6.13 #3", 0.000755, 40),
    ("actuation-no-wall", "6.13 #4", 0.000755, 40),
];

#[test]
fn thesis_mode_reproduces_tables_6_4_6_7_6_9_6_13() {
    let mut failures = Vec::new();
    for &(name, table, e_p, t) in TABLES {
        let m = run(name, "thesis");
        let rel = (m.min_position_error - e_p).abs() / e_p;
        println!(
            "Table {table:<12} {name:<20} e_p {:.5} (thesis {e_p}, {:+.2} %) t(e_p) {} (thesis {t})",
            m.min_position_error,
            100.0 * (m.min_position_error - e_p) / e_p,
            m.min_error_step
        );
        if rel > 0.02 || m.min_error_step != t {
            failures.push(format!(
                "{name}: e_p {} t {}",
                m.min_position_error, m.min_error_step
            ));
        }
    }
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
        for name in scenarios::names() {
            let m = run(name, mode);
            assert_eq!(m.violations, 0, "{mode} {name}");
            if let Some(c) = m.min_clearance {
                assert!(c >= 0.0, "{mode} {name}: clearance {c}");
            }
        }
    }
}
