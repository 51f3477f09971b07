//! SVG figures rendered to pixels (resvg), for tests that look at what is drawn.

use resvg::tiny_skia::{Pixmap, Transform};
use resvg::usvg;

/// Renders an SVG document at its own size.
pub fn render_svg(svg: &str) -> Pixmap {
    let tree = usvg::Tree::from_str(svg, &usvg::Options::default()).expect("valid SVG");
    let size = tree.size().to_int_size();
    let mut pixmap = Pixmap::new(size.width(), size.height()).expect("pixmap");
    resvg::render(&tree, Transform::default(), &mut pixmap.as_mut());
    pixmap
}

/// The `<polygon>` fills plotters wrote with colour `fill` ("#RRGGBB"): each one's opacity
/// and vertices in pixels, in drawing order.
pub fn filled_polygons(svg: &str, fill: &str) -> Vec<(f64, Vec<(f64, f64)>)> {
    let attr = |line: &str, name: &str| -> Option<String> {
        let start = line.find(&format!(" {name}=\""))? + name.len() + 3;
        let len = line[start..].find('"')?;
        Some(line[start..start + len].to_string())
    };
    svg.lines()
        .filter(|l| l.trim_start().starts_with("<polygon"))
        .filter(|l| attr(l, "fill").is_some_and(|f| f.eq_ignore_ascii_case(fill)))
        .map(|l| {
            let opacity = attr(l, "opacity").map_or(1.0, |o| o.parse().expect("an opacity"));
            let points = attr(l, "points")
                .unwrap_or_default()
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').expect("x,y");
                    (x.parse().expect("x"), y.parse().expect("y"))
                })
                .collect();
            (opacity, points)
        })
        .collect()
}

/// A colour as plotters writes it into the SVG.
pub fn hex(c: zonoplan::plot::Rgb) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// The mean of pixel points (a centrally symmetric polygon's vertices: its centre).
pub fn centroid(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    let (x, y) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0, y + p.1));
    (x / n, y / n)
}
