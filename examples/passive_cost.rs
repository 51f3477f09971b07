//! What passive safety as a constraint costs and buys, preset by preset (RESULTS.md and
//! BENCHMARKS.md, "Passive safety as a constraint"): each preset's session in `tight`
//! without and with `config.passive_safety` (all three failures, T = N·h, or the preset's
//! own), alternated `--reps` times in one sitting; e_p, infeasible and uncertified steps, QPs
//! per step, the median time per step; then the passive-safety report of both (a failure
//! injected at every step): runs safe for the window, and the covered runs that were not.
//!
//! `cargo run --release --example passive_cost -- [--reps 7] [--no-report] [preset …]`

use std::ops::ControlFlow;
use std::time::Instant;

use zonoplan::api::json::{ConfigJson, SessionRequestJson};
use zonoplan::core::config::{FailureMode, PassiveSafety};
use zonoplan::core::passive::passive_safety;
use zonoplan::core::session::{run_session, SessionMetrics};
use zonoplan::service::request::SessionRequest;

const PRESETS: [&str; 8] = [
    "passive-wall",
    "passive-crossing",
    "horizon6-wall-0.15",
    "slalom",
    "disc-field",
    "crossing",
    "wall-0.15",
    "default",
];

fn request(name: &str, on: bool) -> SessionRequest {
    let mut req = SessionRequest::from_json(SessionRequestJson {
        scenario: Some(name.into()),
        config: Some(ConfigJson {
            error_bound: Some("tight".into()),
            ..ConfigJson::default()
        }),
        ..SessionRequestJson::default()
    })
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    let cfg = &mut req.spec.config;
    let all = PassiveSafety::new(&FailureMode::ALL, cfg.horizon as f64 * cfg.step);
    if on {
        cfg.passive_safety.get_or_insert(all);
    } else {
        cfg.passive_safety = None;
    }
    req
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut reps = 7;
    let mut report = true;
    let mut names = Vec::new();
    while !args.is_empty() {
        let a = args.remove(0);
        match a.as_str() {
            "--reps" => reps = args.remove(0).parse().expect("--reps N"),
            "--no-report" => report = false,
            _ => names.push(a),
        }
    }
    if names.is_empty() {
        names = PRESETS.iter().map(|s| s.to_string()).collect();
    }
    println!("| preset | e_p off (m) | e_p on (m) | infeasible off / on | uncertified off / on | QPs per step off / on | Clarabel fallbacks on | ms per step off | ms per step on | ratio |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut reports = Vec::new();
    for name in &names {
        let reqs = [request(name, false), request(name, true)];
        let mut times = [Vec::new(), Vec::new()];
        let mut metrics: [Option<SessionMetrics>; 2] = [None, None];
        for _ in 0..reps {
            for (i, req) in reqs.iter().enumerate() {
                let t = Instant::now();
                let out = run_session(&req.spec, Default::default(), |_| ControlFlow::Continue(()));
                times[i].push(t.elapsed().as_secs_f64() * 1e3 / out.metrics.steps as f64);
                metrics[i].get_or_insert(out.metrics);
            }
        }
        let [Some(off), Some(on)] = metrics else {
            unreachable!()
        };
        let (t_off, t_on) = (median(times[0].clone()), median(times[1].clone()));
        let qps = |m: &SessionMetrics| m.qp_solves as f64 / m.steps as f64;
        println!(
            "| {name} | {:.4} | {:.4} | {} / {} | {} / {} | {:.2} / {:.2} | {} | {t_off:.3} | {t_on:.3} | {:.2} |",
            off.min_position_error,
            on.min_position_error,
            off.infeasible_steps,
            on.infeasible_steps,
            off.uncertified_steps,
            on.uncertified_steps,
            qps(&off),
            qps(&on),
            on.qp_counts.fallbacks,
            t_on / t_off
        );
        if report {
            reports.push((name.clone(), reqs));
        }
    }
    if !report {
        return;
    }
    println!();
    println!("| preset | failure | off: safe for the window | on: safe for the window | on: covered, of which unsafe | on: least true clearance (m) |");
    println!("|---|---|---:|---:|---:|---:|");
    for (name, reqs) in &reports {
        let off = passive_safety(&reqs[0].spec, Default::default(), &FailureMode::ALL);
        let on = passive_safety(&reqs[1].spec, Default::default(), &FailureMode::ALL);
        for (a, b) in off.summary().iter().zip(on.summary()) {
            println!(
                "| {name} | {} | {} of {} | {} of {} | {}, {} | {} |",
                a.mode.as_str(),
                a.safe_horizon,
                a.runs,
                b.safe_horizon,
                b.runs,
                b.covered,
                b.covered_unsafe,
                b.min_true_clearance_horizon
                    .map_or("-".into(), |d| format!("{d:.4}"))
            );
        }
    }
}
