//! Obstacles and paths in a plane panel: every obstacle as a translucent region clipped to
//! the shown rectangle (a half-plane as the shaded side beyond its line), a moving one at
//! each of the times the figure shows, and a path's waypoints joined by a dashed line.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::core::config::Path;
use crate::core::geometry::{dot, is_finite};
use crate::core::world::{Obstacle, Shape};

use super::frame::{number, WALL_REACH};
use super::geometry::{Bounds, Point};
use super::panel::{self, Chart, LegendEntry, Swatch};
use super::style::{self, PolygonStyle};
use super::{PanelMap, PlotError};

/// Vertices of the polygon a disc is drawn as: fine enough that no edge is visible at the
/// figures' sizes.
const DISC_VERTICES: usize = 96;
/// The most positions a moving obstacle is drawn at.
pub const MOVING_POSITIONS: usize = 6;

/// The region `shape` covers inside the rectangle `x` × `y`, as a convex polygon
/// (counter-clockwise for polygons and discs; empty when nothing of it is inside). A disc
/// is the polygon inscribed with [`DISC_VERTICES`] vertices.
pub fn obstacle_region(shape: &Shape, x: [f64; 2], y: [f64; 2]) -> Vec<Point> {
    let rect = vec![[x[0], y[0]], [x[1], y[0]], [x[1], y[1]], [x[0], y[1]]];
    let inside = |poly: Vec<Point>| clip_to_rect(poly, x, y);
    match shape {
        // The obstacle is normal · p > offset: the rectangle's part where −normal · p ≤ −offset.
        Shape::HalfPlane { normal, offset } => clip(rect, [-normal[0], -normal[1]], -offset),
        Shape::Polygon { vertices } => inside(vertices.clone()),
        Shape::Disc { center, radius } => inside(
            (0..DISC_VERTICES)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / DISC_VERTICES as f64;
                    [center[0] + radius * a.cos(), center[1] + radius * a.sin()]
                })
                .collect(),
        ),
    }
}

fn clip_to_rect(poly: Vec<Point>, x: [f64; 2], y: [f64; 2]) -> Vec<Point> {
    let poly = clip(poly, [-1.0, 0.0], -x[0]);
    let poly = clip(poly, [1.0, 0.0], x[1]);
    let poly = clip(poly, [0.0, -1.0], -y[0]);
    clip(poly, [0.0, 1.0], y[1])
}

/// The part of the convex polygon `poly` where a · p ≤ b (Sutherland–Hodgman, one edge).
fn clip(poly: Vec<Point>, a: Point, b: f64) -> Vec<Point> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n + 1);
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        let (dp, dq) = (dot(a, p) - b, dot(a, q) - b);
        if dp <= 0.0 {
            out.push(p);
        }
        if (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0) {
            let s = dp / (dp - dq);
            out.push([p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])]);
        }
    }
    // Fewer than three vertices left is a touch, not a region.
    if out.len() < 3 {
        out.clear();
    }
    out
}

/// The times each obstacle is drawn at: a still one once (at the first), a moving one at
/// up to [`MOVING_POSITIONS`] of `times` evenly spaced, the first and the last included.
pub(crate) fn moving_times(times: &[f64]) -> Vec<f64> {
    let n = times.len();
    if n <= MOVING_POSITIONS {
        return times.to_vec();
    }
    let mut picked: Vec<usize> = (0..MOVING_POSITIONS)
        .map(|i| (i as f64 * (n - 1) as f64 / (MOVING_POSITIONS - 1) as f64).round() as usize)
        .collect();
    picked.dedup();
    picked.into_iter().map(|i| times[i]).collect()
}

/// Grows `data` by the drawn positions of every polygon and disc whose box comes within
/// reach of it (as near walls do), so an obstacle beside the sets is shown whole; a
/// half-plane, or an obstacle far away, does not stretch the view.
pub(crate) fn include_near_obstacles(data: &mut Bounds, obstacles: &[Obstacle], times: &[f64]) {
    if data.is_empty() || times.is_empty() {
        return;
    }
    let span = (data.max[0] - data.min[0]).max(data.max[1] - data.min[1]);
    let reach = WALL_REACH * span;
    let near = Bounds {
        min: [data.min[0] - reach, data.min[1] - reach],
        max: [data.max[0] + reach, data.max[1] + reach],
    };
    let shown = moving_times(times);
    let mut grown = *data;
    for o in obstacles {
        let at: &[f64] = if o.is_moving() { &shown } else { &times[..1] };
        for &t in at {
            let b = match o.at(t) {
                Shape::HalfPlane { .. } => continue,
                Shape::Polygon { vertices } => Bounds::of(&vertices),
                Shape::Disc { center, radius } => Bounds::of(&[
                    [center[0] - radius, center[1] - radius],
                    [center[0] + radius, center[1] + radius],
                ]),
            };
            if b.intersects(&near) {
                grown.include(b.min);
                grown.include(b.max);
            }
        }
    }
    *data = grown;
}

