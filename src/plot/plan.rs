//! The plan figure: one step's predicted tube X_{k+j}, j = 0..N (5.70), in graded colours,
//! the model-error boxes L_{k+j} drawn at the predicted centres, the planned centre path,
//! the walls, the obstacles at the predicted step times and the reference (thesis
//! Figs. 6.7–6.8).

use crate::core::config::Walls;
use crate::core::conic::SolveOutcome;
use crate::core::geometry::is_finite;
use crate::core::planner::PlanStep;
use crate::core::world::Obstacle;
use crate::core::zonotope::Zonotope;

use super::frame::{number, walls_of, Frame};
use super::geometry::{zonotope_polygon, Bounds, Point};
use super::panel::{self, Axes, LegendEntry, Swatch};
use super::session::push_wall_entries;
use super::style::{self, PolygonStyle, Rgb};
use super::world::{check_world, draw_obstacles, include_near_obstacles, push_world_entries};
use super::{check_size, Figure, PlotError};

/// The one panel of the plan figure.
pub const PLAN_PANEL: &str = "plan";

/// What the plan figure draws.
#[derive(Debug, Clone, Copy)]
pub struct PlanFigureData<'a> {
    /// X_k, the set the plan starts from.
    pub state: &'a Zonotope,
    pub plan: &'a PlanStep,
    pub reference: [f64; 2],
    pub walls: Walls,
    pub obstacles: &'a [Obstacle],
    /// The time of X_k (s): predicted step j is at `time + j step`, where moving obstacles
    /// are drawn.
    pub time: f64,
    /// h (s).
    pub step: f64,
    /// The step index k, for the title.
    pub k: Option<usize>,
}

/// How the plan figure is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanFigureOptions {
    pub width: u32,
    pub height: u32,
    pub equal_axes: bool,
    /// Replaces the default title.
    pub title: Option<String>,
}

impl Default for PlanFigureOptions {
    fn default() -> Self {
        Self {
            width: 800,
            height: 800,
            equal_axes: true,
            title: None,
        }
    }
}

