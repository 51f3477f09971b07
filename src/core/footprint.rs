//! The vehicle's footprint (docs/footprint.md): the body about the reference point, in the
//! body frame, and what every constraint and clearance needs of it when the heading is only
//! known to lie in an interval Θ:
//!
//! - [`Footprint::support`], the exact support max_{θ ∈ Θ, q ∈ F} a·R(θ)q of the rotated body,
//!   which tightens a half-plane row a·p ≤ β of the reference point (docs/footprint.md (F1));
//! - [`Footprint::cover`], a convex polygon containing R(θ)F for every θ ∈ Θ, which inflates
//!   a position polygon for the clearance metrics and certificates (F3);
//! - [`Footprint::reach`], the body's farthest point from the reference point: the cover of
//!   any heading, used where the heading is not tracked (the failures' continuations, F4).

use std::f64::consts::{PI, TAU};

use super::geometry::{convex_hull, Point};
use super::interval::Interval;

/// Sides of the regular polygon that circumscribes a disc (a cover within
/// 1/cos(π/32) − 1 = 0.48 % of the radius).
const DISC_COVER_SIDES: usize = 32;
/// The largest angle of one piece of a vertex's arc in [`Footprint::cover`]: each piece is
/// covered by its chord's end points and the meeting point of their tangents, 1/cos(π/32)
/// of the radius out at most.
const ARC_PIECE: f64 = PI / 16.0;

/// The body about the reference point (m, body frame: x ahead, y to the left).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Footprint {
    /// The thesis's vehicle: the reference point alone (the default).
    #[default]
    Point,
    Disc {
        radius: f64,
    },
    /// A convex polygon, counter-clockwise, about the reference point.
    Polygon {
        vertices: Vec<Point>,
    },
}