/// Every obstacle position and the path must be finite to be drawn.
pub(crate) fn check_world(
    obstacles: &[Obstacle],
    times: &[f64],
    path: Option<&Path>,
) -> Result<(), PlotError> {
    let finite = |s: &Shape| match s {
        Shape::HalfPlane { normal, offset } => is_finite(normal) && offset.is_finite(),
        Shape::Polygon { vertices } => vertices.iter().all(is_finite),
        Shape::Disc { center, radius } => is_finite(center) && radius.is_finite(),
    };
    for o in obstacles {
        for &t in times.iter().take(1).chain(times.last()) {
            if !t.is_finite() || !finite(&o.at(t)) {
                return Err(PlotError::NonFinite("an obstacle"));
            }
        }
    }
    if path.is_some_and(|p| !p.waypoints.iter().all(is_finite)) {
        return Err(PlotError::NonFinite("a path"));
    }
    Ok(())
}

/// Legend entries for the obstacles drawn at `times` (a still one at the first) and the
/// path.
pub(crate) fn push_world_entries(
    legend: &mut Vec<LegendEntry>,
    obstacles: &[Obstacle],
    times: &[f64],
    path: Option<&Path>,
) {
    let fill = |opacity: f64| {
        Swatch::Fill(PolygonStyle {
            fill: Some(style::OBSTACLE_COLOUR),
            fill_opacity: opacity,
            stroke: Some(style::OBSTACLE_COLOUR),
            stroke_width: 1,
        })
    };
    let still = |kind: &str| obstacles.iter().any(|o| !o.is_moving() && o.kind() == kind);
    if still("polygon") || still("disc") {
        legend.push(LegendEntry::new("obstacle", fill(style::OBSTACLE_OPACITY)));
    }
    if still("half_plane") {
        legend.push(LegendEntry::new(
            "half-plane obstacle (beyond: shaded)",
            fill(style::OBSTACLE_OPACITY),
        ));
    }
    if obstacles.iter().any(Obstacle::is_moving) {
        let shown = moving_times(times);
        let label = match (shown.first(), shown.last()) {
            (Some(a), Some(b)) if shown.len() > 1 => format!(
                "moving obstacle at t = {}..{} s ({} positions)",
                number(*a),
                number(*b),
                shown.len()
            ),
            (Some(a), _) => format!("moving obstacle at t = {} s", number(*a)),
            _ => "moving obstacle".into(),
        };
        legend.push(LegendEntry::new(
            label,
            fill(style::MOVING_OBSTACLE_OPACITY),
        ));
    }
    if path.is_some() {
        legend.push(LegendEntry::new(
            "path waypoints",
            Swatch::Dashed(style::PATH_COLOUR),
        ));
    }
}

/// Draws the obstacles inside the panel: a still one at `times[0]`, a moving one at each
/// of [`moving_times`]`(times)`, fainter, its first and last position labelled by time.
pub(crate) fn draw_obstacles(
    chart: &Chart<'_>,
    map: &PanelMap,
    obstacles: &[Obstacle],
    times: &[f64],
) -> Result<(), PlotError> {
    let Some(&first) = times.first() else {
        return Ok(());
    };
    let shown = moving_times(times);
    for o in obstacles {
        if !o.is_moving() {
            region(chart, map, &o.at(first), style::OBSTACLE_OPACITY)?;
            continue;
        }
        for (i, &t) in shown.iter().enumerate() {
            let poly = region(chart, map, &o.at(t), style::MOVING_OBSTACLE_OPACITY)?;
            if (i == 0 || i + 1 == shown.len()) && !poly.is_empty() {
                label(chart, centroid(&poly), &format!("t = {} s", number(t)))?;
            }
        }
    }
    Ok(())
}

