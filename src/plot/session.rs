//! The session figure: (a) every X_k in the (x, y) plane with the walls, the obstacles, the
//! waypoints of a path, the reference and the centre path (thesis Fig. 6.1); (b) x, y, θ of the centre against time with their
//! interval-hull bands (Fig. 6.2); (c) the applied inputs against time with the limits of
//! U (Fig. 6.3), one chart per input (the unicycle's v and ω).
//!
//! Any model's session is drawn ([`model_session_svg`]): its sets through their (x, y)
//! projection and x, y, θ (every model's first three states), its own inputs in (c).

use plotters::prelude::*;

use crate::core::config::{ErrorBoundMode, Path, PlannerConfig, Walls};
use crate::core::footprint::{minkowski_sum, Footprint};
use crate::core::geometry::is_finite;
use crate::core::session::{AppliedRule, Certificate, SessionSpec, SessionStep};
use crate::core::unicycle::State;
use crate::core::world::{heading_range, Obstacle};
use crate::core::zonotope::Zonotope;

use super::frame::{self, number, walls_of, Frame, Wall};
use super::geometry::{zonotope_polygon, Bounds, Point};
use super::panel::{self, Axes, LegendEntry, Swatch};
use super::style::{self, PolygonStyle, Rgb};
use super::world::{
    check_world, draw_obstacles, draw_path, include_near_obstacles, push_world_entries,
};
use super::{check_size, Figure, PanelMap, PlotError};

/// Panel (a): the sets in the plane.
pub const SETS_PANEL: &str = "sets";
/// Panel (b): x, y, θ against time.
pub const STATES_PANEL: &str = "states";
/// Panel (c), upper chart: v against time.
pub const SPEED_PANEL: &str = "v";
/// Panel (c), lower chart: ω against time.
pub const OMEGA_PANEL: &str = "omega";

/// What the session figure draws of a unicycle's (or an Ackermann vehicle's) run.
#[derive(Debug, Clone, Copy)]
pub struct SessionFigureData<'a> {
    /// The steps k = 0..K−1, each with X_k and the applied u_k.
    pub steps: &'a [SessionStep],
    /// X_K, the set after the last step (`SessionOutcome::final_state`), if known.
    pub final_state: Option<&'a Zonotope>,
    pub reference: [f64; 2],
    pub walls: Walls,
    /// Drawn at the times of the states shown (a moving one at several of them).
    pub obstacles: &'a [Obstacle],
    /// The waypoints the run followed, if it had a path.
    pub path: Option<&'a Path>,
    /// h, u* and the limits of U.
    pub config: &'a PlannerConfig,
    /// The simulated vehicle x_0..x_K (drawn as dots), when the caller has it.
    pub true_states: Option<&'a [State]>,
}

impl<'a> SessionFigureData<'a> {
    /// The figure data of a run of `spec` (no true states).
    pub fn new(
        spec: &'a SessionSpec,
        steps: &'a [SessionStep],
        final_state: Option<&'a Zonotope>,
    ) -> Self {
        Self {
            steps,
            final_state,
            reference: spec.reference,
            walls: spec.walls,
            obstacles: &spec.obstacles,
            path: spec.path.as_ref(),
            config: &spec.config,
            true_states: None,
        }
    }

    /// The unicycle's inputs: v ∈ [v*, v* + dv_max], ω ∈ [ω* − dω_max, ω* + dω_max] of U
    /// (5.64), or those of `config.input_bounds`.
    pub fn inputs(&self) -> Vec<InputAxis> {
        let cfg = self.config;
        let u = cfg.input_set();
        let bounds = cfg.input_bounds.is_some();
        let limits = |i: usize| {
            let op = cfg.operating_input[i];
            [op + u.lo[i], op + u.hi[i]]
        };
        let label = |thesis: &'static str| if bounds { "input bounds" } else { thesis };
        vec![
            InputAxis {
                panel: SPEED_PANEL,
                symbol: "v",
                description: "speed v",
                unit: "m/s",
                limits: limits(0),
                limit_label: label("v*, v* + dv_max"),
            },
            InputAxis {
                panel: OMEGA_PANEL,
                symbol: "ω",
                description: "turn rate ω",
                unit: "rad/s",
                limits: limits(1),
                limit_label: label("ω* ± dω_max"),
            },
        ]
    }
}

