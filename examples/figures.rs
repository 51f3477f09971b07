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
    // The obstacle presets at equal scales: the gaps and clearances are the point. The
    // others as in Fig. 6.1, x stretched: at equal scales the run is a straight line.
    for (scenario, name) in [
        ("slalom", "session_slalom"),
        ("crossing", "session_crossing"),
        ("default", "session_default"),
        ("wall-0.15", "session_wall_0_15"),
    ] {
        let spec = spec(scenario)?;
        let (steps, outcome) = session(&spec);
        let data = SessionFigureData::new(&spec, &steps, Some(&outcome.final_state));
        let m = &outcome.metrics;
        let with_obstacles = !spec.obstacles.is_empty();
        let clearance = match m.min_clearance {
            Some(c) if with_obstacles => format!(", least clearance {c:.4} m"),
            _ => String::new(),
        };
        let options = SessionFigureOptions {
            equal_axes: with_obstacles,
            title: Some(format!(
                "Scenario {scenario}: e_p = {:.4} m at k = {}{clearance}, {} violations ({} bound)",
                m.min_position_error,
                m.min_error_step,
                m.violations,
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
                obstacles: &spec.obstacles,
                time: steps[0].time,
                step: spec.config.step,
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
        obstacles: &spec.obstacles,
        time: step.time,
        step: spec.config.step,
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
    intersect_and_failure(&out, png)?;
    propagation_figures(&out, png)?;
    Ok(())
}

/// wall-0.15 with the measurement intersection and an actuator stuck from k = 20: the
/// narrow X_k, the vehicle's true states, the failure marked.
fn intersect_and_failure(out: &Path, png: Option<&Path>) -> Result<(), Box<dyn std::error::Error>> {
    let req = SessionRequest::from_json(serde_json::from_value(serde_json::json!({
        "scenario": "wall-0.15",
        "measurement": {"update": "intersect", "seed": 1},
        "failure": {"at_step": 20, "mode": "stuck"}
    }))?)?;
    let (steps, outcome) = session(&req.spec);
    let truths: Vec<_> = steps
        .iter()
        .filter_map(|s| s.true_state)
        .chain(outcome.final_true_state)
        .collect();
    let mut data = SessionFigureData::new(&req.spec, &steps, Some(&outcome.final_state));
    data.true_states = Some(&truths);
    let f = outcome.metrics.failure.as_ref().ok_or("a failure run")?;
    let options = SessionFigureOptions {
        equal_axes: false,
        failure_step: Some(20),
        title: Some(format!(
            "wall-0.15, intersect (seed 1), stuck from k = 20: mean width of X_k {:.1} mm, first crossing {}",
            1e3 * outcome.metrics.mean_width[0],
            f.first_crossing_step
                .map_or("never".to_string(), |k| format!("at k = {k}"))
        )),
        ..SessionFigureOptions::default()
    };
    write(
        &session_svg(&data, &options)?,
        out,
        "session_wall_0_15_intersect_stuck20",
        png,
    )
}

/// Fig. 5.4 (one step, exact model) and Fig. 5.5 (20 steps of the sound envelope for
/// ω ∈ [−π/8, π/8], h = 0.05 s).
fn propagation_figures(out: &Path, png: Option<&Path>) -> Result<(), Box<dyn std::error::Error>> {
    use zonoplan::core::propagation::{funnel, propagate};
    use zonoplan::plot::{
        exact_end_positions, propagation_svg, sets_svg, LabelledPolygon, PolygonStyle, Rgb,
        SetsFigureOptions,
    };
    let wire: zonoplan::api::json::PropagateRequestJson =
        serde_json::from_str(include_str!("requests/propagate_fig5_4.json"))?;
    let req = zonoplan::service::PropagateRequest::try_from(wire)?;
    let result = propagate(&req.core)?;
    let initial = req.core.position_set.outer_polygon(128)?;
    let samples = exact_end_positions(&req.core, &initial, 4000, 0);
    write(
        &propagation_svg(&req.core, &result, &initial, &samples)?,
        out,
        "propagation_fig5_4",
        png,
    )?;
    let wire: zonoplan::api::json::PropagateRequestJson =
        serde_json::from_str(include_str!("requests/propagate_fig5_5.json"))?;
    let req = zonoplan::service::PropagateRequest::try_from(wire)?;
    let sets = funnel(&req.core, 20)?;
    let mut polygons = vec![LabelledPolygon {
        label: "initial position set".into(),
        vertices: initial,
        style: PolygonStyle::outline(Rgb::BLACK, 2),
    }];
    for (k, s) in sets.iter().enumerate() {
        polygons.push(LabelledPolygon {
            label: if k % 2 == 0 {
                "T_k, k even"
            } else {
                "T_k, k odd"
            }
            .into(),
            vertices: s.polygon.clone(),
            style: PolygonStyle::filled(if k % 2 == 0 { Rgb::RED } else { Rgb::BLUE }),
        });
    }
    let fig = sets_svg(
        "§5.2 funnel: 20 steps, h = 0.05 s, ω ∈ [−π/8, π/8] (sound envelope)",
        &polygons,
        &[],
        &SetsFigureOptions::default(),
    )?;
    write(&fig, out, "propagation_fig5_5_funnel", png)
}

fn session(spec: &SessionSpec) -> (Vec<SessionStep>, SessionOutcome) {
    let mut steps: Vec<SessionStep> = Vec::new();
    let outcome = run_session(spec, QpSettings::default(), |s| {
        steps.push(s);
        ControlFlow::Continue(())
    });
    (steps, outcome)
}
