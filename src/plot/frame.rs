//! What a panel shows: the data's box plus a margin, the walls near enough to matter, and
//! equal scales on request. A wall far from the data is listed, not drawn, so no band is
//! ever as wide as a "no wall" sentinel.

use crate::core::config::{Walls, NO_WALL_MAGNITUDE};

use super::geometry::{Bounds, Point};
use super::PlotError;

/// Fraction of the data span added on each side.
const MARGIN: f64 = 0.06;
/// A wall farther than this fraction of the larger data span from the data is not drawn
/// (and an obstacle farther than it does not stretch the view).
pub(crate) const WALL_REACH: f64 = 0.5;
/// Visible width of a wall band, as a fraction of the shown span along its axis.
const BAND: f64 = 0.08;

/// One wall of (4.4): position coordinate `axis` is at most (`upper`) or at least `value`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Wall {
    pub axis: usize,
    pub value: f64,
    pub upper: bool,
}

impl Wall {
    pub fn name(&self) -> &'static str {
        match (self.axis, self.upper) {
            (0, true) => "x_max",
            (0, false) => "x_min",
            (_, true) => "y_max",
            (_, false) => "y_min",
        }
    }

    pub fn label(&self) -> String {
        format!("wall {} = {} m", self.name(), number(self.value))
    }
}

/// The walls that exist: `None`, non-finite and |v| ≥ 1e20 are "no wall" (core::config).
pub(crate) fn walls_of(w: &Walls) -> Vec<Wall> {
    [
        (0, w.x_max, true),
        (0, w.x_min, false),
        (1, w.y_max, true),
        (1, w.y_min, false),
    ]
    .into_iter()
    .filter_map(|(axis, v, upper)| {
        v.filter(|v| v.is_finite() && v.abs() < NO_WALL_MAGNITUDE)
            .map(|value| Wall { axis, value, upper })
    })
    .collect()
}

/// The shown ranges of a plane panel and which walls fall inside them.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Frame {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub shown: Vec<Wall>,
    pub hidden: Vec<Wall>,
}

impl Frame {
    /// Frames `data` (non-empty, finite) with a margin and the walls within reach.
    pub fn new(data: Bounds, walls: &[Wall]) -> Result<Self, PlotError> {
        let data = if data.is_empty() {
            Bounds::of(&[[0.0, 0.0], [1.0, 1.0]])
        } else {
            data
        };
        let span = (data.max[0] - data.min[0]).max(data.max[1] - data.min[1]);
        let reach = WALL_REACH * span.max(min_span(&data));
        let (mut shown, mut hidden) = (Vec::new(), Vec::new());
        let mut view = data;
        for w in walls {
            let (lo, hi) = (data.min[w.axis], data.max[w.axis]);
            if w.value >= lo - reach && w.value <= hi + reach {
                let mut p = view.min;
                p[w.axis] = w.value;
                view.include(p);
                shown.push(*w);
            } else {
                hidden.push(*w);
            }
        }
        let mut x = pad([view.min[0], view.max[0]], MARGIN)?;
        let mut y = pad([view.min[1], view.max[1]], MARGIN)?;
        for w in &shown {
            let r = if w.axis == 0 { &mut x } else { &mut y };
            let band = BAND * (r[1] - r[0]);
            if w.upper {
                r[1] = r[1].max(w.value + band);
            } else {
                r[0] = r[0].min(w.value - band);
            }
        }
        Ok(Self {
            x,
            y,
            shown,
            hidden,
        })
    }

    /// The rectangle beyond wall `w` inside ranges `x`, `y` (opposite corners).
    pub fn band(w: &Wall, x: [f64; 2], y: [f64; 2]) -> [Point; 2] {
        let r = if w.axis == 0 { x } else { y };
        let (from, to) = if w.upper {
            (w.value.clamp(r[0], r[1]), r[1])
        } else {
            (r[0], w.value.clamp(r[0], r[1]))
        };
        if w.axis == 0 {
            [[from, y[0]], [to, y[1]]]
        } else {
            [[x[0], from], [x[1], to]]
        }
    }
}

/// The smallest span a degenerate range is widened to: 10 % of the magnitude, or 1.
fn min_span(b: &Bounds) -> f64 {
    let m = b.min[0]
        .abs()
        .max(b.max[0].abs())
        .max(b.min[1].abs())
        .max(b.max[1].abs());
    if m > 0.0 {
        0.1 * m
    } else {
        1.0
    }
}

/// `r` widened by `frac` of its span on each side; a (near-)zero span is widened to 10 % of
/// its magnitude (or to 1 at zero) so every axis has a positive, finite length.
pub(crate) fn pad(r: [f64; 2], frac: f64) -> Result<[f64; 2], PlotError> {
    if !(r[0].is_finite() && r[1].is_finite()) || r[0] > r[1] {
        return Err(PlotError::Range(format!("[{}, {}]", r[0], r[1])));
    }
    let mag = r[0].abs().max(r[1].abs());
    let span = r[1] - r[0];
    let (lo, hi) = if span <= 1e-12 * mag || span == 0.0 {
        let half = if mag > 0.0 { 0.05 * mag } else { 0.5 };
        let mid = 0.5 * (r[0] + r[1]);
        (mid - half, mid + half)
    } else {
        (r[0] - frac * span, r[1] + frac * span)
    };
    if lo.is_finite() && hi.is_finite() && hi - lo > 0.0 && (hi - lo).is_finite() {
        Ok([lo, hi])
    } else {
        Err(PlotError::Range(format!("[{}, {}]", r[0], r[1])))
    }
}

