//! Plane geometry for the figures: the exact projection of a zonotope onto two coordinates,
//! convex hulls, point-in-polygon and bounding boxes. The geometry itself is
//! [`crate::core::geometry`]'s; this module adds the figures' error type and tolerances.

use crate::core::geometry::{self, cross, is_finite, norm, sort_generators, zonogon_walk};
use crate::core::zonotope::Zonotope;

use super::PlotError;

/// A point of the plane (data coordinates).
pub type Point = geometry::Point;

/// The exact projection of `z` onto coordinates `axes` as a convex polygon, counter-clockwise.
///
/// The projection is the planar zonotope (P G, P c) (eq. (5.5) with R = P, the rows `axes`).
/// Its boundary is a sum of edges: with every generator turned into the upper half-plane and
/// sorted by angle, the lower chain from c − Σg adds 2g in that order and the upper chain
/// subtracts them again, giving the 2m vertices of a zonogon ([`zonogon_walk`]). Parallel
/// generators are merged and zero ones dropped, so a point gives one vertex and a segment two.
///
/// # Errors
/// `Dimension` if an axis is not a coordinate of `z`; `NonFinite` if its data are not finite.
pub fn zonotope_polygon(z: &Zonotope, axes: [usize; 2]) -> Result<Vec<Point>, PlotError> {
    let dim = z.dim();
    if axes.iter().any(|&a| a >= dim) {
        return Err(PlotError::Dimension { axes, dim });
    }
    let c = [z.center()[axes[0]], z.center()[axes[1]]];
    let g = z.generators();
    let mut gens: Vec<Point> = (0..g.ncols())
        .map(|m| [g[(axes[0], m)], g[(axes[1], m)]])
        .collect();
    if !is_finite(&c) || !gens.iter().all(is_finite) {
        return Err(PlotError::NonFinite("a zonotope"));
    }
    let scale = gens.iter().map(|v| norm(*v)).fold(0.0, f64::max);
    // Relative to the largest generator: rounding-level ones would add sliver edges.
    gens.retain(|v| norm(*v) > scale * 1e-12 && norm(*v) > 0.0);
    sort_generators(&mut gens);
    let mut merged: Vec<Point> = Vec::with_capacity(gens.len());
    for v in gens {
        match merged.last_mut() {
            Some(last) if cross(*last, v).abs() <= 1e-12 * norm(*last) * norm(v) => {
                *last = [last[0] + v[0], last[1] + v[1]];
            }
            _ => merged.push(v),
        }
    }
    if merged.is_empty() {
        return Ok(vec![c]);
    }
    // The walk's computed end closes the polygon; its start c − Σg is the same vertex. One
    // generator left (a segment) gives its two end points.
    let mut out = zonogon_walk(c, &merged);
    out.remove(0);
    Ok(out)
}

/// The convex hull of `points`, counter-clockwise without collinear vertices
/// ([`geometry::convex_hull_with_tolerance`], points within 1e-12 relative of an edge
/// dropped as rounding). Fewer than three distinct points come back as they are
/// (deduplicated); no points give an empty hull.
///
/// # Errors
/// `NonFinite` if a point is not finite.
pub fn convex_hull(points: &[Point]) -> Result<Vec<Point>, PlotError> {
    if !points.iter().all(is_finite) {
        return Err(PlotError::NonFinite("a point"));
    }
    Ok(geometry::convex_hull_with_tolerance(points, 1e-12))
}

/// Whether `p` lies in the convex counter-clockwise polygon `poly` (boundary included, with a
/// tolerance of 1e-12 of the polygon's size, at least 1e-12). Points and segments contain
/// only what lies within that tolerance of them.
pub fn polygon_contains(poly: &[Point], p: Point) -> bool {
    let scale = poly
        .iter()
        .flat_map(|v| [v[0].abs(), v[1].abs()])
        .fold(p[0].abs().max(p[1].abs()), f64::max)
        .max(1.0);
    geometry::polygon_contains(poly, p, 1e-12 * scale)
}

/// An axis-aligned box, grown point by point; empty until the first point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: Point,
    pub max: Point,
}