impl Footprint {
    pub fn is_point(&self) -> bool {
        matches!(self, Self::Point)
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Self::Point => "point",
            Self::Disc { .. } => "disc",
            Self::Polygon { .. } => "polygon",
        }
    }

    /// max |q| over the body (m): it covers the body at every heading (F4).
    pub fn reach(&self) -> f64 {
        match self {
            Self::Point => 0.0,
            Self::Disc { radius } => *radius,
            Self::Polygon { vertices } => vertices
                .iter()
                .map(|q| q[0].hypot(q[1]))
                .fold(0.0, f64::max),
        }
    }

    /// (F1): max over θ ∈ `headings` and q in the body of a·R(θ)q, for a unit normal a. A
    /// linear function on a convex polygon peaks at a vertex, and a·R(θ)q = |q| cos(θ + φ_q
    /// − φ_a) peaks on Θ at an end point or where the cosine is 1.
    pub fn support(&self, a: Point, headings: Interval) -> f64 {
        match self {
            Self::Point => 0.0,
            Self::Disc { radius } => *radius * a[0].hypot(a[1]),
            Self::Polygon { vertices } => {
                let (norm_a, phi_a) = (a[0].hypot(a[1]), a[1].atan2(a[0]));
                vertices
                    .iter()
                    .map(|q| {
                        let phase = q[1].atan2(q[0]) - phi_a;
                        norm_a * q[0].hypot(q[1]) * max_cos(headings.shift(phase))
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            }
        }
    }

    /// (F3): a convex polygon (counter-clockwise) that contains R(θ)F for every θ ∈
    /// `headings`; empty for the point footprint (nothing to add).
    pub fn cover(&self, headings: Interval) -> Vec<Point> {
        match self {
            Self::Point => Vec::new(),
            Self::Disc { radius } => circumscribed(*radius, Interval::new(0.0, TAU), 0.0),
            Self::Polygon { vertices } => {
                let mut points = Vec::new();
                for q in vertices {
                    let (r, phi) = (q[0].hypot(q[1]), q[1].atan2(q[0]));
                    points.extend(circumscribed(r, headings, phi));
                }
                convex_hull(&points)
            }
        }
    }

    /// The body at pose (x, y, θ) as a polygon (a disc as its circumscribed polygon), for
    /// drawings and the Monte-Carlo checks of polygons; [`Self::exact_clearance`] is exact.
    pub fn placed(&self, x: f64, y: f64, theta: f64) -> Vec<Point> {
        let (s, c) = theta.sin_cos();
        let place = |q: &Point| [x + c * q[0] - s * q[1], y + s * q[0] + c * q[1]];
        match self {
            Self::Point => vec![[x, y]],
            Self::Disc { radius } => circumscribed(*radius, Interval::new(0.0, TAU), 0.0)
                .iter()
                .map(|q| [x + q[0], y + q[1]])
                .collect(),
            Self::Polygon { vertices } => vertices.iter().map(place).collect(),
        }
    }

    /// The signed distance from the body at a pose to a region, given the region's signed
    /// distance to a point set: exact for the point and polygon bodies (the placed polygon,
    /// a convex region's distance being attained on the polygon), and the disc's centre
    /// distance less r (exact outside the region).
    pub fn exact_clearance(&self, pose: [f64; 3], distance: impl Fn(&[Point]) -> f64) -> f64 {
        match self {
            Self::Disc { radius } => distance(&[[pose[0], pose[1]]]) - radius,
            _ => distance(&self.placed(pose[0], pose[1], pose[2])),
        }
    }
}

/// max cos(θ) over the interval.
fn max_cos(iv: Interval) -> f64 {
    if iv.width() >= TAU {
        return 1.0;
    }
    // The first multiple of 2π at or above lo; check its neighbours against rounding.
    let k = (iv.lo / TAU).ceil();
    if [k - 1.0, k, k + 1.0].iter().any(|m| iv.contains(m * TAU)) {
        return 1.0;
    }
    iv.lo.cos().max(iv.hi.cos())
}

/// Points whose convex hull contains the arc {r (cos(φ + θ), sin(φ + θ)) : θ ∈ Θ}: the arc
/// cut into pieces of at most [`ARC_PIECE`], each piece's end points and the meeting point
/// of their tangents (r / cos(Δ/2) out, on the bisector). A full turn (Θ ≥ 2π) is the
/// circumscribed regular polygon of [`DISC_COVER_SIDES`] sides.
fn circumscribed(r: f64, headings: Interval, phi: f64) -> Vec<Point> {
    if r == 0.0 {
        return vec![[0.0, 0.0]];
    }
    let at = |angle: f64, radius: f64| [radius * angle.cos(), radius * angle.sin()];
    if headings.width() >= TAU {
        let step = TAU / DISC_COVER_SIDES as f64;
        let out = r / (0.5 * step).cos();
        return (0..DISC_COVER_SIDES)
            .map(|i| at(phi + (i as f64 + 0.5) * step, out))
            .collect();
    }
    let pieces = (headings.width() / ARC_PIECE).ceil().max(1.0) as usize;
    let step = headings.width() / pieces as f64;
    // Rounding in the tangents' meeting point is covered by a relative 1e-12 outward.
    let out = r / (0.5 * step).cos() * (1.0 + 1e-12);
    let mut points = Vec::with_capacity(2 * pieces + 1);
    for i in 0..=pieces {
        let angle = phi + headings.lo + i as f64 * step;
        points.push(at(angle, r * (1.0 + 1e-12)));
        if i < pieces {
            points.push(at(angle + 0.5 * step, out));
        }
    }
    points
}

/// The Minkowski sum of two convex polygons (the hull of the pairwise sums); `b` empty is
/// no sum.
pub fn minkowski_sum(a: &[Point], b: &[Point]) -> Vec<Point> {
    if b.is_empty() {
        return a.to_vec();
    }
    let mut sums = Vec::with_capacity(a.len() * b.len());
    for p in a {
        for q in b {
            sums.push([p[0] + q[0], p[1] + q[1]]);
        }
    }
    convex_hull(&sums)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::geometry::polygon_contains;

    fn rect() -> Footprint {
        Footprint::Polygon {
            vertices: vec![[-0.1, -0.05], [0.3, -0.05], [0.3, 0.05], [-0.1, 0.05]],
        }
    }

    #[test]
    fn support_is_the_largest_projection_over_the_headings() {
        let f = rect();
        let headings = Interval::new(-0.3, 0.7);
        for k in 0..64 {
            let phi = k as f64 * TAU / 64.0;
            let a = [phi.cos(), phi.sin()];
            let s = f.support(a, headings);
            // Dense sampling never exceeds the bound, and comes within 1e-4 of it.
            let mut best = f64::NEG_INFINITY;
            for i in 0..=2000 {
                let theta = headings.lo + headings.width() * i as f64 / 2000.0;
                for q in f.placed(0.0, 0.0, theta) {
                    best = best.max(a[0] * q[0] + a[1] * q[1]);
                }
            }
            assert!(best <= s + 1e-15, "{best} > {s}");
            assert!(s - best < 1e-4, "{s} vs {best}");
        }
        // Heading exactly known: the support of the placed polygon.
        assert!((f.support([1.0, 0.0], Interval::point(0.0)) - 0.3).abs() < 1e-15);
        assert!((f.support([-1.0, 0.0], Interval::point(0.0)) - 0.1).abs() < 1e-15);
        assert_eq!(
            Footprint::Disc { radius: 0.2 }.support([0.6, 0.8], headings),
            0.2
        );
        assert_eq!(Footprint::Point.support([1.0, 0.0], headings), 0.0);
    }

    #[test]
    fn the_cover_contains_every_rotated_body() {
        for (f, headings) in [
            (rect(), Interval::new(-0.3, 0.7)),
            (rect(), Interval::new(2.0, 2.0)),
            (rect(), Interval::new(0.0, 7.0)),
            (Footprint::Disc { radius: 0.1 }, Interval::new(0.0, 0.1)),
        ] {
            let cover = f.cover(headings);
            for i in 0..=500 {
                let theta = headings.lo + headings.width() * i as f64 / 500.0;
                for q in f.placed(0.0, 0.0, theta) {
                    assert!(polygon_contains(&cover, q, 1e-12), "{q:?} at {theta}");
                }
            }
            // Not much more: the cover's reach stays within 0.5 % of the body's.
            let far = cover.iter().map(|q| q[0].hypot(q[1])).fold(0.0, f64::max);
            assert!(far <= f.reach() / (PI / 32.0).cos() * (1.0 + 1e-9));
        }
    }

    #[test]
    fn max_cos_finds_the_peak_inside_and_the_ends_outside() {
        assert_eq!(max_cos(Interval::new(-0.1, 0.2)), 1.0);
        assert_eq!(max_cos(Interval::new(TAU - 0.1, TAU + 0.1)), 1.0);
        assert!((max_cos(Interval::new(0.5, 1.0)) - 0.5f64.cos()).abs() < 1e-16);
        assert!((max_cos(Interval::new(-1.0, -0.5)) - 0.5f64.cos()).abs() < 1e-16);
    }

    #[test]
    fn minkowski_sum_of_boxes_is_the_box_of_summed_half_widths() {
        let a = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let b = [[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]];
        let s = minkowski_sum(&a, &b);
        assert_eq!(s.len(), 4);
        assert!(s.contains(&[1.1, 1.2]) && s.contains(&[-0.1, -0.2]));
        assert_eq!(minkowski_sum(&a, &[]), a.to_vec());
    }
}