/// Fills the visible part of `shape` and outlines its own boundary (not the frame's).
fn region(
    chart: &Chart<'_>,
    map: &PanelMap,
    shape: &Shape,
    opacity: f64,
) -> Result<Vec<Point>, PlotError> {
    let poly = obstacle_region(shape, map.x_range, map.y_range);
    if poly.is_empty() {
        return Ok(poly);
    }
    panel::polygon(
        chart,
        &poly,
        &PolygonStyle {
            fill: Some(style::OBSTACLE_COLOUR),
            fill_opacity: opacity,
            stroke: None,
            stroke_width: 0,
        },
    )?;
    let on_frame = |p: Point| {
        let eps = 1e-9 * (map.x_range[1] - map.x_range[0]).max(map.y_range[1] - map.y_range[0]);
        [
            (p[0] - map.x_range[0]).abs() <= eps,
            (p[0] - map.x_range[1]).abs() <= eps,
            (p[1] - map.y_range[0]).abs() <= eps,
            (p[1] - map.y_range[1]).abs() <= eps,
        ]
    };
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (fa, fb) = (on_frame(a), on_frame(b));
        // An edge along the frame is where the clip cut the shape, not its boundary.
        if (0..4).any(|s| fa[s] && fb[s]) {
            continue;
        }
        panel::line(chart, &[a, b], style::OBSTACLE_COLOUR, 1)?;
    }
    Ok(poly)
}

fn centroid(poly: &[Point]) -> Point {
    let n = poly.len() as f64;
    let (sx, sy) = poly
        .iter()
        .fold((0.0, 0.0), |(sx, sy), p| (sx + p[0], sy + p[1]));
    [sx / n, sy / n]
}

fn label(chart: &Chart<'_>, at: Point, text: &str) -> Result<(), PlotError> {
    let font = (style::FONT, style::LEGEND_SIZE)
        .into_font()
        .color(&style::OBSTACLE_LABEL_COLOUR.rgb())
        .pos(Pos::new(HPos::Center, VPos::Center));
    chart
        .plotting_area()
        .draw(&Text::new(text.to_string(), (at[0], at[1]), font))?;
    Ok(())
}

/// The path: its waypoints as small markers joined by a dashed line.
pub(crate) fn draw_path(chart: &Chart<'_>, path: &Path) -> Result<(), PlotError> {
    panel::polyline(chart, &path.waypoints, style::PATH_COLOUR, 2, true)?;
    panel::dots(chart, &path.waypoints, style::PATH_COLOUR, 4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::geometry::signed_area;

    #[test]
    fn a_half_plane_is_the_shaded_part_of_the_rectangle() {
        // The obstacle x > 0.5 in [0, 1] × [0, 2]: the rectangle's right half.
        let s = Shape::HalfPlane {
            normal: [1.0, 0.0],
            offset: 0.5,
        };
        let poly = obstacle_region(&s, [0.0, 1.0], [0.0, 2.0]);
        assert!((signed_area(&poly) - 1.0).abs() < 1e-12, "{poly:?}");
        assert!(poly.iter().all(|p| p[0] >= 0.5 - 1e-12));
        // Wholly outside the view: nothing.
        let s = Shape::HalfPlane {
            normal: [1.0, 0.0],
            offset: 3.0,
        };
        assert!(obstacle_region(&s, [0.0, 1.0], [0.0, 2.0]).is_empty());
    }

    #[test]
    fn polygons_and_discs_are_clipped_to_the_view() {
        let square = Shape::Polygon {
            vertices: vec![[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]],
        };
        let poly = obstacle_region(&square, [0.0, 1.0], [0.0, 1.0]);
        assert!((signed_area(&poly) - 0.25).abs() < 1e-12, "{poly:?}");
        let disc = Shape::Disc {
            center: [0.0, 0.0],
            radius: 1.0,
        };
        let whole = obstacle_region(&disc, [-2.0, 2.0], [-2.0, 2.0]);
        assert_eq!(whole.len(), DISC_VERTICES);
        assert!((signed_area(&whole) - std::f64::consts::PI).abs() < 0.01);
        let quarter = obstacle_region(&disc, [0.0, 2.0], [0.0, 2.0]);
        assert!((signed_area(&quarter) - std::f64::consts::FRAC_PI_4).abs() < 0.01);
        let far = Shape::Disc {
            center: [10.0, 10.0],
            radius: 1.0,
        };
        assert!(obstacle_region(&far, [0.0, 1.0], [0.0, 1.0]).is_empty());
    }

    #[test]
    fn moving_obstacles_are_shown_at_evenly_spaced_times() {
        let times: Vec<f64> = (0..=30).map(|k| f64::from(k) * 0.1).collect();
        let shown = moving_times(&times);
        assert_eq!(shown.len(), MOVING_POSITIONS);
        assert_eq!(shown[0], 0.0);
        assert_eq!(*shown.last().unwrap(), times[30]);
        assert_eq!(moving_times(&times[..3]), times[..3].to_vec());
        assert!(moving_times(&[]).is_empty());
    }
}