impl Default for Bounds {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Bounds {
    pub const EMPTY: Self = Self {
        min: [f64::INFINITY, f64::INFINITY],
        max: [f64::NEG_INFINITY, f64::NEG_INFINITY],
    };

    pub fn is_empty(&self) -> bool {
        !(self.min[0] <= self.max[0] && self.min[1] <= self.max[1])
    }

    /// Grows the box to hold `p` (non-finite points are ignored; callers check them).
    pub fn include(&mut self, p: Point) {
        if is_finite(&p) {
            for i in 0..2 {
                self.min[i] = self.min[i].min(p[i]);
                self.max[i] = self.max[i].max(p[i]);
            }
        }
    }

    pub fn include_all<'a>(&mut self, points: impl IntoIterator<Item = &'a Point>) {
        for p in points {
            self.include(*p);
        }
    }

    /// The box of `points`.
    pub fn of<'a>(points: impl IntoIterator<Item = &'a Point>) -> Self {
        let mut b = Self::EMPTY;
        b.include_all(points);
        b
    }

    /// Whether the two boxes share a point.
    pub fn intersects(&self, other: &Self) -> bool {
        !self.is_empty()
            && !other.is_empty()
            && (0..2).all(|i| self.min[i] <= other.max[i] && other.min[i] <= self.max[i])
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;
    use crate::core::geometry::signed_area as polygon_area;

    fn zono(c: [f64; 3], cols: &[[f64; 3]]) -> Zonotope {
        let g = DMatrix::from_fn(3, cols.len(), |i, j| cols[j][i]);
        Zonotope::new(DVector::from_column_slice(&c), g).expect("3 rows")
    }

    /// Every point c + G ξ with ξ ∈ {−1, 1}^m (the candidates for vertices).
    fn sign_points(z: &Zonotope) -> Vec<Point> {
        let m = z.num_generators();
        (0..1u32 << m)
            .map(|mask| {
                let xi = DVector::from_fn(m, |i, _| if mask >> i & 1 == 1 { 1.0 } else { -1.0 });
                let p = z.point_at(&xi);
                [p[0], p[1]]
            })
            .collect()
    }

    #[test]
    fn a_box_projects_to_its_four_corners() {
        let z = zono(
            [1.0, 2.0, 0.3],
            &[[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.5]],
        );
        let poly = zonotope_polygon(&z, [0, 1]).unwrap();
        assert_eq!(poly.len(), 4);
        for corner in [[0.9, 1.8], [1.1, 1.8], [1.1, 2.2], [0.9, 2.2]] {
            assert!(
                poly.iter()
                    .any(|v| (v[0] - corner[0]).abs() < 1e-15 && (v[1] - corner[1]).abs() < 1e-15),
                "{corner:?} not in {poly:?}"
            );
        }
        assert!((polygon_area(&poly) - 0.2 * 0.4).abs() < 1e-15);
    }

    #[test]
    fn projection_matches_the_hull_of_all_sign_points() {
        // Generators chosen with mixed signs, a θ part, and one parallel pair.
        let z = zono(
            [0.5, -1.0, 1.2],
            &[
                [0.3, 0.1, 0.2],
                [-0.1, 0.25, 0.0],
                [0.05, -0.2, 0.7],
                [0.6, 0.2, 0.1],
                [-0.2, -0.4, 0.0],
            ],
        );
        let poly = zonotope_polygon(&z, [0, 1]).unwrap();
        let hull = convex_hull(&sign_points(&z)).unwrap();
        assert_eq!(poly.len(), hull.len(), "{poly:?} vs {hull:?}");
        for v in &poly {
            assert!(
                hull.iter()
                    .any(|h| (h[0] - v[0]).abs() < 1e-12 && (h[1] - v[1]).abs() < 1e-12),
                "vertex {v:?} is not a hull vertex"
            );
        }
        // Area of a zonogon: 4 Σ_{i<j} |det(g_i, g_j)|.
        let g = z.generators();
        let mut area = 0.0;
        for i in 0..g.ncols() {
            for j in i + 1..g.ncols() {
                area += (g[(0, i)] * g[(1, j)] - g[(1, i)] * g[(0, j)]).abs();
            }
        }
        assert!(polygon_area(&poly) > 0.0, "counter-clockwise");
        assert!((polygon_area(&poly) - 4.0 * area).abs() < 1e-12);
        for p in sign_points(&z) {
            assert!(polygon_contains(&poly, p), "{p:?} outside");
        }
        assert!(!polygon_contains(&poly, [10.0, 10.0]));
    }

    #[test]
    fn projection_onto_other_axes() {
        let z = zono([1.0, 2.0, 3.0], &[[0.1, 0.0, 0.3], [0.0, 0.2, 0.0]]);
        let poly = zonotope_polygon(&z, [0, 2]).unwrap();
        // Only the first generator reaches (x, θ): a segment from c − g to c + g.
        assert_eq!(poly.len(), 2);
        assert!(polygon_contains(&poly, [1.1, 3.3]));
        assert!(polygon_contains(&poly, [0.9, 2.7]));
        assert!(polygon_contains(&poly, [1.0, 3.0]));
        assert!(!polygon_contains(&poly, [1.0, 3.1]));
    }

    #[test]
    fn degenerate_sets_give_points_and_segments() {
        let point = Zonotope::point(DVector::from_column_slice(&[0.5, 0.25, 0.0]));
        assert_eq!(zonotope_polygon(&point, [0, 1]).unwrap(), vec![[0.5, 0.25]]);
        let theta_only = zono([0.5, 0.25, 0.0], &[[0.0, 0.0, 1.0]]);
        assert_eq!(
            zonotope_polygon(&theta_only, [0, 1]).unwrap(),
            vec![[0.5, 0.25]]
        );
        let parallel = zono([0.0, 0.0, 0.0], &[[1.0, 1.0, 0.0], [-2.0, -2.0, 0.0]]);
        let seg = zonotope_polygon(&parallel, [0, 1]).unwrap();
        assert_eq!(seg.len(), 2);
        let b = Bounds::of(&seg);
        assert_eq!((b.min, b.max), ([-3.0, -3.0], [3.0, 3.0]));
    }

    #[test]
    fn bad_input_is_an_error() {
        let z = zono([0.0, f64::NAN, 0.0], &[[1.0, 0.0, 0.0]]);
        assert!(matches!(
            zonotope_polygon(&z, [0, 1]),
            Err(PlotError::NonFinite(_))
        ));
        let z = zono([0.0, 0.0, 0.0], &[[1.0, f64::INFINITY, 0.0]]);
        assert!(matches!(
            zonotope_polygon(&z, [0, 1]),
            Err(PlotError::NonFinite(_))
        ));
        let z = zono([0.0, 0.0, 0.0], &[[1.0, 0.0, 0.0]]);
        assert!(matches!(
            zonotope_polygon(&z, [0, 3]),
            Err(PlotError::Dimension { .. })
        ));
        assert!(convex_hull(&[[0.0, f64::NAN]]).is_err());
    }

    /// What this wrapper adds to `core::geometry::convex_hull_with_tolerance` (tested there):
    /// the error for a non-finite point, an empty hull for no points, and the 1e-12
    /// tolerance that drops a rounding-level bulge.
    #[test]
    fn hull_errors_empty_input_and_tolerance() {
        assert!(matches!(
            convex_hull(&[[0.0, 0.0], [f64::INFINITY, 1.0]]),
            Err(PlotError::NonFinite(_))
        ));
        assert!(convex_hull(&[]).unwrap().is_empty());
        let bulge = [[0.0, 0.0], [1.0, -1e-14], [2.0, 0.0], [1.0, 1.0]];
        assert_eq!(
            convex_hull(&bulge).unwrap(),
            vec![[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]]
        );
        assert_eq!(polygon_area(&convex_hull(&bulge).unwrap()), 1.0);
    }

    #[test]
    fn bounds_grow_and_intersect() {
        let a = Bounds::of(&[[0.0, 0.0], [1.0, 2.0]]);
        let b = Bounds::of(&[[1.0, 2.0], [3.0, 3.0]]);
        let c = Bounds::of(&[[1.5, -1.0]]);
        assert!(a.intersects(&b));
        assert!(!a.intersects(&c));
        assert!(Bounds::EMPTY.is_empty());
        assert!(!Bounds::EMPTY.intersects(&a));
    }
}
