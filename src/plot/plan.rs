//! The plan figure: one step's predicted tube X_{k+j}, j = 0..N (5.70), in graded colours,
//! the model-error boxes L_{k+j} drawn at the predicted centres, the planned centre path,
//! the walls, the obstacles at the predicted step times and the reference (thesis
//! Figs. 6.7–6.8); with a body, the body at each planned centre and its cover over each set
//! (docs/footprint.md (F3)), the least clearance of those covers in the legend.
//!
//! Any model's plan is drawn ([`model_plan_svg`]): the sets through their (x, y) projection,
//! the heading being state component 2 (every model's x, y, θ come first).

use crate::core::config::Walls;
use crate::core::conic::SolveOutcome;
use crate::core::footprint::{minkowski_sum, Footprint};
use crate::core::geometry::is_finite;
use crate::core::planner::{PlanRule, PlanStep};
use crate::core::world::{heading_range, Obstacle, World};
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

/// What the plan figure draws of a unicycle's (or an Ackermann vehicle's) plan.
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

/// What the plan figure draws of any model's plan: its sets (of the model's dimension),
/// without the model's types, so that every model's plan is drawn by the same code.
#[derive(Debug, Clone)]
pub struct ModelPlanFigureData<'a> {
    /// The model's name for the title (`None`: the unicycle's figure, untitled by model).
    pub model: Option<&'a str>,
    /// X_k.
    pub state: &'a Zonotope,
    /// X_{k+j}, j = 0..N, when the QP had an answer.
    pub predicted: Option<&'a [Zonotope]>,
    /// L_{k+j}, j = 0..N, centred boxes.
    pub model_error: Vec<Zonotope>,
    pub outcome: SolveOutcome,
    pub rule: PlanRule,
    /// The body; the point draws none.
    pub footprint: &'a Footprint,
    pub reference: [f64; 2],
    pub walls: Walls,
    pub obstacles: &'a [Obstacle],
    /// The time of X_k (s).
    pub time: f64,
    /// h (s).
    pub step: f64,
    pub k: Option<usize>,
}

/// The body of a figure that draws none.
static POINT: Footprint = Footprint::Point;

impl<'a> PlanFigureData<'a> {
    /// The same figure's data, model-free (the unicycle's body is drawn by
    /// [`ModelPlanFigureData::footprint`] when the caller sets it).
    pub fn model_free(&self) -> ModelPlanFigureData<'a> {
        let qp = &self.plan.qp;
        ModelPlanFigureData {
            model: None,
            state: self.state,
            predicted: qp.predicted.as_deref(),
            model_error: qp.model_error_sets(),
            outcome: qp.outcome,
            rule: self.plan.rule,
            footprint: &POINT,
            reference: self.reference,
            walls: self.walls,
            obstacles: self.obstacles,
            time: self.time,
            step: self.step,
            k: self.k,
        }
    }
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

/// Draws the plan figure of a unicycle's plan: [`model_plan_svg`] of
/// [`PlanFigureData::model_free`].
///
/// # Errors
/// As [`model_plan_svg`].
pub fn plan_svg(
    data: &PlanFigureData<'_>,
    options: &PlanFigureOptions,
) -> Result<Figure, PlotError> {
    model_plan_svg(&data.model_free(), options)
}

/// Draws the plan figure. The tube's sets are drawn in order j = 0..N with
/// [`style::tube_colour`]`(j, N)` fills; L_{k+j} is outlined in
/// [`style::MODEL_ERROR_COLOUR`] around the centre of X_{k+j} (of X_k when there is no tube).
/// Obstacles are drawn under the tube in [`style::OBSTACLE_COLOUR`], clipped to the view: a
/// moving one at the predicted step times `time + j step`, j = 0..N (at most
/// [`super::MOVING_POSITIONS`] of them), fainter. A body is outlined in
/// [`style::BODY_COLOUR`] at each centre, turned to the centre's heading, and its cover over
/// each set's heading range (F3) dashed around the set.
///
/// # Errors
/// `NonFinite` for non-finite sets, reference, obstacles, time or step; `Dimension` for sets
/// of fewer than two coordinates (three with a body: it needs the heading); `Size` for a
/// size outside 200..=8000.
pub fn model_plan_svg(
    data: &ModelPlanFigureData<'_>,
    options: &PlanFigureOptions,
) -> Result<Figure, PlotError> {
    check_size(options.width, options.height)?;
    if !is_finite(&data.reference) {
        return Err(PlotError::NonFinite("the reference"));
    }
    let tube: Vec<&Zonotope> = match data.predicted {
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
    let l_polys = data
        .model_error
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
    let horizon = data.model_error.len().saturating_sub(1).max(n);
    if !(data.time.is_finite() && data.step.is_finite()) {
        return Err(PlotError::NonFinite("the time or the step"));
    }
    let times: Vec<f64> = (0..=horizon)
        .map(|j| data.time + j as f64 * data.step)
        .collect();
    check_world(data.obstacles, &times, None)?;
    let bodies = Bodies::of(data, &tube, &tube_polys, &times)?;
    let walls = walls_of(&data.walls);
    let mut bounds = Bounds::default();
    for p in tube_polys.iter().chain(&l_polys).chain(&bodies.covers) {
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
            if data.predicted.is_some() {
                "L_k+j at the centre of X_k+j"
            } else {
                "L_k+j at the centre of X_k"
            },
            Swatch::Fill(PolygonStyle::outline(style::MODEL_ERROR_COLOUR, 2)),
        ));
    }
    bodies.push_entries(&mut legend, data.footprint);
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
        bodies.draw(&chart)?;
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