/// One input of a model as chart (c) draws it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputAxis {
    /// The chart's panel name ([`Figure::panel`]).
    pub panel: &'static str,
    /// The input's symbol ("v", "v_x", "α").
    pub symbol: &'static str,
    /// What the caption calls it ("speed v").
    pub description: &'static str,
    pub unit: &'static str,
    /// The limits of U on it, drawn dashed.
    pub limits: [f64; 2],
    pub limit_label: &'static str,
}

/// One step of any model's run as the figure draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureStep {
    pub k: usize,
    pub time: f64,
    /// X_k.
    pub state: Zonotope,
    /// u_k applied, one entry per input.
    pub control: Vec<f64>,
    pub applied: AppliedRule,
    pub certificate: Certificate,
    /// The swept step's clearance (the body's).
    pub clearance: Option<f64>,
}

impl From<&SessionStep> for FigureStep {
    fn from(s: &SessionStep) -> Self {
        Self {
            k: s.k,
            time: s.time,
            state: s.state.clone(),
            control: s.control.as_slice().to_vec(),
            applied: s.applied,
            certificate: s.certificate,
            clearance: s.clearance,
        }
    }
}

/// What the session figure draws of any model's run, without the model's types.
#[derive(Debug, Clone, Copy)]
pub struct ModelSessionFigureData<'a> {
    /// The model's name for the title (`None`: the unicycle's figure, untitled by model).
    pub model: Option<&'a str>,
    pub steps: &'a [FigureStep],
    /// X_K, if known.
    pub final_state: Option<&'a Zonotope>,
    pub reference: [f64; 2],
    pub walls: Walls,
    pub obstacles: &'a [Obstacle],
    pub path: Option<&'a Path>,
    /// h (s), N and the error bound, for the title.
    pub step: f64,
    pub horizon: usize,
    pub error_bound: ErrorBoundMode,
    /// The body drawn at the centres; the point draws none.
    pub footprint: &'a Footprint,
    /// Chart (c)'s inputs, in the order of `FigureStep::control`.
    pub inputs: &'a [InputAxis],
    /// The poses (x, y, θ) of the simulated vehicle x_0..x_K, when the caller has them.
    pub true_states: Option<&'a [State]>,
}

/// How the session figure is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionFigureOptions {
    pub width: u32,
    pub height: u32,
    /// Same scale on x and y in panel (a). The thesis's figures stretch x to show the
    /// manoeuvre; `false` does the same.
    pub equal_axes: bool,
    /// Marks step k_f: a vertical line in the time plots and the outline of X_{k_f}.
    pub failure_step: Option<usize>,
    /// Replaces the default title.
    pub title: Option<String>,
}

impl Default for SessionFigureOptions {
    fn default() -> Self {
        Self {
            width: 1000,
            height: 800,
            equal_axes: true,
            failure_step: None,
            title: None,
        }
    }
}

/// One state of the run: X_k at t_k.
struct Sample<'a> {
    k: usize,
    time: f64,
    set: &'a Zonotope,
}

/// Draws the session figure of a unicycle's run: [`model_session_svg`] with its steps, body
/// and inputs.
///
/// # Errors
/// As [`model_session_svg`].
pub fn session_svg(
    data: &SessionFigureData<'_>,
    options: &SessionFigureOptions,
) -> Result<Figure, PlotError> {
    let steps: Vec<FigureStep> = data.steps.iter().map(FigureStep::from).collect();
    let inputs = data.inputs();
    let cfg = data.config;
    model_session_svg(
        &ModelSessionFigureData {
            model: None,
            steps: &steps,
            final_state: data.final_state,
            reference: data.reference,
            walls: data.walls,
            obstacles: data.obstacles,
            path: data.path,
            step: cfg.step,
            horizon: cfg.horizon,
            error_bound: cfg.error_bound,
            footprint: &cfg.footprint,
            inputs: &inputs,
            true_states: data.true_states,
        },
        options,
    )
}

