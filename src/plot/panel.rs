//! One chart on a drawing area: axes with units, the data-to-pixel map read back from
//! plotters, drawing primitives in data coordinates, and a legend laid out below the chart
//! (outside the plotting area, so it never hides data).

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::frame::{equalise, tick, Frame, Wall};
use super::geometry::Point;
use super::style::{self, PolygonStyle, Rgb};
use super::{Figure, PanelMap, PlotError};

pub(crate) type Area<'s> = DrawingArea<SVGBackend<'s>, Shift>;
pub(crate) type Chart<'s> =
    ChartContext<'s, SVGBackend<'s>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What a chart shows.
pub(crate) struct Axes<'l> {
    pub name: &'static str,
    pub x_label: &'l str,
    pub y_label: &'l str,
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub equal: bool,
}

/// A `width` × `height` SVG figure on white with `title` on top: `draw` fills the area below
/// the title and returns the maps of the panels it drew.
pub(crate) fn figure(
    width: u32,
    height: u32,
    title: &str,
    draw: impl FnOnce(&Area<'_>) -> Result<Vec<PanelMap>, PlotError>,
) -> Result<Figure, PlotError> {
    let mut svg = String::new();
    let panels = {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let body = caption(&root, title, style::TITLE_SIZE)?;
        let panels = draw(&body)?;
        root.present()?;
        panels
    };
    Ok(Figure {
        svg,
        width,
        height,
        panels,
    })
}

/// Builds the chart on `area` (axes, ticks, unit labels) and reads back its pixel map.
pub(crate) fn chart<'s>(
    area: &Area<'s>,
    axes: &Axes<'_>,
) -> Result<(Chart<'s>, PanelMap), PlotError> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(8)
        .margin_right(16)
        .margin_left(4)
        .margin_bottom(2)
        .x_label_area_size(44)
        .y_label_area_size(66);
    let (mut x, mut y) = (axes.x, axes.y);
    if axes.equal {
        // A first build only measures the plotting area (nothing is drawn without a caption).
        let probe = builder.build_cartesian_2d(0f64..1f64, 0f64..1f64)?;
        let (w, h) = probe.plotting_area().dim_in_pixel();
        (x, y) = equalise(x, y, w.saturating_sub(1), h.saturating_sub(1));
    }
    let mut chart = builder.build_cartesian_2d(x[0]..x[1], y[0]..y[1])?;
    let (x_span, y_span) = (x[1] - x[0], y[1] - y[0]);
    let x_fmt = |v: &f64| tick(*v, x_span);
    let y_fmt = |v: &f64| tick(*v, y_span);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(7)
        .y_labels(7)
        .x_desc(axes.x_label)
        .y_desc(axes.y_label)
        .label_style((style::FONT, style::TICK_SIZE))
        .axis_desc_style((style::FONT, style::LABEL_SIZE))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .draw()?;
    let lo = chart.backend_coord(&(x[0], y[0]));
    let hi = chart.backend_coord(&(x[1], y[1]));
    let map = PanelMap {
        name: axes.name.into(),
        x_range: x,
        y_range: y,
        pixel_x: [f64::from(lo.0), f64::from(hi.0)],
        pixel_y: [f64::from(lo.1), f64::from(hi.1)],
    };
    Ok((chart, map))
}

/// A box around the plotting area (the axes draw only its left and bottom sides).
pub(crate) fn frame_box(chart: &Chart<'_>, map: &PanelMap) -> Result<(), PlotError> {
    let corners = [
        [map.x_range[0], map.y_range[0]],
        [map.x_range[1], map.y_range[0]],
        [map.x_range[1], map.y_range[1]],
        [map.x_range[0], map.y_range[1]],
        [map.x_range[0], map.y_range[0]],
    ];
    line(chart, &corners, Rgb::BLACK, 1)
}

/// A polygon with `style`; two vertices draw a segment and one a dot, so sets of zero
/// width stay visible.
pub(crate) fn polygon(
    chart: &Chart<'_>,
    vertices: &[Point],
    style: &PolygonStyle,
) -> Result<(), PlotError> {
    let pts: Vec<(f64, f64)> = vertices.iter().map(|p| (p[0], p[1])).collect();
    let colour = style.stroke.or(style.fill).unwrap_or(Rgb::BLACK);
    let area = chart.plotting_area();
    match pts.len() {
        0 => {}
        1 => area.draw(&Circle::new(pts[0], 3, colour.rgb().filled()))?,
        2 => area.draw(&PathElement::new(
            pts,
            colour.rgb().stroke_width(style.stroke_width.max(2)),
        ))?,
        _ => {
            if let Some(fill) = style.fill {
                area.draw(&Polygon::new(
                    pts.clone(),
                    fill.with_alpha(style.fill_opacity).filled(),
                ))?;
            }
            if let Some(stroke) = style.stroke {
                let mut closed = pts;
                closed.push(closed[0]);
                area.draw(&PathElement::new(
                    closed,
                    stroke.rgb().stroke_width(style.stroke_width),
                ))?;
            }
        }
    }
    Ok(())
}

