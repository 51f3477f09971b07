//! Colours, line widths and fonts shared by every figure, as plain data so callers (and the
//! pixel tests) can name the colour a set is drawn with.

use plotters::style::{RGBAColor, RGBColor};

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    pub const WHITE: Self = Self(255, 255, 255);
    pub const BLACK: Self = Self(0, 0, 0);
    /// Fig. 6.1's alternating sets.
    pub const RED: Self = Self(214, 39, 40);
    pub const BLUE: Self = Self(31, 119, 180);
    pub const GREEN: Self = Self(44, 160, 44);
    pub const ORANGE: Self = Self(255, 127, 14);
    pub const PURPLE: Self = Self(148, 103, 189);
    pub const GREY: Self = Self(127, 127, 127);
    /// The shaded half-planes beyond a wall ("the block in black" of Fig. 6.1, lightened so
    /// the axes stay readable).
    pub const WALL: Self = Self(90, 90, 90);

    pub(crate) fn rgb(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }

    pub(crate) fn with_alpha(self, alpha: f64) -> RGBAColor {
        RGBAColor(self.0, self.1, self.2, alpha.clamp(0.0, 1.0))
    }

    /// This colour laid over `below` with opacity `alpha` (source-over): what a renderer
    /// shows where a translucent fill covers `below`.
    pub fn over(self, below: Self, alpha: f64) -> Self {
        let a = alpha.clamp(0.0, 1.0);
        let mix = |s: u8, d: u8| (f64::from(s) * a + f64::from(d) * (1.0 - a)).round() as u8;
        Self(
            mix(self.0, below.0),
            mix(self.1, below.1),
            mix(self.2, below.2),
        )
    }

    /// The colour a fraction `t ∈ [0, 1]` of the way from `self` to `to`.
    pub fn lerp(self, to: Self, t: f64) -> Self {
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * t).round() as u8;
        Self(mix(self.0, to.0), mix(self.1, to.1), mix(self.2, to.2))
    }
}

/// How a polygon is drawn: an optional translucent fill under an optional outline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolygonStyle {
    pub fill: Option<Rgb>,
    /// Opacity of the fill in [0, 1].
    pub fill_opacity: f64,
    pub stroke: Option<Rgb>,
    /// Outline width in pixels.
    pub stroke_width: u32,
}

impl PolygonStyle {
    /// A translucent fill with an outline of the same colour.
    pub fn filled(colour: Rgb) -> Self {
        Self {
            fill: Some(colour),
            fill_opacity: SET_OPACITY,
            stroke: Some(colour),
            stroke_width: 1,
        }
    }

    /// An outline only.
    pub fn outline(colour: Rgb, width: u32) -> Self {
        Self {
            fill: None,
            fill_opacity: 0.0,
            stroke: Some(colour),
            stroke_width: width,
        }
    }
}

/// Fill opacity of state sets: translucent, so overlapping consecutive sets stay visible.
pub const SET_OPACITY: f64 = 0.35;
/// Fill opacity of the interval-hull bands of the time plots.
pub const BAND_OPACITY: f64 = 0.2;
/// Fill opacity of the wall bands (opaque: nothing is drawn under them).
pub const WALL_OPACITY: f64 = 1.0;
/// Fill opacity of a still obstacle (and of a half-plane's shaded side): the sets drawn
/// over it stay readable.
pub const OBSTACLE_OPACITY: f64 = 0.5;
/// Fill opacity of each position of a moving obstacle: fainter, so the copies along its
/// track read as one faded trail where they overlap.
pub const MOVING_OBSTACLE_OPACITY: f64 = 0.2;

/// The colour of X_k in the session figure: red and blue alternating (Fig. 6.1).
pub fn session_set_colour(k: usize) -> Rgb {
    if k.is_multiple_of(2) {
        Rgb::RED
    } else {
        Rgb::BLUE
    }
}

/// The colour of X_{k+j}, j = 0..=n, in the plan figure: graded from dark blue (j = 0) to
/// orange (j = n), so the tube's direction reads at a glance.
pub fn tube_colour(j: usize, n: usize) -> Rgb {
    let t = if n == 0 { 0.0 } else { j as f64 / n as f64 };
    Rgb(8, 48, 107).lerp(Rgb::ORANGE, t)
}

/// The colour of the L_{k+j} boxes in the plan figure.
pub const MODEL_ERROR_COLOUR: Rgb = Rgb::GREEN;
/// x, y, θ in the time plots.
pub const STATE_COLOURS: [Rgb; 3] = [Rgb::BLUE, Rgb::RED, Rgb::GREEN];
/// The reference marker.
pub const REFERENCE_COLOUR: Rgb = Rgb::BLACK;
/// Planned or applied inputs, limits, failure markers.
pub const INPUT_COLOUR: Rgb = Rgb::BLUE;
pub const LIMIT_COLOUR: Rgb = Rgb::GREY;
pub const FAILURE_COLOUR: Rgb = Rgb::PURPLE;
pub const TRUE_STATE_COLOUR: Rgb = Rgb::BLACK;
/// Obstacles: polygons, discs and the shaded side of half-planes (brown, apart from the
/// grey walls and the red and blue sets).
pub const OBSTACLE_COLOUR: Rgb = Rgb(140, 86, 75);
/// The time labels of a moving obstacle's first and last position.
pub const OBSTACLE_LABEL_COLOUR: Rgb = Rgb(70, 43, 37);
/// The vehicle's body drawn at each set's centre (docs/footprint.md).
pub const BODY_COLOUR: Rgb = Rgb(90, 90, 90);
/// A path's waypoints and the dashed line joining them.
pub const PATH_COLOUR: Rgb = Rgb(23, 190, 207);

pub(crate) const FONT: &str = "sans-serif";
pub(crate) const TITLE_SIZE: u32 = 22;
pub(crate) const CAPTION_SIZE: u32 = 17;
pub(crate) const LABEL_SIZE: u32 = 15;
pub(crate) const TICK_SIZE: u32 = 13;
pub(crate) const LEGEND_SIZE: u32 = 14;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn over_blends_source_over() {
        assert_eq!(Rgb::RED.over(Rgb::WHITE, 1.0), Rgb::RED);
        assert_eq!(Rgb::RED.over(Rgb::WHITE, 0.0), Rgb::WHITE);
        // 214·0.5 + 255·0.5 = 234.5 → 235 (round half away from zero).
        assert_eq!(Rgb::RED.over(Rgb::WHITE, 0.5), Rgb(235, 147, 148));
    }

    #[test]
    fn tube_colours_run_from_first_to_last() {
        assert_eq!(tube_colour(0, 4), Rgb(8, 48, 107));
        assert_eq!(tube_colour(4, 4), Rgb::ORANGE);
        assert_eq!(tube_colour(0, 0), Rgb(8, 48, 107));
        assert_ne!(tube_colour(2, 4), tube_colour(3, 4));
    }

    #[test]
    fn session_sets_alternate() {
        assert_eq!(session_set_colour(0), Rgb::RED);
        assert_eq!(session_set_colour(1), Rgb::BLUE);
        assert_eq!(session_set_colour(2), Rgb::RED);
    }
}