/// Draws the session figure of any model's run: (a) and (b) from its sets' first three
/// coordinates, (c) one chart per input of `data.inputs`.
///
/// # Errors
/// `NonFinite` if a set, the reference, a true state, an input, h, an obstacle or a path is
/// not finite; `Dimension` for sets of fewer than 3 coordinates or controls that are not
/// one per input; `Size` for a size outside 200..=8000.
pub fn model_session_svg(
    data: &ModelSessionFigureData<'_>,
    options: &SessionFigureOptions,
) -> Result<Figure, PlotError> {
    check_size(options.width, options.height)?;
    let h = data.step;
    if !(h.is_finite() && h > 0.0) {
        return Err(PlotError::NonFinite("the step h"));
    }
    if !is_finite(&data.reference) {
        return Err(PlotError::NonFinite("the reference"));
    }
    let samples = samples(data);
    if let Some(s) = samples.iter().find(|s| s.set.dim() < 3) {
        return Err(PlotError::Dimension {
            axes: [0, 2],
            dim: s.set.dim(),
        });
    }
    if let Some(s) = data
        .steps
        .iter()
        .find(|s| s.control.len() != data.inputs.len())
    {
        return Err(PlotError::Dimension {
            axes: [0, data.inputs.len()],
            dim: s.control.len(),
        });
    }
    let polygons = samples
        .iter()
        .map(|s| zonotope_polygon(s.set, [0, 1]))
        .collect::<Result<Vec<_>, _>>()?;
    let truth: Vec<State> = data.true_states.map(<[State]>::to_vec).unwrap_or_default();
    if !truth.iter().all(|x| x.iter().all(|v| v.is_finite())) {
        return Err(PlotError::NonFinite("a true state"));
    }
    if !data
        .steps
        .iter()
        .all(|s| s.control.iter().all(|v| v.is_finite()) && s.time.is_finite())
    {
        return Err(PlotError::NonFinite("an input"));
    }
    let times: Vec<f64> = samples.iter().map(|s| s.time).collect();
    check_world(data.obstacles, &times, data.path)?;
    let walls = walls_of(&data.walls);
    let title = options.title.clone().unwrap_or_else(|| default_title(data));

    panel::figure(options.width, options.height, &title, |body| {
        let (w, _) = body.dim_in_pixel();
        let (left, right) = body.split_horizontally((f64::from(w) * 0.46) as i32);
        let (_, rh) = right.dim_in_pixel();
        let (b_area, mut rest) = right.split_vertically((f64::from(rh) * 0.36) as i32);
        let ctx = Ctx {
            data,
            options,
            samples: &samples,
            polygons: &polygons,
            truth: &truth,
            walls: &walls,
        };
        let mut maps = vec![ctx.sets_panel(&left)?, ctx.states_panel(&b_area)?];
        // (c) shares the rest of the height evenly among the inputs.
        let n = data.inputs.len();
        for i in 0..n {
            let area = if i + 1 < n {
                let (_, left_h) = rest.dim_in_pixel();
                let (this, next) =
                    rest.split_vertically((f64::from(left_h) / (n - i) as f64) as i32);
                rest = next;
                this
            } else {
                rest.clone()
            };
            maps.push(ctx.input_panel(&area, i)?);
        }
        Ok(maps)
    })
}

fn samples<'a>(data: &ModelSessionFigureData<'a>) -> Vec<Sample<'a>> {
    let h = data.step;
    let mut out: Vec<Sample<'a>> = data
        .steps
        .iter()
        .map(|s| Sample {
            k: s.k,
            time: s.time,
            set: &s.state,
        })
        .collect();
    if let Some(set) = data.final_state {
        let (k, time) = data
            .steps
            .last()
            .map_or((0, 0.0), |s| (s.k + 1, s.time + h));
        out.push(Sample { k, time, set });
    }
    out
}