/// A polyline through `points` (nothing for fewer than two), solid or dashed.
pub(crate) fn polyline(
    chart: &Chart<'_>,
    points: &[Point],
    colour: Rgb,
    width: u32,
    dashed: bool,
) -> Result<(), PlotError> {
    if points.len() < 2 {
        return Ok(());
    }
    let pts: Vec<(f64, f64)> = points.iter().map(|p| (p[0], p[1])).collect();
    let stroke = colour.rgb().stroke_width(width);
    let area = chart.plotting_area();
    if dashed {
        area.draw(&DashedPathElement::new(pts, 7, 5, stroke))?;
    } else {
        area.draw(&PathElement::new(pts, stroke))?;
    }
    Ok(())
}

/// A convex polygon's boundary, dashed (what is not a set: a body's cover).
pub(crate) fn dashed_outline(
    chart: &Chart<'_>,
    vertices: &[Point],
    colour: Rgb,
    width: u32,
) -> Result<(), PlotError> {
    let mut ring = vertices.to_vec();
    ring.extend(vertices.first());
    polyline(chart, &ring, colour, width, true)
}

pub(crate) fn line(
    chart: &Chart<'_>,
    points: &[Point],
    colour: Rgb,
    width: u32,
) -> Result<(), PlotError> {
    polyline(chart, points, colour, width, false)
}

/// Dots of radius `r` pixels.
pub(crate) fn dots(
    chart: &Chart<'_>,
    points: &[Point],
    colour: Rgb,
    r: u32,
) -> Result<(), PlotError> {
    let area = chart.plotting_area();
    for p in points {
        area.draw(&Circle::new((p[0], p[1]), r, colour.rgb().filled()))?;
    }
    Ok(())
}

/// A cross marker (the reference).
pub(crate) fn cross(chart: &Chart<'_>, p: Point, colour: Rgb) -> Result<(), PlotError> {
    let area = chart.plotting_area();
    area.draw(&Cross::new((p[0], p[1]), 7, colour.rgb().stroke_width(2)))?;
    area.draw(&Circle::new((p[0], p[1]), 9, colour.rgb().stroke_width(1)))?;
    Ok(())
}

/// Shades the half-planes beyond the shown walls and draws each wall's line.
pub(crate) fn wall_bands(
    chart: &Chart<'_>,
    map: &PanelMap,
    walls: &[Wall],
) -> Result<(), PlotError> {
    let area = chart.plotting_area();
    for w in walls {
        let [a, b] = Frame::band(w, map.x_range, map.y_range);
        area.draw(&Rectangle::new(
            [(a[0], a[1]), (b[0], b[1])],
            Rgb::WALL.with_alpha(style::WALL_OPACITY).filled(),
        ))?;
        let edge = if w.axis == 0 {
            [[w.value, map.y_range[0]], [w.value, map.y_range[1]]]
        } else {
            [[map.x_range[0], w.value], [map.x_range[1], w.value]]
        };
        line(chart, &edge, Rgb::BLACK, 2)?;
    }
    Ok(())
}

/// A horizontal (`vertical = false`) or vertical dashed line across the whole panel.
pub(crate) fn rule(
    chart: &Chart<'_>,
    map: &PanelMap,
    at: f64,
    vertical: bool,
    colour: Rgb,
) -> Result<(), PlotError> {
    let pts = if vertical {
        [[at, map.y_range[0]], [at, map.y_range[1]]]
    } else {
        [[map.x_range[0], at], [map.x_range[1], at]]
    };
    polyline(chart, &pts, colour, 2, true)
}

/// What a legend entry shows next to its label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Swatch {
    Fill(PolygonStyle),
    Line(Rgb, u32),
    Dashed(Rgb),
    Dot(Rgb),
    Cross(Rgb),
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegendEntry {
    pub label: String,
    pub swatch: Swatch,
}

impl LegendEntry {
    pub fn new(label: impl Into<String>, swatch: Swatch) -> Self {
        Self {
            label: label.into(),
            swatch,
        }
    }
}

const ROW: u32 = 20;
const SWATCH: i32 = 24;

/// plotters' SVG text is `size / 1.24` pixels high; a sans-serif character is about 0.6 of
/// that wide.
fn text_width(label: &str) -> i32 {
    (f64::from(style::LEGEND_SIZE) / 1.24 * 0.6 * label.chars().count() as f64).ceil() as i32
}

fn entry_width(e: &LegendEntry) -> i32 {
    SWATCH + 6 + text_width(&e.label) + 18
}

/// Lays the entries out in rows of at most `width` pixels: (row, x offset) of each.
fn layout(entries: &[LegendEntry], width: u32) -> Vec<(u32, i32)> {
    let width = width as i32 - 8;
    let (mut row, mut x) = (0, 0);
    entries
        .iter()
        .map(|e| {
            let w = entry_width(e);
            if x > 0 && x + w > width {
                row += 1;
                x = 0;
            }
            let at = (row, x);
            x += w;
            at
        })
        .collect()
}