/// Draws the plan figure. The tube's sets are drawn in order j = 0..N with
/// [`style::tube_colour`]`(j, N)` fills; L_{k+j} is outlined in
/// [`style::MODEL_ERROR_COLOUR`] around the centre of X_{k+j} (of X_k when there is no tube).
/// Obstacles are drawn under the tube in [`style::OBSTACLE_COLOUR`], clipped to the view: a
/// moving one at the predicted step times `time + j step`, j = 0..N (at most
/// [`super::MOVING_POSITIONS`] of them), fainter.
///
/// # Errors
/// `NonFinite` for non-finite sets, reference, obstacles, time or step; `Dimension` for sets
/// of fewer than two
/// coordinates; `Size` for a size outside 200..=8000.
pub fn plan_svg(
    data: &PlanFigureData<'_>,
    options: &PlanFigureOptions,
) -> Result<Figure, PlotError> {
    check_size(options.width, options.height)?;
    if !is_finite(&data.reference) {
        return Err(PlotError::NonFinite("the reference"));
    }
    let qp = &data.plan.qp;
    let tube: Vec<&Zonotope> = match &qp.predicted {
        Some(sets) if !sets.is_empty() => sets.iter().collect(),
        _ => vec![data.state],
    };
    let tube_polys = tube
        .iter()
        .map(|z| zonotope_polygon(z, [0, 1]))
        .collect::<Result<Vec<_>, _>>()?;
    let centres: Vec<Point> = tube
        .iter()
        .map(|z| [z.center()[0], z.center()[1]])
        .collect();
    // L_{k+j} is centred at the origin; it is drawn where it is added, at the centre of X_{k+j}.
    let l_polys = qp
        .model_error_sets()
        .iter()
        .enumerate()
        .map(|(j, l)| {
            let at = centres[j.min(centres.len() - 1)];
            zonotope_polygon(l, [0, 1]).map(|p| {
                let c = [l.center()[0], l.center()[1]];
                p.into_iter()
                    .map(|v| [v[0] - c[0] + at[0], v[1] - c[1] + at[1]])
                    .collect::<Vec<Point>>()
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let n = tube.len() - 1;
    let horizon = qp.model_error.len().saturating_sub(1).max(n);
    if !(data.time.is_finite() && data.step.is_finite()) {
        return Err(PlotError::NonFinite("the time or the step"));
    }
    let times: Vec<f64> = (0..=horizon)
        .map(|j| data.time + j as f64 * data.step)
        .collect();
    check_world(data.obstacles, &times, None)?;
    let walls = walls_of(&data.walls);
    let mut bounds = Bounds::default();
    for p in tube_polys.iter().chain(&l_polys) {
        bounds.include_all(p);
    }
    // The reference is often far from one step's tube (Fig. 6.8 frames the tube): it is
    // shown when it lies within the tube's span of it, else listed as off view.
    let span = (bounds.max[0] - bounds.min[0]).max(bounds.max[1] - bounds.min[1]);
    let reference_shown = (0..2).all(|i| {
        data.reference[i] >= bounds.min[i] - span && data.reference[i] <= bounds.max[i] + span
    });
    if reference_shown {
        bounds.include(data.reference);
    }
    include_near_obstacles(&mut bounds, data.obstacles, &times);
    let fr = Frame::new(bounds, &walls)?;
    let title = options.title.clone().unwrap_or_else(|| default_title(data));

    let mut legend = vec![LegendEntry::new(
        "X_k (j = 0)",
        Swatch::Fill(PolygonStyle::filled(style::tube_colour(0, n))),
    )];
    if n > 0 {
        legend.push(LegendEntry::new(
            format!("X_k+j, j = 1..{n} (graded)"),
            Swatch::Fill(PolygonStyle::filled(style::tube_colour(n, n))),
        ));
        legend.push(LegendEntry::new(
            "planned centres",
            Swatch::Line(Rgb::BLACK, 1),
        ));
    }
    if !l_polys.is_empty() {
        legend.push(LegendEntry::new(
            if qp.predicted.is_some() {
                "L_k+j at the centre of X_k+j"
            } else {
                "L_k+j at the centre of X_k"
            },
            Swatch::Fill(PolygonStyle::outline(style::MODEL_ERROR_COLOUR, 2)),
        ));
    }
    legend.push(LegendEntry::new(
        format!(
            "reference ({}, {}) m{}",
            number(data.reference[0]),
            number(data.reference[1]),
            if reference_shown { "" } else { " (off view)" }
        ),
        Swatch::Cross(style::REFERENCE_COLOUR),
    ));
    push_wall_entries(&mut legend, &fr);
    push_world_entries(&mut legend, data.obstacles, &times, None);

    panel::figure(options.width, options.height, &title, |body| {
        let area = panel::with_legend(body, &legend)?;
        let (chart, map) = panel::chart(
            &area,
            &Axes {
                name: PLAN_PANEL,
                x_label: "x (m)",
                y_label: "y (m)",
                x: fr.x,
                y: fr.y,
                equal: options.equal_axes,
            },
        )?;
        panel::wall_bands(&chart, &map, &fr.shown)?;
        draw_obstacles(&chart, &map, data.obstacles, &times)?;
        for (j, poly) in tube_polys.iter().enumerate() {
            panel::polygon(
                &chart,
                poly,
                &PolygonStyle::filled(style::tube_colour(j, n)),
            )?;
        }
        panel::polygon(
            &chart,
            &tube_polys[0],
            &PolygonStyle::outline(Rgb::BLACK, 2),
        )?;
        for poly in &l_polys {
            panel::polygon(
                &chart,
                poly,
                &PolygonStyle::outline(style::MODEL_ERROR_COLOUR, 2),
            )?;
        }
        if n > 0 {
            panel::line(&chart, &centres, Rgb::BLACK, 1)?;
            panel::dots(&chart, &centres, Rgb::BLACK, 3)?;
        }
        if reference_shown {
            panel::cross(&chart, data.reference, style::REFERENCE_COLOUR)?;
        }
        panel::frame_box(&chart, &map)?;
        Ok(vec![map])
    })
}

fn default_title(data: &PlanFigureData<'_>) -> String {
    let plan = data.plan;
    let at = data.k.map_or_else(String::new, |k| format!(" at k = {k}"));
    let horizon = plan.qp.model_error.len().saturating_sub(1);
    let status = match (plan.qp.outcome, plan.qp.predicted.is_some()) {
        (SolveOutcome::Optimal, true) => format!("optimal, rule {}", plan.rule.as_str()),
        (SolveOutcome::SolverFailure, _) => "no plan: solver failure".into(),
        _ => "infeasible: no predicted tube".into(),
    };
    format!("Plan{at}: N = {horizon}, {status}")
}