fn default_title(data: &ModelSessionFigureData<'_>) -> String {
    let no_plan = data
        .steps
        .iter()
        .filter(|s| !matches!(s.applied, AppliedRule::Plan | AppliedRule::Failure))
        .count();
    let model = data.model.map_or_else(String::new, |m| format!(" ({m})"));
    let mut t = format!(
        "Closed-loop session{model}: K = {} steps, h = {} s, N = {}, {} bound",
        data.steps.len(),
        number(data.step),
        data.horizon,
        data.error_bound.as_str()
    );
    if no_plan > 0 {
        t.push_str(&format!(", {no_plan} steps without a plan"));
    }
    let uncertified = data
        .steps
        .iter()
        .filter(|s| s.certificate == Certificate::None)
        .count();
    if uncertified > 0 {
        t.push_str(&format!(", {uncertified} uncertified"));
    }
    t
}

struct Ctx<'a, 'd> {
    data: &'a ModelSessionFigureData<'d>,
    options: &'a SessionFigureOptions,
    samples: &'a [Sample<'d>],
    polygons: &'a [Vec<Point>],
    truth: &'a [State],
    walls: &'a [Wall],
}

impl Ctx<'_, '_> {
    fn failure_time(&self) -> Option<f64> {
        self.options.failure_step.map(|k| k as f64 * self.data.step)
    }

    fn time_range(&self) -> [f64; 2] {
        let end = self
            .samples
            .iter()
            .map(|s| s.time)
            .chain(self.failure_time())
            .fold(self.data.step, f64::max);
        [0.0, end]
    }

