//! `zonoplan sweep` through the real binary: sharded and merged equals unsharded byte for
//! byte, a killed sweep resumes to the same result, torn and edited journal lines are redone,
//! bad specs fail before any run naming their pointer or line, merge refuses bad shard sets,
//! and the shipped specs reproduce what thesis_fidelity.rs and tight_performance.rs assert.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use zonoplan::service::scenarios;

use crate::support::cli::zonoplan;
use crate::support::requests::{THESIS_E_P_TOLERANCE, THESIS_TABLES};

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("zonoplan-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn write_spec(at: &Path, text: &str) -> String {
    let path = at.join("spec.yaml");
    std::fs::write(&path, text).expect("spec written");
    path.display().to_string()
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// `zonoplan sweep ARGS`, which must succeed.
fn sweep_ok(args: &[&str]) -> (String, String) {
    let mut all = vec!["sweep"];
    all.extend_from_slice(args);
    let (code, out, err) = zonoplan(&all);
    assert_eq!(code, 0, "zonoplan {all:?}: {err}");
    (out, err)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// One CSV line's cells: a cell in double quotes may hold commas, and "" is a quote in it
/// (a JSON value of a pointer into an object, such as `config.model`, is quoted).
fn cells(line: &str) -> Vec<String> {
    let (mut out, mut cell, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cell)),
            _ => cell.push(c),
        }
    }
    out.push(cell);
    out
}

