//! The price of soundness for any preset: e_p of `tight` against the L = 0 floor, the same
//! planner with no linearisation error at all (`PlannerConfig::zero_model_error`; not
//! sound, so not a mode of the service). RESULTS.md's table comes from
//! `tests/it/price_of_soundness.rs`; this is the path for a preset or a setting of your own.
//!
//! `cargo run --release --example price_of_soundness [PRESET ...]` (all presets without one)

use std::ops::ControlFlow;

use zonoplan::api::json::{ConfigJson, SessionRequestJson};
use zonoplan::core::session::{run_session, SessionMetrics, SessionSpec};
use zonoplan::service::request::SessionRequest;
use zonoplan::service::scenarios;

fn tight_spec(preset: &str) -> Result<SessionSpec, String> {
    let request = SessionRequest::from_json(SessionRequestJson {
        scenario: Some(preset.into()),
        config: Some(ConfigJson {
            error_bound: Some("tight".into()),
            ..ConfigJson::default()
        }),
        ..SessionRequestJson::default()
    })
    .map_err(|e| format!("{preset}: {e:?}"))?;
    Ok(request.spec)
}

fn run(spec: &SessionSpec) -> SessionMetrics {
    run_session(spec, Default::default(), |_| ControlFlow::Continue(())).metrics
}

fn main() {
    let named: Vec<String> = std::env::args().skip(1).collect();
    let presets: Vec<String> = if named.is_empty() {
        scenarios::all().iter().map(|s| s.name.clone()).collect()
    } else {
        named
    };
    println!("| preset | e_p tight (m) | e_p floor (m) | gap (mm) | tight QPs/step |");
    println!("|---|---|---|---|---|");
    for preset in presets {
        let spec = match tight_spec(&preset) {
            Ok(spec) => spec,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(2);
            }
        };
        let mut floor_spec = spec.clone();
        floor_spec.config.zero_model_error = true;
        let (tight, floor) = (run(&spec), run(&floor_spec));
        println!(
            "| {preset} | {:.5} | {:.5} | {:.2} | {:.2} |",
            tight.min_position_error,
            floor.min_position_error,
            (tight.min_position_error - floor.min_position_error) * 1e3,
            tight.qp_solves as f64 / tight.steps as f64
        );
    }
}
