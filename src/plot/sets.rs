//! A generic figure of labelled convex polygons and sample points in the plane, for figures
//! built from plain data (e.g. the §5.2 propagation of Fig. 5.4: the initial set, the per-θ
//! or per-ω sets and their envelope).

use crate::core::geometry::is_finite;

use super::frame::Frame;
use super::geometry::{Bounds, Point};
use super::panel::{self, Axes, LegendEntry, Swatch};
use super::style::{PolygonStyle, Rgb};
use super::{check_size, Figure, PlotError};

/// The one panel of the sets figure.
pub const SETS_FIGURE_PANEL: &str = "sets";

/// A convex polygon (vertices in order, e.g. from [`super::zonotope_polygon`] or
/// [`super::convex_hull`]) with its legend label; polygons sharing a label share one legend
/// entry, and an empty label has none.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledPolygon {
    pub label: String,
    pub vertices: Vec<Point>,
    pub style: PolygonStyle,
}

/// Sample points drawn as dots of `radius` pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledPoints {
    pub label: String,
    pub points: Vec<Point>,
    pub colour: Rgb,
    pub radius: u32,
}

/// How the sets figure is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct SetsFigureOptions {
    pub width: u32,
    pub height: u32,
    pub equal_axes: bool,
    /// Axis labels, with units.
    pub x_label: String,
    pub y_label: String,
}

impl Default for SetsFigureOptions {
    fn default() -> Self {
        Self {
            width: 800,
            height: 800,
            equal_axes: true,
            x_label: "x (m)".into(),
            y_label: "y (m)".into(),
        }
    }
}

/// Draws `polygons` in the order given (later ones on top), then `points`.
///
/// # Errors
/// `NonFinite` if a vertex or point is not finite; `Size` for a size outside 200..=8000.
pub fn sets_svg(
    title: &str,
    polygons: &[LabelledPolygon],
    points: &[LabelledPoints],
    options: &SetsFigureOptions,
) -> Result<Figure, PlotError> {
    check_size(options.width, options.height)?;
    let mut bounds = Bounds::default();
    for p in polygons {
        if !p.vertices.iter().all(is_finite) {
            return Err(PlotError::NonFinite("a polygon"));
        }
        bounds.include_all(&p.vertices);
    }
    for s in points {
        if !s.points.iter().all(is_finite) {
            return Err(PlotError::NonFinite("a sample point"));
        }
        bounds.include_all(&s.points);
    }
    let fr = Frame::new(bounds, &[])?;
    let mut legend: Vec<LegendEntry> = Vec::new();
    let mut push = |label: &str, swatch: Swatch| {
        if !label.is_empty() && !legend.iter().any(|e| e.label == label) {
            legend.push(LegendEntry::new(label, swatch));
        }
    };
    for p in polygons {
        push(&p.label, Swatch::Fill(p.style));
    }
    for s in points {
        push(&s.label, Swatch::Dot(s.colour));
    }

    panel::figure(options.width, options.height, title, |body| {
        let area = panel::with_legend(body, &legend)?;
        let (chart, map) = panel::chart(
            &area,
            &Axes {
                name: SETS_FIGURE_PANEL,
                x_label: &options.x_label,
                y_label: &options.y_label,
                x: fr.x,
                y: fr.y,
                equal: options.equal_axes,
            },
        )?;
        for p in polygons {
            panel::polygon(&chart, &p.vertices, &p.style)?;
        }
        for s in points {
            panel::dots(&chart, &s.points, s.colour, s.radius.max(1))?;
        }
        panel::frame_box(&chart, &map)?;
        Ok(vec![map])
    })
}