/// Widens the range with the finer scale so both axes have the same pixels per unit in a
/// plot `w` × `h` pixels wide.
pub(crate) fn equalise(x: [f64; 2], y: [f64; 2], w: u32, h: u32) -> ([f64; 2], [f64; 2]) {
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let (sx, sy) = (w / (x[1] - x[0]), h / (y[1] - y[0]));
    let widen = |r: [f64; 2], len: f64| {
        let mid = 0.5 * (r[0] + r[1]);
        [mid - 0.5 * len, mid + 0.5 * len]
    };
    if sx > sy {
        (widen(x, w / sy), y)
    } else {
        (x, widen(y, h / sx))
    }
}

/// A number for labels: up to 4 decimals without trailing zeros, scientific when huge/tiny.
pub(crate) fn number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !(1e-4..1e6).contains(&v.abs()) {
        return format!("{v:.3e}");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// A tick label on an axis spanning `span`: enough decimals to tell ticks a tenth of the span
/// apart (so 1e6 + 2e-4 stays readable), scientific only for huge or tiny magnitudes that
/// the span does not need in full.
pub(crate) fn tick(v: f64, span: f64) -> String {
    if v.abs() <= 1e-9 * span.abs() || v == 0.0 {
        return "0".into();
    }
    let decimals = (2.0 - span.abs().log10().floor()).clamp(0.0, 12.0) as usize;
    let needs_digits = span.abs() < 1e-3 * v.abs();
    if !needs_digits && !(1e-4..1e7).contains(&v.abs()) {
        return format!("{v:.2e}");
    }
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(axis: usize, value: f64, upper: bool) -> Wall {
        Wall { axis, value, upper }
    }

    #[test]
    fn absent_and_sentinel_walls_are_dropped() {
        let w = Walls {
            x_min: Some(-1e99),
            x_max: Some(0.22),
            y_min: Some(f64::NAN),
            y_max: None,
        };
        assert_eq!(walls_of(&w), vec![wall(0, 0.22, true)]);
    }

    #[test]
    fn a_near_wall_is_shown_with_a_band_and_a_far_one_is_not() {
        let data = Bounds::of(&[[0.0, 0.0], [0.15, 2.0]]);
        let f = Frame::new(data, &[wall(0, 0.22, true), wall(1, 500.0, true)]).unwrap();
        assert_eq!(f.shown, vec![wall(0, 0.22, true)]);
        assert_eq!(f.hidden, vec![wall(1, 500.0, true)]);
        assert!(f.x[1] > 0.22 && f.x[0] < 0.0);
        assert!(
            f.y[1] < 3.0,
            "the far wall did not stretch the view: {:?}",
            f.y
        );
        let band = Frame::band(&f.shown[0], f.x, f.y);
        assert_eq!(band, [[0.22, f.y[0]], [f.x[1], f.y[1]]]);
        let lower = Frame::band(&wall(1, 0.5, false), f.x, f.y);
        assert_eq!(lower, [[f.x[0], f.y[0]], [f.x[1], 0.5]]);
    }

    #[test]
    fn degenerate_and_huge_ranges() {
        assert_eq!(pad([0.0, 0.0], 0.1).unwrap(), [-0.5, 0.5]);
        let r = pad([2.0, 2.0], 0.1).unwrap();
        assert!((r[0] - 1.9).abs() < 1e-12 && (r[1] - 2.1).abs() < 1e-12);
        let r = pad([1e9, 1e9 + 1e-9], 0.1).unwrap();
        assert!(r[1] > r[0]);
        assert!(pad([-1e308, 1e308], 0.1).is_err());
        assert!(pad([f64::NAN, 1.0], 0.1).is_err());
        let f = Frame::new(Bounds::of(&[[0.3, -0.2]]), &[]).unwrap();
        assert!(f.x[0] < 0.3 && f.x[1] > 0.3 && f.y[0] < -0.2 && f.y[1] > -0.2);
    }

    #[test]
    fn equal_axes_widen_the_finer_axis() {
        let (x, y) = equalise([0.0, 0.2], [0.0, 2.0], 400, 400);
        assert_eq!(y, [0.0, 2.0]);
        assert!((x[0] + 0.9).abs() < 1e-12 && (x[1] - 1.1).abs() < 1e-12);
        let (x, y) = equalise([0.0, 4.0], [0.0, 1.0], 200, 100);
        assert_eq!(x, [0.0, 4.0]);
        assert!((y[1] - y[0] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn numbers_read_well() {
        assert_eq!(number(0.22), "0.22");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(2.0), "2");
        assert_eq!(number(1e7), "1.000e7");
        assert_eq!(tick(0.30000000000000004, 2.0), "0.3");
        assert_eq!(tick(-1e-17, 2.0), "0");
        assert_eq!(tick(0.025, 0.25), "0.025");
        assert_eq!(tick(1e6 + 2e-4, 1e-3), "1000000.0002");
        assert_eq!(tick(3e8, 1e9), "3.00e8");
        assert_eq!(tick(1500.0, 2000.0), "1500");
    }
}
