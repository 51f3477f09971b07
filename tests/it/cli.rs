//! The real binary, as a user runs it: output, JSON files, and one-line errors.

use crate::support::cli::zonoplan;
use crate::support::requests::{THESIS_E_P_TOLERANCE, THESIS_TABLES};

fn temp_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("zonoplan-cli-{}-{name}", std::process::id()))
}

#[test]
fn simulate_default_prints_metrics() {
    let (code, out, err) = zonoplan(&[
        "simulate",
        "--scenario",
        "default",
        "--error-bound",
        "thesis",
    ]);
    assert_eq!(code, 0, "{err}");
    // "e_p = 0.00183 m at t(e_p) = 24": Table 6.4's default row is 0.00184 at 24.
    let line = out
        .lines()
        .find(|l| l.starts_with("e_p = "))
        .unwrap_or_else(|| panic!("no e_p line: {out}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    let (e_p, t): (f64, usize) = (words[2].parse().unwrap(), words[7].parse().unwrap());
    let &(_, _, thesis_e_p, thesis_t) = thesis_row("default");
    assert_close_to_thesis("default", e_p, thesis_e_p);
    assert_eq!(t, thesis_t, "{out}");
    assert!(out.contains("violations 0,"), "{out}");
}

/// The thesis table row of a scenario.
fn thesis_row(name: &str) -> &'static (&'static str, &'static str, f64, usize) {
    THESIS_TABLES
        .iter()
        .find(|r| r.0 == name)
        .expect("a scenario of the tables")
}

/// The CLI prints e_p with 5 decimals: within the README's 1 % of the thesis's value, plus
/// half a unit of the last printed digit.
#[track_caller]
fn assert_close_to_thesis(name: &str, printed: f64, thesis: f64) {
    let tol = THESIS_E_P_TOLERANCE * thesis + 0.5e-5;
    assert!(
        (printed - thesis).abs() <= tol,
        "{name}: e_p {printed} against the thesis's {thesis} (tolerance {tol:e})"
    );
}

#[test]
fn simulate_writes_the_session_response() {
    let path = temp_path("session.json");
    let p = path.to_str().unwrap();
    let (code, _, err) = zonoplan(&[
        "simulate",
        "--scenario",
        "wall-0.15",
        "--json",
        p,
        "--include-plans",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(v["steps"].as_array().unwrap().len(), 30);
    assert_eq!(v["metrics"]["steps"], 30);
    assert_eq!(v["metrics"]["violations"], 0);
    let plan = &v["steps"][0]["plan"];
    assert_eq!(plan["status"], "optimal");
    assert_eq!(plan["predicted"].as_array().unwrap().len(), 5);
    assert_eq!(plan["model_error"].as_array().unwrap().len(), 5);
    assert_eq!(plan["controls"].as_array().unwrap().len(), 4);
}

#[test]
fn simulate_all_prints_one_row_per_scenario() {
    let (code, out, err) = zonoplan(&["simulate", "--all", "--error-bound", "thesis"]);
    assert_eq!(code, 0, "{err}");
    let mut lines = out.lines();
    assert!(
        lines.next().is_some_and(|h| h.starts_with("scenario")),
        "{out}"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split_whitespace().collect()).collect();
    assert_eq!(rows.len(), 32, "{out}");
    // The passive-safety presets refuse `thesis`, which is not a valid bound, and say so; so
    // do the motion-model presets (`thesis` is the unicycle's reading of the thesis).
    let (refused, rows): (Vec<_>, Vec<_>) = rows.into_iter().partition(|r| r[1] == "refused:");
    let refused: Vec<&str> = refused.iter().map(|r| r[0]).collect();
    assert_eq!(
        refused,
        [
            "passive-wall",
            "passive-crossing",
            "omni-doorway",
            "dynamic-discs"
        ],
        "{out}"
    );
    assert!(out.contains("needs error_bound sound or tight"), "{out}");
    // Columns: scenario, e_p (m), t(e_p), steps, infeasible, violations, ...
    let mut compared = 0;
    for row in &rows {
        // `thesis` is not sound: the bar of `sweeping-bar`, 1 cm wide and 3 cm per step,
        // meets one of its sets (docs/obstacles.md, "The presets").
        if row[0] != "sweeping-bar" {
            assert_eq!(row[5], "0", "{}: violations", row[0]);
        }
        let Some(&(name, _, thesis_e_p, thesis_t)) = THESIS_TABLES.iter().find(|r| r.0 == row[0])
        else {
            continue;
        };
        let e_p: f64 = row[1].parse().unwrap();
        assert_close_to_thesis(name, e_p, thesis_e_p);
        assert_eq!(row[2].parse::<usize>().unwrap(), thesis_t, "{name}: t(e_p)");
        compared += 1;
    }
    assert_eq!(compared, THESIS_TABLES.len(), "{out}");
}

#[test]
fn scenarios_lists_the_thirty_two_presets() {
    let (code, out, _) = zonoplan(&["scenarios"]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().count(), 32);
    assert!(out.starts_with("default"));
}

#[test]
fn plan_reads_a_request_file() {
    let path = temp_path("plan.json");
    std::fs::write(
        &path,
        r#"{"state": {"center": [0, 0, 1.2566370614359172],
                      "generators": [[0.01,0,0],[0,0.01,0],[0,0,0.01]]},
            "reference": [0.15, 2], "walls": {"x_max": 0.22},
            "config": {"error_bound": "thesis"}}"#,
    )
    .unwrap();
    let (code, out, err) = zonoplan(&["plan", "--request", path.to_str().unwrap()]);
    std::fs::remove_file(&path).ok();
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "optimal");
    assert_eq!(v["controls"].as_array().unwrap().len(), 4);
    assert_eq!(v["tightening"].as_array().unwrap().len(), 5);
}

#[test]
fn bad_input_is_one_line_and_a_failure() {
    let path = temp_path("bad.json");
    std::fs::write(
        &path,
        r#"{"state": {"center": [0, 0]}, "reference": [0, 1], "bogus": 1}"#,
    )
    .unwrap();
    let p = path.to_str().unwrap().to_string();
    std::fs::write(
        temp_path("nan.json"),
        r#"{"state": {"center": [0, 0]}, "reference": [0, 1]}"#,
    )
    .unwrap();
    let nan = temp_path("nan.json").to_str().unwrap().to_string();
    for args in [
        vec!["simulate", "--scenario", "nope"],
        vec!["simulate", "--error-bound", "loose"],
        vec!["plan", "--request", "/nonexistent/request.json"],
        vec!["plan", "--request", &p],
        vec!["plan", "--request", &nan],
        vec!["frobnicate"],
    ] {
        let (code, _, err) = zonoplan(&args);
        assert_ne!(code, 0, "{args:?}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!err.trim().is_empty(), "{args:?}");
    }
    let (_, _, err) = zonoplan(&["plan", "--request", &p]);
    assert!(err.contains("bogus"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let (_, _, err) = zonoplan(&["simulate", "--error-bound", "loose"]);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("sound"), "{err}");
    let (_, _, err) = zonoplan(&["plan", "--request", &nan]);
    assert!(err.contains("/state/center"), "{err}");
    std::fs::remove_file(&path).ok();
    std::fs::remove_file(temp_path("nan.json")).ok();
}