/// runs.csv as rows of column name → cell.
fn rows(csv: &str) -> Vec<HashMap<String, String>> {
    let mut lines = csv.lines();
    let header: Vec<String> = cells(lines.next().expect("a header"));
    lines
        .map(|l| {
            let cells = cells(l);
            assert_eq!(cells.len(), header.len(), "{l}");
            header
                .iter()
                .zip(cells)
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, col: &str) -> f64 {
    row[col]
        .parse()
        .unwrap_or_else(|_| panic!("{col} = {:?}", row[col]))
}

/// 2 walls × 2 modes × 3 noise seeds of the `intersect` update, 1 s each: 12 short runs.
const SMALL: &str = "base:\n  scenario: default\n  duration: 1.0\n  measurement: {update: intersect}\ngrid:\n  - pointer: /walls/x_max\n    values: [0.19, 0.22]\n  - pointer: /config/error_bound\n    values: [thesis, tight]\n  - repeat: {count: 3, first_seed: 5}\n";

#[test]
fn sharded_and_merged_equals_unsharded_byte_for_byte() {
    let d = dir("shards");
    let spec = write_spec(&d, SMALL);
    let whole = d.join("whole");
    sweep_ok(&["--spec", &spec, "--out", &s(&whole), "--jobs", "2"]);
    let mut shard_dirs = Vec::new();
    for i in 0..4 {
        let out = d.join(format!("shard{i}"));
        let shard = format!("{i}/4");
        sweep_ok(&[
            "--spec",
            &spec,
            "--out",
            &s(&out),
            "--shard",
            &shard,
            "--jobs",
            "1",
        ]);
        shard_dirs.push(s(&out));
    }
    let merged = d.join("merged");
    let mut args = vec!["merge", "--out"];
    let merged_s = s(&merged);
    args.push(&merged_s);
    args.extend(shard_dirs.iter().map(String::as_str));
    sweep_ok(&args);
    let csv = read(&whole.join("runs.csv"));
    assert_eq!(rows(&csv).len(), 12);
    assert!(csv.lines().nth(1).unwrap().starts_with("000000-"), "{csv}");
    assert_eq!(csv, read(&merged.join("runs.csv")));
    assert_eq!(
        read(&whole.join("summary.md")),
        read(&merged.join("summary.md"))
    );
    // The noise seeds reach the runs: the three replicates of one group differ.
    let r = rows(&csv);
    assert_eq!(r[0]["/measurement/seed"], "5");
    assert_ne!(r[0]["mean_width/0"], r[1]["mean_width/0"]);
    let summary = read(&whole.join("summary.md"));
    assert!(
        summary.contains("pooled over /measurement/seed"),
        "{summary}"
    );
    assert!(summary.contains("| 0.19 | thesis | 3 |"), "{summary}");
    assert!(read(&whole.join("plot.svg")).starts_with("<svg"));
}

/// 200 full default sessions, one at a time: long enough to be killed midway.
const LONG: &str =
    "base: {scenario: default}\ngrid:\n  - perturb: {seed: 3, count: 200, xy: 0.002, theta: 0.01}\n";

fn journaled_runs(journal: &Path) -> usize {
    // Whole lines only: a torn last line is no finished run.
    std::fs::read_to_string(journal).map_or(0, |t| t.matches('\n').count().saturating_sub(1))
}

#[test]
fn a_killed_sweep_resumes_to_the_same_result() {
    let d = dir("kill");
    let spec = write_spec(&d, LONG);
    let reference = d.join("reference");
    sweep_ok(&["--spec", &spec, "--out", &s(&reference), "--jobs", "1"]);

    // The sweep reads one byte of this FIFO before each session step: it runs exactly the
    // steps written, so it is mid-way when killed whatever the machine's speed.
    let gate = d.join("gate");
    let made = Command::new("mkfifo")
        .arg(&gate)
        .status()
        .expect("mkfifo runs");
    assert!(made.success(), "mkfifo {}", gate.display());
    let out = d.join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_zonoplan"))
        .args(["sweep", "--spec", &spec, "--out", &s(&out), "--jobs", "1"])
        .env(zonoplan::service::gate::FIFO_GATE_ENV, &gate)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("sweep starts");
    // Opening the write end waits for the sweep's first step to open the read end.
    let mut steps = std::fs::OpenOptions::new()
        .write(true)
        .open(&gate)
        .expect("the gate opens");
    let journal = out.join("journal.jsonl");
    // The default scenario: 3 s at h = 0.1 s.
    let per_run = 30;
    for run in 1..=5 {
        std::io::Write::write_all(&mut steps, &[0; 30]).expect("steps fed");
        let fed = std::time::Instant::now();
        while journaled_runs(&journal) < run {
            assert!(child.try_wait().expect("child status").is_none());
            assert!(
                fed.elapsed() < std::time::Duration::from_secs(120),
                "run {run} was not journaled after its {per_run} steps"
            );
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }
    // Held at the first step of run 6.
    assert!(child.try_wait().expect("child status").is_none());
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    drop(steps);
    let kept = journaled_runs(&journal);
    assert_eq!(kept, 5, "{kept} runs journaled at the kill");
    assert!(!out.join("runs.csv").exists());

    let (_, err) = sweep_ok(&["--spec", &spec, "--out", &s(&out), "--jobs", "2"]);
    assert!(err.contains(&format!("{kept} journaled")), "{err}");
    assert_eq!(
        read(&reference.join("runs.csv")),
        read(&out.join("runs.csv"))
    );
}

#[test]
fn torn_and_edited_journal_lines_are_reported_and_redone() {
    let d = dir("corrupt");
    let spec = write_spec(&d, SMALL);
    let out = d.join("out");
    sweep_ok(&["--spec", &spec, "--out", &s(&out)]);
    let csv = read(&out.join("runs.csv"));
    let journal = out.join("journal.jsonl");
    let text = read(&journal);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    assert_eq!(lines.len(), 13);
    // Line 3: one metric digit changed; the last line: torn mid-write.
    lines[2] = lines[2].replacen("\"ok\"", "\"OK\"", 1);
    let last = lines.pop().unwrap();
    let torn = format!("{}\n{}", lines.join("\n"), &last[..last.len() / 2]);
    std::fs::write(&journal, torn).unwrap();
    std::fs::remove_file(out.join("runs.csv")).unwrap();

    let (_, err) = sweep_ok(&["--spec", &spec, "--out", &s(&out)]);
    assert!(err.contains("line 3: checksum mismatch"), "{err}");
    assert!(err.contains("line 13: no end of line"), "{err}");
    assert!(err.contains("10 journaled, 2 to run"), "{err}");
    assert_eq!(csv, read(&out.join("runs.csv")));
    // The journal was rewritten clean: a third run redoes nothing.
    let (_, err) = sweep_ok(&["--spec", &spec, "--out", &s(&out)]);
    assert!(err.contains("12 journaled, 0 to run"), "{err}");
}

#[test]
fn a_directory_of_another_spec_is_refused() {
    let d = dir("other-spec");
    let spec = write_spec(&d, SMALL);
    let out = d.join("out");
    sweep_ok(&["--spec", &spec, "--out", &s(&out), "--shard", "0/4"]);
    let other = d.join("other.yaml");
    std::fs::write(&other, SMALL.replace("0.22", "0.23")).unwrap();
    let other = s(&other);
    let (code, _, err) = zonoplan(&[
        "sweep",
        "--spec",
        &other,
        "--out",
        &s(&out),
        "--shard",
        "0/4",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("belongs to another spec"), "{err}");
    let (code, _, err) = zonoplan(&[
        "sweep",
        "--spec",
        &spec,
        "--out",
        &s(&out),
        "--shard",
        "1/4",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("holds shard 0/4"), "{err}");
}

/// The spec fails with one line naming `wants`, and no run started (no journal written).
fn refused(name: &str, text: &str, wants: &[&str]) {
    let d = dir(name);
    let spec = write_spec(&d, text);
    let out = d.join("out");
    let (code, stdout, err) = zonoplan(&["sweep", "--spec", &spec, "--out", &s(&out)]);
    assert_eq!(code, 1, "{name}: {stdout} {err}");
    assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
    for w in wants {
        assert!(err.contains(w), "{name}: wanted {w:?} in {err}");
    }
    assert!(!out.join("journal.jsonl").exists(), "{name}: a run started");
}

#[test]
fn bad_specs_fail_before_any_run_naming_the_pointer_or_line() {
    refused(
        "unknown-pointer",
        "base: {scenario: default}\ngrid:\n  - pointer: /walls/x_maxx\n    values: [0.2]\n",
        &[
            "line 3",
            "/grid/0 (/walls/x_maxx)",
            "unknown field `x_maxx`",
        ],
    );
    refused(
        "missing-parent",
        "base: {scenario: default}\ngrid:\n  - pointer: /obstacles/0/velocity\n    values: [[0.1, 0]]\n",
        &["line 3", "/obstacles has 0 elements"],
    );
    refused(
        "wrong-type",
        "base: {scenario: default}\ngrid:\n  - pointer: /config/error_bound\n    values: [tight]\n  - pointer: /config/horizon\n    values: [4, six]\n",
        &["line 5", "/grid/1 (/config/horizon)", "/config/horizon: invalid type"],
    );
    refused(
        "out-of-range",
        "base: {scenario: default}\ngrid:\n  - pointer: /config/horizon\n    values: [4, 0]\n",
        &["/config/horizon", "must be between 1 and"],
    );
    refused(
        "empty-grid",
        "base: {scenario: default}\ngrid: []\n",
        &["line 2", "at /grid", "the grid is empty"],
    );
    refused(
        "empty-axis",
        "base: {scenario: default}\ngrid:\n  - pointer: /walls/x_max\n    values: []\n",
        &["at /grid/0", "no values"],
    );
    refused(
        "over-the-limit",
        "base: {scenario: default}\ngrid:\n  - repeat: {count: 400}\n  - perturb: {seed: 1, count: 300, xy: 0.001, theta: 0}\n",
        &["120000 runs", "at most 100000"],
    );
    refused(
        "not-yaml-shape",
        "base: {scenario: default}\ngrid:\n  - pointer: /walls/x_max\n    values: 0.2\n",
        &["line 4", "/grid/0/values"],
    );
}

#[test]
fn merge_refuses_missing_duplicated_and_mismatched_shards() {
    let d = dir("merge");
    let a = write_spec(&d, SMALL);
    let (a0, a1) = (d.join("a0"), d.join("a1"));
    sweep_ok(&["--spec", &a, "--out", &s(&a0), "--shard", "0/2"]);
    sweep_ok(&["--spec", &a, "--out", &s(&a1), "--shard", "1/2"]);
    let b = d.join("b.yaml");
    std::fs::write(&b, SMALL.replace("first_seed: 5", "first_seed: 6")).unwrap();
    let b1 = d.join("b1");
    sweep_ok(&["--spec", &s(&b), "--out", &s(&b1), "--shard", "1/2"]);
    let out = s(&d.join("merged"));
    let merge = |dirs: &[&PathBuf]| {
        let mut args = vec![
            "sweep".to_string(),
            "merge".into(),
            "--out".into(),
            out.clone(),
        ];
        args.extend(dirs.iter().map(|p| s(p)));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        zonoplan(&args)
    };
    let (code, _, err) = merge(&[&a0]);
    assert_ne!(code, 0);
    assert!(err.contains("missing shard(s) 1/2"), "{err}");
    let (code, _, err) = merge(&[&a0, &a0]);
    assert_ne!(code, 0);
    assert!(err.contains("are both shard 0/2"), "{err}");
    let (code, _, err) = merge(&[&a0, &b1]);
    assert_ne!(code, 0);
    assert!(
        err.contains("holds another spec") && err.contains(&s(&b1)),
        "{err}"
    );
    let (code, _, err) = merge(&[&a0, &a1]);
    assert_eq!(code, 0, "{err}");
}

fn shipped(name: &str) -> String {
    format!("{}/sweeps/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// sweeps/chapter6.yaml: the thesis mode matches Tables 6.4, 6.7, 6.9, 6.13 as
/// thesis_fidelity.rs asserts; no set crosses a wall in any mode; tight ≤ thesis with no
/// infeasible step (tight_performance.rs).
#[test]
fn chapter6_spec_reproduces_the_thesis_tables_and_the_mode_table() {
    let d = dir("chapter6");
    let (out, _) = sweep_ok(&["--spec", &shipped("chapter6.yaml"), "--out", &s(&d)]);
    println!("{out}");
    let rows = rows(&read(&d.join("runs.csv")));
    assert_eq!(rows.len(), 48);
    let get = |name: &str, mode: &str| {
        rows.iter()
            .find(|r| r["/scenario"] == name && r["/config/error_bound"] == mode)
            .unwrap_or_else(|| panic!("{name} {mode}"))
    };
    for &(name, table, e_p, t) in THESIS_TABLES {
        let r = get(name, "thesis");
        let got = num(r, "min_position_error");
        assert!(
            (got - e_p).abs() / e_p <= THESIS_E_P_TOLERANCE,
            "Table {table} {name}: e_p {got}, thesis {e_p}"
        );
        assert_eq!(num(r, "min_error_step") as usize, t, "Table {table} {name}");
    }
    let names: Vec<&str> = scenarios::thesis_names().collect();
    assert_eq!(names.len(), 16);
    for name in names {
        for mode in ["thesis", "sound", "tight"] {
            let r = get(name, mode);
            assert_eq!(r["status"], "ok");
            assert_eq!(num(r, "violations"), 0.0, "{name} {mode}");
        }
        let (tight, thesis) = (get(name, "tight"), get(name, "thesis"));
        assert!(num(tight, "min_position_error") <= num(thesis, "min_position_error"));
        assert_eq!(num(tight, "infeasible_steps"), 0.0, "{name}");
    }
}

/// sweeps/ackermann.yaml: a sweep over `config.model` (pointers into the model): every run
/// clear of the boxes; the cars of radius 0.16 and 0.41 m reach the goal as the unicycle
/// does (within 25 mm), the one of 0.82 m cannot make the turn.
#[test]
fn ackermann_spec_sweeps_the_model() {
    let d = dir("ackermann");
    let (out, _) = sweep_ok(&["--spec", &shipped("ackermann.yaml"), "--out", &s(&d)]);
    println!("{out}");
    let rows = rows(&read(&d.join("runs.csv")));
    assert_eq!(rows.len(), 4);
    let e_p: Vec<f64> = rows
        .iter()
        .map(|r| {
            assert_eq!(r["status"], "ok");
            assert_eq!(num(r, "violations"), 0.0, "{}", r["/config/model"]);
            num(r, "min_position_error")
        })
        .collect();
    println!("e_p by model: {e_p:?}");
    assert!(rows[0]["/config/model"].contains("unicycle"));
    assert!(e_p[..3].iter().all(|&e| e < 0.025), "{e_p:?}");
    assert!(e_p[3] > 0.3, "{e_p:?}");
}

/// sweeps/motion-models.yaml: the dynamic unicycle's top speed (a pointer into
/// `config.model`): every run clear of the discs, and the path's end reached sooner the faster
/// the vehicle may go.
#[test]
fn motion_models_spec_sweeps_the_dynamic_unicycle_s_speed() {
    let d = dir("motion-models");
    let (out, _) = sweep_ok(&["--spec", &shipped("motion-models.yaml"), "--out", &s(&d)]);
    println!("{out}");
    let rows = rows(&read(&d.join("runs.csv")));
    assert_eq!(rows.len(), 3);
    let times: Vec<f64> = rows
        .iter()
        .map(|r| {
            assert_eq!(r["status"], "ok");
            assert_eq!(num(r, "violations"), 0.0, "{}", r["/config/model/speed"]);
            num(r, "time_to_path_end")
        })
        .collect();
    println!("time to the path's end by top speed 0.6, 0.8, 1 m/s: {times:?}");
    assert!(times[0] > times[1] && times[1] > times[2], "{times:?}");
}

/// sweeps/robustness.yaml: the 80 initial states of tight_performance.rs (the same draws),
/// with e_p(tight) ≤ e_p(thesis), no infeasible step and no violation in every one.
#[test]
fn robustness_spec_reproduces_the_80_perturbed_runs() {
    let d = dir("robustness");
    let (out, _) = sweep_ok(&["--spec", &shipped("robustness.yaml"), "--out", &s(&d)]);
    println!("{out}");
    let rows = rows(&read(&d.join("runs.csv")));
    assert_eq!(rows.len(), 160);
    // tight_performance.rs's stream: 4 draws per preset, presets in order.
    let mut rng = ChaCha8Rng::seed_from_u64(0x7197_0100);
    let mut ratios = Vec::new();
    for (i, name) in scenarios::thesis_names().enumerate() {
        for j in 0..5 {
            let expected = if j == 0 {
                [0.0; 3]
            } else {
                [
                    rng.random_range(-0.003..=0.003),
                    rng.random_range(-0.003..=0.003),
                    rng.random_range(-0.02..=0.02),
                ]
            };
            let thesis = &rows[(i * 5 + j) * 2];
            let tight = &rows[(i * 5 + j) * 2 + 1];
            for (r, mode) in [(thesis, "thesis"), (tight, "tight")] {
                assert_eq!(r["/scenario"], name);
                assert_eq!(r["/config/error_bound"], mode);
                assert_eq!(num(r, "perturb") as usize, j);
                let got = [
                    num(r, "perturb/dx"),
                    num(r, "perturb/dy"),
                    num(r, "perturb/dtheta"),
                ];
                assert_eq!(got, expected, "{name} perturbation {j}");
            }
            let (e_tight, e_thesis) = (
                num(tight, "min_position_error"),
                num(thesis, "min_position_error"),
            );
            assert!(e_tight <= e_thesis, "{name} {j}: {e_tight} > {e_thesis}");
            assert_eq!(num(tight, "infeasible_steps"), 0.0, "{name} {j}");
            assert_eq!(num(tight, "violations"), 0.0, "{name} {j}");
            ratios.push(e_tight / e_thesis);
        }
    }
    assert_eq!(ratios.len(), 80);
    ratios.sort_by(f64::total_cmp);
    println!(
        "[robustness] 80 runs: ratio e_p(tight)/e_p(thesis) median {:.3}, worst {:.3}",
        0.5 * (ratios[39] + ratios[40]),
        ratios[79]
    );
}

/// Passive safety is a field like any other: a sweep over `config.passive_safety.enabled`
/// with a stuck actuator at k_f = 8 puts the run without it (the vehicle crosses the wall
/// within the window) beside the run with it (clear), one row each.
#[test]
fn a_sweep_over_passive_safety_shows_what_it_buys() {
    let d = dir("passive");
    let spec = write_spec(
        &d,
        "base:\n  scenario: horizon6-wall-0.15\n  config: {error_bound: tight, passive_safety: {failures: [stuck]}}\n  failure: {at_step: 8, mode: stuck}\ngrid:\n  - pointer: /config/passive_safety/enabled\n    values: [false, true]\n",
    );
    let out = d.join("out");
    sweep_ok(&["--spec", &spec, "--out", &s(&out), "--jobs", "1"]);
    let runs = rows(&read(&out.join("runs.csv")));
    assert_eq!(runs.len(), 2);
    let clearance = |r: &HashMap<String, String>| num(r, "failure_min_true_clearance_horizon");
    let (off, on) = (&runs[0], &runs[1]);
    assert_eq!(off["/config/passive_safety/enabled"], "false");
    assert!(clearance(off) < 0.0, "without it: {}", clearance(off));
    assert!(clearance(on) > 0.0, "with it: {}", clearance(on));
    assert_eq!(num(on, "infeasible_steps"), 0.0);
}