/// The height a legend of `entries` needs in an area `width` pixels wide.
pub(crate) fn legend_height(entries: &[LegendEntry], width: u32) -> u32 {
    match layout(entries, width).last() {
        Some((rows, _)) => (rows + 1) * ROW + 6,
        None => 0,
    }
}

/// Splits `area` into the chart's part and a legend strip below it, and draws the legend.
pub(crate) fn with_legend<'s>(
    area: &Area<'s>,
    entries: &[LegendEntry],
) -> Result<Area<'s>, PlotError> {
    let (w, h) = area.dim_in_pixel();
    let need = legend_height(entries, w);
    if need == 0 {
        return Ok(area.clone());
    }
    let (top, bottom) = area.split_vertically(h.saturating_sub(need) as i32);
    let left = 10;
    for (e, (row, x)) in entries.iter().zip(layout(entries, w)) {
        let x0 = left + x;
        let yc = (row * ROW + ROW / 2 + 3) as i32;
        let (sx0, sx1) = (x0, x0 + SWATCH);
        match e.swatch {
            Swatch::Fill(s) => {
                let rect = [(sx0, yc - 6), (sx1, yc + 6)];
                if let Some(f) = s.fill {
                    bottom.draw(&Rectangle::new(rect, f.with_alpha(s.fill_opacity).filled()))?;
                }
                if let Some(c) = s.stroke {
                    bottom.draw(&Rectangle::new(
                        rect,
                        c.rgb().stroke_width(s.stroke_width.max(1)),
                    ))?;
                }
            }
            Swatch::Line(c, width) => bottom.draw(&PathElement::new(
                vec![(sx0, yc), (sx1, yc)],
                c.rgb().stroke_width(width),
            ))?,
            Swatch::Dashed(c) => bottom.draw(&DashedPathElement::new(
                vec![(sx0, yc), (sx1, yc)],
                7,
                5,
                c.rgb().stroke_width(2),
            ))?,
            Swatch::Dot(c) => {
                bottom.draw(&Circle::new((sx0 + SWATCH / 2, yc), 3, c.rgb().filled()))?
            }
            Swatch::Cross(c) => bottom.draw(&Cross::new(
                (sx0 + SWATCH / 2, yc),
                6,
                c.rgb().stroke_width(2),
            ))?,
        }
        let text = (style::FONT, style::LEGEND_SIZE)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        bottom.draw(&Text::new(e.label.clone(), (sx1 + 6, yc), text))?;
    }
    Ok(top)
}

/// A caption line at the top of `area`; returns the area below it.
pub(crate) fn caption<'s>(area: &Area<'s>, text: &str, size: u32) -> Result<Area<'s>, PlotError> {
    Ok(area.titled(text, (style::FONT, size).into_font().color(&BLACK))?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pixel_map_agrees_with_plotters() {
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, (640, 480)).into_drawing_area();
        let axes = Axes {
            name: "t",
            x_label: "x (m)",
            y_label: "y (m)",
            x: [-0.3, 1.7],
            y: [10.0, 10.5],
            equal: false,
        };
        let (chart, map) = chart(&root, &axes).unwrap();
        for i in 0..=20 {
            for j in 0..=20 {
                let p = [-0.3 + 0.1 * f64::from(i), 10.0 + 0.025 * f64::from(j)];
                let (px, py) = map.to_pixel(p);
                let (bx, by) = chart.backend_coord(&(p[0], p[1]));
                assert!((px - f64::from(bx)).abs() <= 1.0 && (py - f64::from(by)).abs() <= 1.0);
                let back = map.to_data((px, py));
                assert!((back[0] - p[0]).abs() < 1e-9 && (back[1] - p[1]).abs() < 1e-9);
            }
        }
        assert!(map.pixel_y[0] > map.pixel_y[1], "y grows downwards");
    }

    #[test]
    fn equal_axes_give_equal_scales() {
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, (500, 700)).into_drawing_area();
        let axes = Axes {
            name: "t",
            x_label: "x",
            y_label: "y",
            x: [0.0, 0.2],
            y: [0.0, 2.0],
            equal: true,
        };
        let (_, map) = chart(&root, &axes).unwrap();
        let (sx, sy) = map.pixels_per_unit();
        assert!((sx - sy).abs() < 1e-9 * sx, "{sx} vs {sy}");
        assert!(map.x_range[0] < 0.0 && map.x_range[1] > 0.2);
        assert_eq!(map.y_range, [0.0, 2.0]);
    }

    #[test]
    fn legends_wrap_into_rows() {
        let e = |s: &str| LegendEntry::new(s, Swatch::Dot(Rgb::BLACK));
        let entries: Vec<_> = (0..6).map(|i| e(&format!("entry number {i}"))).collect();
        let one_row = legend_height(&entries, 5000);
        let narrow = legend_height(&entries, 300);
        assert_eq!(one_row, ROW + 6);
        assert!(narrow > one_row);
        assert_eq!(legend_height(&[], 300), 0);
    }
}
