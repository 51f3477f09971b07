//! SVG figures of sessions and plans in the style of the thesis's Chapter 6, drawn with
//! `plotters`' SVG backend (text stays `<text>`, so no font files are needed to write them).
//!
//! | figure | function | thesis |
//! |---|---|---|
//! | a session: X_k in the plane, x/y/θ against time, v and ω against time | [`session_svg`] | Figs. 6.1, 6.2, 6.3 |
//! | any model's session (`omni`, `unicycle_dynamic`): the same, its own inputs in (c) | [`model_session_svg`] | Figs. 6.1, 6.2, 6.3 |
//! | one plan: the predicted tube X_{k+j} with the L_{k+j} boxes | [`plan_svg`] | Figs. 6.7, 6.8 |
//! | any model's plan, its body at the centres and over the sets | [`model_plan_svg`] | Figs. 6.7, 6.8 |
//! | any labelled convex polygons and points | [`sets_svg`] | e.g. Fig. 5.4 |
//! | a §5.2 propagation: Z, the sets T, the envelope, exact samples | [`propagation_svg`] | Fig. 5.4 |
//! | a sweep: one metric against one parameter, a series per mode | [`sweep_svg`] | Chapter 6's studies |
//!
//! Every figure comes back with the data-to-pixel map of each of its panels
//! ([`PanelMap`]), read from the chart plotters laid out, so a caller (or a test) can tell
//! where a data point was drawn.

mod frame;
pub mod geometry;
mod panel;
mod plan;
mod propagation;
mod session;
mod sets;
pub mod style;
mod sweep;
mod world;

pub use geometry::{convex_hull, polygon_contains, zonotope_polygon, Point};
pub use plan::{
    model_plan_svg, plan_svg, ModelPlanFigureData, PlanFigureData, PlanFigureOptions, PLAN_PANEL,
};
pub use propagation::{exact_end_positions, propagation_svg};
pub use session::{
    model_session_svg, session_svg, FigureStep, InputAxis, ModelSessionFigureData,
    SessionFigureData, SessionFigureOptions, OMEGA_PANEL, SETS_PANEL, SPEED_PANEL, STATES_PANEL,
};
pub use sets::{sets_svg, LabelledPoints, LabelledPolygon, SetsFigureOptions, SETS_FIGURE_PANEL};
pub use style::{PolygonStyle, Rgb};
pub use sweep::{sweep_svg, SweepSeries, SWEEP_PANEL};
pub use world::{obstacle_region, MOVING_POSITIONS};

/// A rendered figure: the SVG document and where each panel put its data.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub svg: String,
    pub width: u32,
    pub height: u32,
    pub panels: Vec<PanelMap>,
}

impl Figure {
    /// The panel called `name` (see the `*_PANEL` constants).
    pub fn panel(&self, name: &str) -> Option<&PanelMap> {
        self.panels.iter().find(|p| p.name == name)
    }
}

/// The affine map from one panel's data coordinates to SVG pixels (y grows downwards).
///
/// plotters rounds every drawn coordinate down to a whole pixel, so what it drew for a point
/// lies within one pixel of [`PanelMap::to_pixel`] (towards the lower left).
#[derive(Debug, Clone, PartialEq)]
pub struct PanelMap {
    pub name: String,
    /// The data range shown along x: [left, right].
    pub x_range: [f64; 2],
    /// The data range shown along y: [bottom, top].
    pub y_range: [f64; 2],
    /// Pixel x of `x_range[0]` and `x_range[1]`.
    pub pixel_x: [f64; 2],
    /// Pixel y of `y_range[0]` and `y_range[1]`.
    pub pixel_y: [f64; 2],
}

impl PanelMap {
    /// The pixel of data point `p`.
    pub fn to_pixel(&self, p: [f64; 2]) -> (f64, f64) {
        let along = |v: f64, range: [f64; 2], pixel: [f64; 2]| {
            pixel[0] + (v - range[0]) / (range[1] - range[0]) * (pixel[1] - pixel[0])
        };
        (
            along(p[0], self.x_range, self.pixel_x),
            along(p[1], self.y_range, self.pixel_y),
        )
    }

    /// The data point at pixel `(px, py)`.
    pub fn to_data(&self, (px, py): (f64, f64)) -> [f64; 2] {
        let back = |v: f64, range: [f64; 2], pixel: [f64; 2]| {
            range[0] + (v - pixel[0]) / (pixel[1] - pixel[0]) * (range[1] - range[0])
        };
        [
            back(px, self.x_range, self.pixel_x),
            back(py, self.y_range, self.pixel_y),
        ]
    }

    /// Pixels per data unit along x and y (equal for equal axes, up to rounding).
    pub fn pixels_per_unit(&self) -> (f64, f64) {
        (
            (self.pixel_x[1] - self.pixel_x[0]).abs() / (self.x_range[1] - self.x_range[0]),
            (self.pixel_y[1] - self.pixel_y[0]).abs() / (self.y_range[1] - self.y_range[0]),
        )
    }

    /// Whether data point `p` is inside the shown ranges.
    pub fn shows(&self, p: [f64; 2]) -> bool {
        (self.x_range[0]..=self.x_range[1]).contains(&p[0])
            && (self.y_range[0]..=self.y_range[1]).contains(&p[1])
    }
}

/// Why a figure could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    #[error("{0} has a non-finite coordinate")]
    NonFinite(&'static str),
    #[error("cannot project onto axes {axes:?} of a {dim}-dimensional set")]
    Dimension { axes: [usize; 2], dim: usize },
    #[error("the data span too large a range to draw ({0})")]
    Range(String),
    #[error("figure size {width}×{height} is outside 200..=8000 pixels")]
    Size { width: u32, height: u32 },
    #[error("drawing failed: {0}")]
    Drawing(String),
}

/// Figure sizes accepted (pixels per side).
pub(crate) fn check_size(width: u32, height: u32) -> Result<(), PlotError> {
    let ok = |v: u32| (200..=8000).contains(&v);
    if ok(width) && ok(height) {
        Ok(())
    } else {
        Err(PlotError::Size { width, height })
    }
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for PlotError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        Self::Drawing(e.to_string())
    }
}