/// The body of a plan figure: placed at each centre, its cover over each set, and the least
/// clearance of the covers (the one the plan's constraints keep non-negative, up to the
/// swept step, which is the session's).
struct Bodies {
    placed: Vec<Vec<Point>>,
    covers: Vec<Vec<Point>>,
    least_clearance: Option<f64>,
}

impl Bodies {
    fn of(
        data: &ModelPlanFigureData<'_>,
        tube: &[&Zonotope],
        polys: &[Vec<Point>],
        times: &[f64],
    ) -> Result<Self, PlotError> {
        let none = Self {
            placed: Vec::new(),
            covers: Vec::new(),
            least_clearance: None,
        };
        if data.footprint.is_point() {
            return Ok(none);
        }
        if let Some(z) = tube.iter().find(|z| z.dim() < 3) {
            return Err(PlotError::Dimension {
                axes: [0, 2],
                dim: z.dim(),
            });
        }
        let placed: Vec<Vec<Point>> = tube
            .iter()
            .map(|z| {
                let c = z.center();
                data.footprint.placed(c[0], c[1], c[2])
            })
            .collect();
        let covers: Vec<Vec<Point>> = tube
            .iter()
            .zip(polys)
            .map(|(z, p)| minkowski_sum(p, &data.footprint.cover(heading_range(z))))
            .collect();
        if !placed.iter().chain(&covers).flatten().all(is_finite) {
            return Err(PlotError::NonFinite("the body"));
        }
        let world =
            World::new(data.walls, data.obstacles.to_vec()).with_footprint(data.footprint.clone());
        let least_clearance = tube
            .iter()
            .zip(times)
            .filter_map(|(z, &t)| world.clearance(t, z))
            .reduce(f64::min);
        Ok(Self {
            placed,
            covers,
            least_clearance,
        })
    }

    fn push_entries(&self, legend: &mut Vec<LegendEntry>, footprint: &Footprint) {
        if self.placed.is_empty() {
            return;
        }
        legend.push(LegendEntry::new(
            format!(
                "{} body at each centre (docs/footprint.md)",
                footprint.kind()
            ),
            Swatch::Fill(PolygonStyle::outline(style::BODY_COLOUR, 1)),
        ));
        let least = self.least_clearance.map_or_else(String::new, |d| {
            format!(", least clearance {} m", number(d))
        });
        legend.push(LegendEntry::new(
            format!("body over each set's headings (F3){least}"),
            Swatch::Dashed(style::BODY_COLOUR),
        ));
    }

    fn draw(&self, chart: &panel::Chart<'_>) -> Result<(), PlotError> {
        for cover in &self.covers {
            panel::dashed_outline(chart, cover, style::BODY_COLOUR, 1)?;
        }
        for body in &self.placed {
            panel::polygon(chart, body, &PolygonStyle::outline(style::BODY_COLOUR, 1))?;
        }
        Ok(())
    }
}

fn default_title(data: &ModelPlanFigureData<'_>) -> String {
    let at = data.k.map_or_else(String::new, |k| format!(" at k = {k}"));
    let model = data.model.map_or_else(String::new, |m| format!(" ({m})"));
    let horizon = data.model_error.len().saturating_sub(1);
    let status = match (data.outcome, data.predicted.is_some()) {
        (SolveOutcome::Optimal, true) => format!("optimal, rule {}", data.rule.as_str()),
        (SolveOutcome::SolverFailure, _) => "no plan: solver failure".into(),
        _ => "infeasible: no predicted tube".into(),
    };
    format!("Plan{model}{at}: N = {horizon}, {status}")
}
