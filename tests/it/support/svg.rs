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