    /// The chart of a panel against time ((b) and (c)) under `legend`, which gets the
    /// failure entry when there is a failure.
    fn time_chart<'s>(
        &self,
        area: &panel::Area<'s>,
        mut legend: Vec<LegendEntry>,
        name: &'static str,
        y_label: &str,
        y: [f64; 2],
    ) -> Result<(panel::Chart<'s>, PanelMap), PlotError> {
        if let Some(f) = self.options.failure_step {
            legend.push(LegendEntry::new(
                format!("failure at k = {f}"),
                Swatch::Dashed(style::FAILURE_COLOUR),
            ));
        }
        let area = panel::with_legend(area, &legend)?;
        panel::chart(
            &area,
            &Axes {
                name,
                x_label: "t (s)",
                y_label,
                x: self.time_range(),
                y,
                equal: false,
            },
        )
    }

    /// Draws the failure line (drawn last, over the data) and the frame of a time panel.
    fn end_time_chart(
        &self,
        chart: &panel::Chart<'_>,
        map: PanelMap,
    ) -> Result<PanelMap, PlotError> {
        if let Some(t) = self.failure_time() {
            panel::rule(chart, &map, t, true, style::FAILURE_COLOUR)?;
        }
        panel::frame_box(chart, &map)?;
        Ok(map)
    }

    /// The step of least clearance with a body, its clearance and the body's cover over that
    /// X_k (F3): where the run came nearest to touching, drawn so that the figure shows
    /// what the clearance measures.
    fn tightest_cover(&self) -> Result<Option<(usize, f64, Vec<Point>)>, PlotError> {
        let body = self.data.footprint;
        if body.is_point() {
            return Ok(None);
        }
        let Some((i, d)) = self
            .data
            .steps
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.clearance.filter(|d| d.is_finite()).map(|d| (i, d)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return Ok(None);
        };
        let set = &self.data.steps[i].state;
        let cover = minkowski_sum(&self.polygons[i], &body.cover(heading_range(set)));
        if !cover.iter().all(is_finite) {
            return Err(PlotError::NonFinite("the body"));
        }
        Ok(Some((self.data.steps[i].k, d, cover)))
    }

    /// Panel (a), Fig. 6.1.
    fn sets_panel(&self, area: &panel::Area<'_>) -> Result<PanelMap, PlotError> {
        let data = self.data;
        let area = panel::caption(
            area,
            "(a) state sets X_k, projected on (x, y)",
            style::CAPTION_SIZE,
        )?;
        let tightest = self.tightest_cover()?;
        let mut bounds = Bounds::default();
        for p in self.polygons.iter().chain(tightest.as_ref().map(|t| &t.2)) {
            bounds.include_all(p);
        }
        bounds.include(data.reference);
        for x in self.truth {
            bounds.include([x[0], x[1]]);
        }
        if let Some(path) = data.path {
            bounds.include_all(&path.waypoints);
        }
        let times: Vec<f64> = self.samples.iter().map(|s| s.time).collect();
        include_near_obstacles(&mut bounds, data.obstacles, &times);
        let fr = Frame::new(bounds, self.walls)?;
        let failure = self
            .options
            .failure_step
            .and_then(|f| self.samples.iter().position(|s| s.k == f));
        let mut legend = vec![
            LegendEntry::new(
                "X_k, k even",
                Swatch::Fill(PolygonStyle::filled(style::session_set_colour(0))),
            ),
            LegendEntry::new(
                "X_k, k odd",
                Swatch::Fill(PolygonStyle::filled(style::session_set_colour(1))),
            ),
            LegendEntry::new("centre path", Swatch::Line(Rgb::BLACK, 1)),
            LegendEntry::new(
                format!(
                    "reference ({}, {}) m",
                    number(data.reference[0]),
                    number(data.reference[1])
                ),
                Swatch::Cross(style::REFERENCE_COLOUR),
            ),
        ];
        if !self.truth.is_empty() {
            legend.push(LegendEntry::new(
                "true state",
                Swatch::Dot(style::TRUE_STATE_COLOUR),
            ));
        }
        if let Some(f) = self.options.failure_step {
            legend.push(LegendEntry::new(
                format!("failure at k = {f}"),
                Swatch::Fill(PolygonStyle::outline(style::FAILURE_COLOUR, 3)),
            ));
        }
        let body = data.footprint;
        if !body.is_point() {
            legend.push(LegendEntry::new(
                format!("{} body at the centre (docs/footprint.md)", body.kind()),
                Swatch::Fill(PolygonStyle::outline(style::BODY_COLOUR, 1)),
            ));
        }
        if let Some((k, d, _)) = &tightest {
            legend.push(LegendEntry::new(
                format!(
                    "body over X_{k}'s headings (F3), the step of least clearance: {} m",
                    number(*d)
                ),
                Swatch::Dashed(style::BODY_COLOUR),
            ));
        }
        push_wall_entries(&mut legend, &fr);
        push_world_entries(&mut legend, data.obstacles, &times, data.path);
        let area = panel::with_legend(&area, &legend)?;
        let (chart, map) = panel::chart(
            &area,
            &Axes {
                name: SETS_PANEL,
                x_label: "x (m)",
                y_label: "y (m)",
                x: fr.x,
                y: fr.y,
                equal: self.options.equal_axes,
            },
        )?;
        panel::wall_bands(&chart, &map, &fr.shown)?;
        draw_obstacles(&chart, &map, data.obstacles, &times)?;
        for (s, poly) in self.samples.iter().zip(self.polygons) {
            panel::polygon(
                &chart,
                poly,
                &PolygonStyle::filled(style::session_set_colour(s.k)),
            )?;
        }
        if !body.is_point() {
            for s in self.samples {
                let c = s.set.center();
                panel::polygon(
                    &chart,
                    &body.placed(c[0], c[1], c[2]),
                    &PolygonStyle::outline(style::BODY_COLOUR, 1),
                )?;
            }
        }
        if let Some((_, _, cover)) = &tightest {
            panel::dashed_outline(&chart, cover, style::BODY_COLOUR, 2)?;
        }
        if let Some(i) = failure {
            panel::polygon(
                &chart,
                &self.polygons[i],
                &PolygonStyle::outline(style::FAILURE_COLOUR, 3),
            )?;
        }
        let path: Vec<Point> = self
            .samples
            .iter()
            .map(|s| [s.set.center()[0], s.set.center()[1]])
            .collect();
        panel::line(&chart, &path, Rgb::BLACK, 1)?;
        let truth: Vec<Point> = self.truth.iter().map(|x| [x[0], x[1]]).collect();
        panel::dots(&chart, &truth, style::TRUE_STATE_COLOUR, 2)?;
        // Over the sets, so that waypoints the run passed through stay visible.
        if let Some(path) = data.path {
            draw_path(&chart, path)?;
        }
        panel::cross(&chart, data.reference, style::REFERENCE_COLOUR)?;
        panel::frame_box(&chart, &map)?;
        Ok(map)
    }

    /// Panel (b), Fig. 6.2: the centre's x, y, θ with the interval hull of each set.
    fn states_panel(&self, area: &panel::Area<'_>) -> Result<PanelMap, PlotError> {
        let data = self.data;
        let area = panel::caption(area, "(b) state against time", style::CAPTION_SIZE)?;
        let hulls: Vec<_> = self.samples.iter().map(|s| s.set.interval_hull()).collect();
        let mut values: Vec<f64> = hulls
            .iter()
            .flat_map(|(lo, hi)| (0..3).flat_map(move |i| [lo[i], hi[i]]))
            .collect();
        values.extend(data.reference);
        values.extend(self.truth.iter().flat_map(|x| x.iter().copied()));
        let (lo, hi) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.0, 1.0) };
        let reach = 0.5 * (hi - lo).max(1e-9);
        let near: Vec<&Wall> = self
            .walls
            .iter()
            .filter(|w| w.value >= lo - reach && w.value <= hi + reach)
            .collect();
        let (lo, hi) = near
            .iter()
            .fold((lo, hi), |(a, b), w| (a.min(w.value), b.max(w.value)));
        let y = frame::pad([lo, hi], 0.06)?;
        let names = ["x (m)", "y (m)", "θ (rad)"];
        let mut legend: Vec<LegendEntry> = names
            .iter()
            .zip(style::STATE_COLOURS)
            .map(|(n, c)| LegendEntry::new(*n, Swatch::Line(c, 2)))
            .collect();
        legend.push(LegendEntry::new(
            "interval hull",
            Swatch::Fill(PolygonStyle {
                fill: Some(Rgb::GREY),
                fill_opacity: style::BAND_OPACITY,
                stroke: None,
                stroke_width: 0,
            }),
        ));
        legend.push(LegendEntry::new("x_ref, y_ref", Swatch::Dashed(Rgb::GREY)));
        for w in &near {
            legend.push(LegendEntry::new(w.label(), Swatch::Line(Rgb::WALL, 2)));
        }
        if !self.truth.is_empty() {
            legend.push(LegendEntry::new(
                "true state",
                Swatch::Dot(style::TRUE_STATE_COLOUR),
            ));
        }
        let (chart, map) = self.time_chart(&area, legend, STATES_PANEL, "x, y (m); θ (rad)", y)?;
        for i in 0..3 {
            let c = style::STATE_COLOURS[i];
            let mut band: Vec<Point> = self
                .samples
                .iter()
                .zip(&hulls)
                .map(|(s, (_, hi))| [s.time, hi[i]])
                .collect();
            band.extend(
                self.samples
                    .iter()
                    .zip(&hulls)
                    .rev()
                    .map(|(s, (lo, _))| [s.time, lo[i]]),
            );
            if band.len() >= 4 {
                panel::polygon(
                    &chart,
                    &band,
                    &PolygonStyle {
                        fill: Some(c),
                        fill_opacity: style::BAND_OPACITY,
                        stroke: None,
                        stroke_width: 0,
                    },
                )?;
            }
        }
        for (i, r) in data.reference.iter().enumerate() {
            panel::rule(&chart, &map, *r, false, style::STATE_COLOURS[i])?;
        }
        for w in &near {
            panel::line(
                &chart,
                &[[map.x_range[0], w.value], [map.x_range[1], w.value]],
                Rgb::WALL,
                2,
            )?;
        }
        for i in 0..3 {
            let c = style::STATE_COLOURS[i];
            let pts: Vec<Point> = self
                .samples
                .iter()
                .map(|s| [s.time, s.set.center()[i]])
                .collect();
            panel::line(&chart, &pts, c, 2)?;
            if pts.len() == 1 {
                panel::dots(&chart, &pts, c, 3)?;
            }
            let truth: Vec<Point> = self
                .truth
                .iter()
                .enumerate()
                .map(|(k, x)| [k as f64 * data.step, x[i]])
                .collect();
            panel::dots(&chart, &truth, style::TRUE_STATE_COLOUR, 2)?;
        }
        self.end_time_chart(&chart, map)
    }

    /// Panel (c), Fig. 6.3: input `i` of `data.inputs` as applied, zero-order hold, with the
    /// limits of U on it (the unicycle's v ∈ [v*, v* + dv_max], ω ∈ [ω* − dω_max, ω* + dω_max]
    /// (5.64), or its `input_bounds`).
    fn input_panel(&self, area: &panel::Area<'_>, i: usize) -> Result<PanelMap, PlotError> {
        let input = &self.data.inputs[i];
        let h = self.data.step;
        let limits = input.limits;
        if !limits.iter().all(|v| v.is_finite()) {
            return Err(PlotError::NonFinite("the input limits"));
        }
        let (name, unit, limit_label) = (input.panel, input.symbol, input.limit_label);
        let caption = format!("(c) inputs applied: {}", input.description);
        let label = format!("{} ({})", input.symbol, input.unit);
        let area = panel::caption(area, &caption, style::CAPTION_SIZE)?;
        let mut path: Vec<Point> = Vec::with_capacity(2 * self.data.steps.len());
        for s in self.data.steps {
            path.push([s.time, s.control[i]]);
            path.push([s.time + h, s.control[i]]);
        }
        // A failed actuator's steps are marked by the failure line instead; the fallbacks
        // with a certificate (plan tail, stop) apart from those without (u*, red).
        let marks = |uncertified: bool| -> Vec<Point> {
            self.data
                .steps
                .iter()
                .filter(|s| !matches!(s.applied, AppliedRule::Plan | AppliedRule::Failure))
                .filter(|s| (s.certificate == Certificate::None) == uncertified)
                .map(|s| [s.time + 0.5 * h, s.control[i]])
                .collect()
        };
        let (fallback, uncertified) = (marks(false), marks(true));
        let (lo, hi) = path
            .iter()
            .map(|p| p[1])
            .chain(limits)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let y = frame::pad([lo, hi], 0.08)?;
        let mut legend = vec![
            LegendEntry::new(
                format!("{unit} applied"),
                Swatch::Line(style::INPUT_COLOUR, 2),
            ),
            LegendEntry::new(
                format!("limits {limit_label}"),
                Swatch::Dashed(style::LIMIT_COLOUR),
            ),
        ];
        if !fallback.is_empty() {
            legend.push(LegendEntry::new(
                "no plan: certified fallback",
                Swatch::Cross(Rgb::ORANGE),
            ));
        }
        if !uncertified.is_empty() {
            legend.push(LegendEntry::new(
                "no plan: uncertified (u*)",
                Swatch::Cross(Rgb::RED),
            ));
        }
        let (chart, map) = self.time_chart(&area, legend, name, &label, y)?;
        for l in limits {
            panel::rule(&chart, &map, l, false, style::LIMIT_COLOUR)?;
        }
        panel::line(&chart, &path, style::INPUT_COLOUR, 2)?;
        let area = chart.plotting_area();
        for (points, colour) in [(&fallback, Rgb::ORANGE), (&uncertified, Rgb::RED)] {
            for p in points {
                area.draw(&Cross::new((p[0], p[1]), 5, colour.rgb().stroke_width(2)))?;
            }
        }
        self.end_time_chart(&chart, map)
    }
}

/// Legend entries for the walls: shaded ones, and those too far from the data to draw.
pub(crate) fn push_wall_entries(legend: &mut Vec<LegendEntry>, fr: &Frame) {
    for w in &fr.shown {
        legend.push(LegendEntry::new(
            format!("{} (beyond: shaded)", w.label()),
            Swatch::Fill(PolygonStyle {
                fill: Some(Rgb::WALL),
                fill_opacity: style::WALL_OPACITY,
                stroke: Some(Rgb::BLACK),
                stroke_width: 1,
            }),
        ));
    }
    for w in &fr.hidden {
        legend.push(LegendEntry::new(
            format!("{} (off view)", w.label()),
            Swatch::Line(Rgb::WALL, 2),
        ));
    }
}
