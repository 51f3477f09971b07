//! Writes the documentation figures: the default and wall-0.15 sessions (thesis Figs.
//! 6.1–6.3), the first plan of the default scenario, and the plan at k = 2 of wall-0.15 in
//! the `thesis` error-bound mode (Figs. 6.7–6.8 and Table 6.5 draw that step).
//!
//! `cargo run --example figures [-- --out docs/figures] [--png DIR]`; `--png` also renders
//! each SVG to a PNG (with the system's fonts) for a quick look.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use zonoplan::api::json::SessionRequestJson;
use zonoplan::core::config::ErrorBoundMode;
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::session::{run_session, SessionOutcome, SessionSpec, SessionStep};
use zonoplan::plot::{
    plan_svg, session_svg, Figure, PlanFigureData, PlanFigureOptions, SessionFigureData,
    SessionFigureOptions,
};
use zonoplan::service::request::SessionRequest;

fn spec(scenario: &str) -> Result<SessionSpec, Box<dyn std::error::Error>> {
    Ok(SessionRequest::from_json(SessionRequestJson {
        scenario: Some(scenario.into()),
        ..SessionRequestJson::default()
    })?
    .spec)
}

fn write(
    fig: &Figure,
    out: &Path,
    name: &str,
    png: Option<&Path>,
) -> Result<(), Box<dyn std::error::Error>> {
    let path = out.join(format!("{name}.svg"));
    std::fs::write(&path, &fig.svg)?;
    println!("wrote {} ({} bytes)", path.display(), fig.svg.len());
    if let Some(dir) = png {
        let mut opt = resvg::usvg::Options::default();
        let db = opt.fontdb_mut();
        db.load_system_fonts();
        // fontdb maps "sans-serif" to Arial, which Linux machines seldom have.
        db.set_sans_serif_family("DejaVu Sans");
        let tree = resvg::usvg::Tree::from_str(&fig.svg, &opt)?;
        let mut pixmap =
            resvg::tiny_skia::Pixmap::new(fig.width, fig.height).ok_or("pixmap size")?;
        resvg::render(
            &tree,
            resvg::tiny_skia::Transform::default(),
            &mut pixmap.as_mut(),
        );
        let path = dir.join(format!("{name}.png"));
        pixmap.save_png(&path)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut out = PathBuf::from("docs/figures");
    let mut png = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = args.next().ok_or("--out needs a directory")?.into(),
            "--png" => png = Some(PathBuf::from(args.next().ok_or("--png needs a directory")?)),
            other => return Err(format!("unknown argument {other:?}").into()),
        }
    }
    std::fs::create_dir_all(&out)?;
    if let Some(dir) = &png {
        std::fs::create_dir_all(dir)?;
    }
    let png = png.as_deref();
    for (scenario, name) in [
        ("default", "session_default"),
        ("wall-0.15", "session_wall_0_15"),
    ] {
        let spec = spec(scenario)?;
        let (steps, outcome) = session(&spec);
        let data = SessionFigureData::new(&spec, &steps, Some(&outcome.final_state));
        let options = SessionFigureOptions {
            // As in Fig. 6.1, x is stretched: at equal scales the run is a straight line.
            equal_axes: false,
            title: Some(format!(
                "Scenario {scenario}: e_p = {:.4} m at k = {}, {} violations ({} bound)",
                outcome.metrics.min_position_error,
                outcome.metrics.min_error_step,
                outcome.metrics.violations,
                spec.config.error_bound.as_str()
            )),
            ..SessionFigureOptions::default()
        };
        write(&session_svg(&data, &options)?, &out, name, png)?;
        if scenario == "default" {
            let data = PlanFigureData {
                state: &steps[0].state,
                plan: &steps[0].plan,
                reference: spec.reference,
                walls: spec.walls,
                k: Some(0),
            };
            write(
                &plan_svg(&data, &PlanFigureOptions::default())?,
                &out,
                "plan_default",
                png,
            )?;
        }
    }
    // Table 6.5 and Figs. 6.7–6.8: the plan at k = 2 of wall-0.15 in the thesis's mode,
    // whose L sets are large enough to see.
    let mut spec = spec("wall-0.15")?;
    spec.config.error_bound = ErrorBoundMode::Thesis;
    let (steps, _) = session(&spec);
    let step = &steps[2];
    let data = PlanFigureData {
        state: &step.state,
        plan: &step.plan,
        reference: spec.reference,
        walls: spec.walls,
        k: Some(step.k),
    };
    let options = PlanFigureOptions {
        title: Some(format!(
            "wall-0.15, thesis bound: plan at k = 2, N = {} (Table 6.5, Fig. 6.8)",
            spec.config.horizon
        )),
        ..PlanFigureOptions::default()
    };
    write(
        &plan_svg(&data, &options)?,
        &out,
        "plan_wall_0_15_k2_thesis",
        png,
    )?;
    Ok(())
}

fn session(spec: &SessionSpec) -> (Vec<SessionStep>, SessionOutcome) {
    let mut steps: Vec<SessionStep> = Vec::new();
    let outcome = run_session(spec, QpSettings::default(), |s| {
        steps.push(s);
        ControlFlow::Continue(())
    });
    (steps, outcome)
}
