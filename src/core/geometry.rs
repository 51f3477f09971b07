//! Plane geometry on points `[f64; 2]`, one copy for the numerics and the figures: convex
//! hulls, polygon areas, point-in-convex-polygon, distances to segments and polygon
//! boundaries, the intersection of half-planes (the outer polygons of support functions),
//! and the vertex walk of a zonogon (the planar zonotope (5.1), or the projection (5.5) of
//! one onto two coordinates).
//!
//! Polygons are vertex lists without a repeated closing vertex; the convex ones built here
//! are counter-clockwise. Tolerances are the caller's: each function says whether it takes
//! one and in what unit, so that every caller keeps the rule it was written for.

/// A point (or vector) of the plane.
pub type Point = [f64; 2];

/// a × b, the z-component of the 3-D cross product: positive when b is counter-clockwise of a.
pub fn cross(a: Point, b: Point) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

pub fn dot(a: Point, b: Point) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// |a|, without overflow for large coordinates.
pub fn norm(a: Point) -> f64 {
    a[0].hypot(a[1])
}

/// b − a.
pub fn sub(b: Point, a: Point) -> Point {
    [b[0] - a[0], b[1] - a[1]]
}

pub fn is_finite(p: &Point) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

/// The signed area of a simple polygon by the shoelace formula: positive when
/// counter-clockwise, 0 for fewer than 3 vertices.
pub fn signed_area(poly: &[Point]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| cross(poly[i], poly[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

/// The area of a simple polygon in either orientation (|[`signed_area`]|); fewer than 3
/// vertices give 0.
pub fn polygon_area(poly: &[Point]) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    signed_area(poly).abs()
}

/// The convex hull of `points` by Andrew's monotone chain: counter-clockwise from the
/// lowest-x (then lowest-y) point, without collinear points. Non-finite points are ignored;
/// fewer than 3 distinct points come back sorted and deduplicated; collinear points give
/// the two extremes.
pub fn convex_hull(points: &[Point]) -> Vec<Point> {
    convex_hull_with_tolerance(points, 0.0)
}

/// [`convex_hull`], with a turn o → a → b counted as a left turn only when
/// (a − o) × (b − o) > `rel_tol` |a − o| |b − o|: points within that relative distance of a
/// hull edge are dropped as collinear (rounding-level slivers for a figure; 0 is exact).
pub fn convex_hull_with_tolerance(points: &[Point], rel_tol: f64) -> Vec<Point> {
    let mut pts: Vec<Point> = points.iter().copied().filter(is_finite).collect();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    // The turn o → a → b, counted as left only beyond the tolerance.
    let turn = |o: Point, a: Point, b: Point| {
        let (u, v) = (sub(a, o), sub(b, o));
        // rel_tol = 0 skips the product, so that huge but finite norms (0 · ∞) cannot make
        // the exact test NaN.
        if rel_tol > 0.0 {
            cross(u, v) - rel_tol * norm(u) * norm(v)
        } else {
            cross(u, v)
        }
    };
    let mut hull: Vec<Point> = Vec::with_capacity(2 * pts.len());
    // The lower chain left to right, then the upper one back; each chain's last point is
    // the other's first, so it is dropped once per chain.
    for pass in 0..2 {
        let start = hull.len();
        let mut add = |p: Point| {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        };
        if pass == 0 {
            pts.iter().for_each(|&p| add(p));
        } else {
            pts.iter().rev().for_each(|&p| add(p));
        }
        hull.pop();
    }
    if hull.len() < 3 {
        // All points collinear (within the tolerance): the two extremes.
        return vec![pts[0], pts[pts.len() - 1]];
    }
    hull
}

/// The distance from p to the segment ab (a point when a = b).
pub fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let (ab, ap) = (sub(b, a), sub(p, a));
    let len2 = dot(ab, ab);
    let t = if len2 > 0.0 {
        (dot(ap, ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (ap[0] - t * ab[0]).hypot(ap[1] - t * ab[1])
}

/// Whether p lies in the convex counter-clockwise polygon `poly` or within `tol` of it
/// (absolute, in the coordinates' unit): p is at most `tol` to the right of every edge line.
/// A point or a segment (fewer than 3 vertices) contains what is within `tol` of it; an
/// empty polygon nothing. Zero-length edges are skipped.
pub fn polygon_contains(poly: &[Point], p: Point, tol: f64) -> bool {
    let n = poly.len();
    match poly {
        [] => false,
        [a] => norm(sub(p, *a)) <= tol,
        [a, b] => segment_distance(p, *a, *b) <= tol,
        _ => (0..n).all(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let e = sub(b, a);
            let len = norm(e);
            // e × (p − a) / |e| is the signed distance of p to the left of a → b.
            len == 0.0 || cross(e, sub(p, a)) >= -tol * len
        }),
    }
}

/// The least distance from p to the edges of `poly` (the closed polyline through its
/// vertices); for one vertex the distance to it, for an empty polygon +∞. Inside a polygon
/// this is the distance to its boundary, not 0.
pub fn boundary_distance(poly: &[Point], p: Point) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| segment_distance(p, poly[i], poly[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// ∩_i {z : d_i·z ≤ h_i} for unit normals d_i at K uniform angles, by Sutherland–Hodgman
/// clipping of a square that contains the intersection; counter-clockwise, with vertices
/// closer than 1e-12 of the polygon's size merged (far below the support inflation).
pub fn intersect_half_planes(half_planes: &[(Point, f64)], k: usize) -> Vec<Point> {
    let h_max = half_planes.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    // Every point of the intersection satisfies |z| cos(π/K) ≤ max_i h_i (take the d_i nearest
    // to z's direction); the square of half-side 2 |h|_max / cos(π/K) + 1 contains that disc.
    let r = 2.0 * h_max / (std::f64::consts::PI / k as f64).cos() + 1.0;
    let mut polygon = vec![[-r, -r], [r, -r], [r, r], [-r, r]];
    let mut next = Vec::with_capacity(k + 4);
    for &(d, h) in half_planes {
        next.clear();
        for i in 0..polygon.len() {
            let p = polygon[i];
            let q = polygon[(i + 1) % polygon.len()];
            let vp = d[0] * p[0] + d[1] * p[1] - h;
            let vq = d[0] * q[0] + d[1] * q[1] - h;
            if vp <= 0.0 {
                next.push(p);
            }
            if (vp < 0.0 && vq > 0.0) || (vp > 0.0 && vq < 0.0) {
                let s = vp / (vp - vq);
                next.push([p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])]);
            }
        }
        std::mem::swap(&mut polygon, &mut next);
    }
    let size = polygon
        .iter()
        .map(|p| p[0].abs().max(p[1].abs()))
        .fold(0.0, f64::max);
    let merge = 1e-12 * (1.0 + size);
    let mut out: Vec<Point> = Vec::with_capacity(polygon.len());
    for p in polygon {
        if out
            .last()
            .is_none_or(|l| (l[0] - p[0]).abs().max((l[1] - p[1]).abs()) > merge)
        {
            out.push(p);
        }
    }
    while out.len() > 1 {
        let (f, l) = (out[0], out[out.len() - 1]);
        if (f[0] - l[0]).abs().max((f[1] - l[1]).abs()) > merge {
            break;
        }
        out.pop();
    }
    out
}

/// Turns every generator into the upper half-plane (g and −g span the same segment
/// [−g, g]) and sorts them by angle in [0, π): the edge order of a zonogon's lower chain.
pub fn sort_generators(generators: &mut [Point]) {
    for g in generators.iter_mut() {
        if g[1] < 0.0 || (g[1] == 0.0 && g[0] < 0.0) {
            *g = [-g[0], -g[1]];
        }
    }
    generators.sort_by(|a, b| a[1].atan2(a[0]).total_cmp(&b[1].atan2(b[0])));
}

/// The boundary walk of the zonogon c ⊕ Σ_i [−g_i, g_i] for generators prepared by
/// [`sort_generators`]: from c − Σ g_i add 2 g_i in order (the lower chain), then subtract
/// them in the same order (the upper chain), counter-clockwise. Returns the 2m + 1 points of
/// the closed walk, the last equal to the first up to rounding, so a caller keeps the start
/// or the computed end as it needs. Parallel generators give collinear points (merge them
/// first where that matters); no generators give [c].
pub fn zonogon_walk(center: Point, sorted: &[Point]) -> Vec<Point> {
    let sum = sorted
        .iter()
        .fold([0.0, 0.0], |s, g| [s[0] + g[0], s[1] + g[1]]);
    let mut vertex = sub(center, sum);
    let mut out = Vec::with_capacity(2 * sorted.len() + 1);
    out.push(vertex);
    for sign in [2.0, -2.0] {
        for g in sorted {
            vertex = [vertex[0] + sign * g[0], vertex[1] + sign * g[1]];
            out.push(vertex);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    const SQUARE: [Point; 4] = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];

    #[test]
    fn areas_of_squares_and_triangles() {
        assert_eq!(signed_area(&SQUARE), 4.0);
        assert_eq!(polygon_area(&SQUARE), 4.0);
        let clockwise: Vec<Point> = SQUARE.iter().rev().copied().collect();
        assert_eq!(signed_area(&clockwise), -4.0);
        assert_eq!(polygon_area(&clockwise), 4.0);
        let triangle = [[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]];
        assert_eq!(signed_area(&triangle), 6.0);
        assert_eq!(polygon_area(&triangle), 6.0);
        // Translation changes nothing (exactly, for these dyadic coordinates).
        let moved: Vec<Point> = triangle.iter().map(|p| [p[0] + 8.0, p[1] - 4.0]).collect();
        assert_eq!(polygon_area(&moved), 6.0);
    }

    #[test]
    fn degenerate_polygons_have_no_area() {
        assert_eq!(polygon_area(&[]), 0.0);
        assert_eq!(polygon_area(&[[1.0, 2.0]]), 0.0);
        assert_eq!(polygon_area(&SQUARE[..2]), 0.0);
        assert_eq!(signed_area(&[]), 0.0);
        assert_eq!(signed_area(&[[1.0, 2.0]]), 0.0);
        assert_eq!(signed_area(&SQUARE[..2]), 0.0);
        assert_eq!(polygon_area(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), 0.0);
    }

    #[test]
    fn hull_of_a_square_with_inner_collinear_and_repeated_points() {
        let pts = [
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
            [1.0, 1.0],
            [0.0, 0.5],
        ];
        let expected = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(convex_hull(&pts), expected);
        assert_eq!(convex_hull_with_tolerance(&pts, 1e-12), expected);
        // The same set in another order gives the same list (deterministic start and
        // orientation).
        let mut shuffled = pts;
        shuffled.reverse();
        assert_eq!(convex_hull(&shuffled), expected);
        assert_eq!(polygon_area(&convex_hull(&pts)), 1.0);
        assert_eq!(signed_area(&convex_hull(&pts)), 1.0);
    }

    #[test]
    fn hull_of_a_triangle_drops_the_inner_point() {
        let hull = convex_hull(&[[0.0, 0.0], [4.0, 0.0], [0.0, 3.0], [1.0, 1.0]]);
        assert_eq!(hull, vec![[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]]);
        assert_eq!(signed_area(&hull), 6.0);
    }

    #[test]
    fn hull_of_degenerate_sets() {
        assert!(convex_hull(&[]).is_empty());
        assert_eq!(convex_hull(&[[1.0, 2.0]]), vec![[1.0, 2.0]]);
        assert_eq!(convex_hull(&[[1.0, 1.0], [1.0, 1.0]]), vec![[1.0, 1.0]]);
        assert_eq!(
            convex_hull(&[[2.0, 0.0], [1.0, 1.0]]),
            vec![[1.0, 1.0], [2.0, 0.0]]
        );
        // Collinear: the two extremes, for either test.
        let line = [[1.0, 1.0], [0.0, 0.0], [2.0, 2.0], [3.0, 3.0], [0.0, 0.0]];
        assert_eq!(convex_hull(&line), vec![[0.0, 0.0], [3.0, 3.0]]);
        assert_eq!(
            convex_hull_with_tolerance(&line, 1e-12),
            vec![[0.0, 0.0], [3.0, 3.0]]
        );
        let vertical = [[0.0, 2.0], [0.0, -1.0], [0.0, 0.5]];
        assert_eq!(convex_hull(&vertical), vec![[0.0, -1.0], [0.0, 2.0]]);
    }

    #[test]
    fn hull_ignores_non_finite_points() {
        let pts = [
            [0.0, 0.0],
            [f64::NAN, 1.0],
            [1.0, 0.0],
            [0.0, f64::INFINITY],
        ];
        assert_eq!(convex_hull(&pts), vec![[0.0, 0.0], [1.0, 0.0]]);
    }

    #[test]
    fn the_tolerance_drops_near_collinear_points_only() {
        // (1, −1e-14) is below the segment (0, 0)–(2, 0) by 1e-14, lengths are about 1.
        let pts = [[0.0, 0.0], [1.0, -1e-14], [2.0, 0.0], [1.0, 1.0]];
        assert_eq!(convex_hull(&pts).len(), 4);
        assert_eq!(
            convex_hull_with_tolerance(&pts, 1e-12),
            vec![[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]]
        );
        assert_eq!(convex_hull_with_tolerance(&pts, 1e-15).len(), 4);
    }

    /// The hull is strictly convex, counter-clockwise, holds every point, and its vertices
    /// are exactly the extreme points by brute force: the distinct points that lie in no
    /// triangle and on no segment of the others.
    #[test]
    fn random_hulls_match_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for round in 0..500 {
            let n = rng.random_range(1..30);
            let grid = round % 2 == 0;
            let pts: Vec<Point> = (0..n)
                .map(|_| {
                    if grid {
                        // Small integer grid: many duplicates and collinear triples, exact
                        // arithmetic.
                        [rng.random_range(0..5) as f64, rng.random_range(0..5) as f64]
                    } else {
                        [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]
                    }
                })
                .collect();
            let hull = convex_hull(&pts);
            for v in &hull {
                assert!(pts.contains(v), "{v:?} is not an input point");
            }
            let m = hull.len();
            if m >= 3 {
                for i in 0..m {
                    let (a, b, c) = (hull[i], hull[(i + 1) % m], hull[(i + 2) % m]);
                    assert!(cross(sub(b, a), sub(c, b)) > 0.0, "not strictly convex");
                }
                for p in &pts {
                    assert!(polygon_contains(&hull, *p, 1e-12), "{p:?} outside {hull:?}");
                }
                // Brute-force hull vertices: points not in the convex hull of the others
                // (not inside or on any triangle of the others), among the distinct points.
                let mut distinct = pts.clone();
                distinct.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
                distinct.dedup();
                let extreme: Vec<Point> = distinct
                    .iter()
                    .copied()
                    .filter(|&p| {
                        let others: Vec<Point> =
                            distinct.iter().copied().filter(|&q| q != p).collect();
                        !in_some_triangle_or_segment(&others, p)
                    })
                    .collect();
                let mut sorted_hull = hull.clone();
                sorted_hull.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
                assert_eq!(sorted_hull, extreme, "{pts:?}");
            } else {
                let mut distinct = pts.clone();
                distinct.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
                distinct.dedup();
                // At most two hull points: all points lie on the segment between them.
                for p in &distinct {
                    assert!(polygon_contains(&hull, *p, 1e-12));
                }
            }
            assert!(polygon_area(&hull) >= 0.0);
            assert!(signed_area(&hull) >= 0.0, "counter-clockwise");
        }
    }

    fn in_some_triangle_or_segment(others: &[Point], p: Point) -> bool {
        let on_segment = |a: Point, b: Point| {
            cross(sub(b, a), sub(p, a)) == 0.0
                && dot(sub(p, a), sub(b, a)) >= 0.0
                && dot(sub(p, b), sub(a, b)) >= 0.0
        };
        for (i, &a) in others.iter().enumerate() {
            for (j, &b) in others.iter().enumerate().skip(i + 1) {
                if on_segment(a, b) {
                    return true;
                }
                for &c in &others[j + 1..] {
                    if cross(sub(b, a), sub(c, a)) == 0.0 {
                        // A degenerate triangle is its segments, tested above.
                        continue;
                    }
                    let (d1, d2, d3) = (
                        cross(sub(b, a), sub(p, a)),
                        cross(sub(c, b), sub(p, b)),
                        cross(sub(a, c), sub(p, c)),
                    );
                    let neg = d1 < 0.0 || d2 < 0.0 || d3 < 0.0;
                    let pos = d1 > 0.0 || d2 > 0.0 || d3 > 0.0;
                    if !(neg && pos) {
                        return true;
                    }
                }
            }
        }
        false
    }

    #[test]
    fn segment_distances() {
        let (a, b) = ([0.0, 0.0], [4.0, 0.0]);
        assert_eq!(segment_distance([2.0, 3.0], a, b), 3.0);
        assert_eq!(segment_distance([2.0, -3.0], a, b), 3.0);
        // Beyond the ends: the distance to the nearer end.
        assert_eq!(segment_distance([7.0, 4.0], a, b), 5.0);
        assert_eq!(segment_distance([-3.0, -4.0], a, b), 5.0);
        assert_eq!(segment_distance([1.0, 0.0], a, b), 0.0);
        // A degenerate segment is a point.
        assert_eq!(segment_distance([3.0, 4.0], a, a), 5.0);
        // Either direction.
        assert_eq!(segment_distance([2.0, 3.0], b, a), 3.0);
    }

    #[test]
    fn containment_with_tolerance() {
        assert!(polygon_contains(&SQUARE, [1.0, 1.0], 0.0));
        assert!(polygon_contains(&SQUARE, [2.0, 1.0], 0.0), "boundary");
        assert!(polygon_contains(&SQUARE, [0.0, 0.0], 0.0), "vertex");
        assert!(!polygon_contains(&SQUARE, [2.1, 1.0], 0.0));
        assert!(polygon_contains(&SQUARE, [2.1, 1.0], 0.1 + 1e-15));
        assert!(!polygon_contains(&SQUARE, [2.1, 1.0], 0.099));
        // A corner region: the test is per edge line, so the tolerance band is square there.
        assert!(polygon_contains(&SQUARE, [2.1, 2.1], 0.1 + 1e-15));
        // A repeated vertex (zero-length edge) changes nothing.
        let repeated = [[0.0, 0.0], [2.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        assert!(polygon_contains(&repeated, [1.0, 1.0], 0.0));
        assert!(!polygon_contains(&repeated, [3.0, 1.0], 0.0));
        // Clockwise input is not a counter-clockwise polygon: its interior is "outside".
        let clockwise: Vec<Point> = SQUARE.iter().rev().copied().collect();
        assert!(!polygon_contains(&clockwise, [1.0, 1.0], 0.0));
    }

    #[test]
    fn containment_in_points_and_segments() {
        assert!(!polygon_contains(&[], [0.0, 0.0], 1.0));
        assert!(polygon_contains(&[[1.0, 1.0]], [1.0, 1.0], 0.0));
        assert!(polygon_contains(&[[1.0, 1.0]], [1.3, 1.4], 0.5));
        assert!(!polygon_contains(&[[1.0, 1.0]], [1.3, 1.4], 0.49));
        let seg = [[0.0, 0.0], [4.0, 0.0]];
        assert!(polygon_contains(&seg, [2.0, 0.0], 0.0));
        assert!(polygon_contains(&seg, [2.0, 0.5], 0.5));
        assert!(!polygon_contains(&seg, [2.0, 0.5], 0.4));
        assert!(!polygon_contains(&seg, [4.5, 0.0], 0.4));
    }

    #[test]
    fn boundary_distances() {
        assert_eq!(boundary_distance(&SQUARE, [5.0, 6.0]), 5.0);
        assert_eq!(boundary_distance(&SQUARE, [1.0, 5.0]), 3.0);
        assert_eq!(boundary_distance(&SQUARE, [1.0, 1.5]), 0.5, "inside");
        assert_eq!(boundary_distance(&SQUARE, [2.0, 1.0]), 0.0);
        assert_eq!(boundary_distance(&[[1.0, 1.0]], [4.0, 5.0]), 5.0);
        assert_eq!(
            boundary_distance(&[[0.0, 0.0], [4.0, 0.0]], [2.0, -3.0]),
            3.0
        );
        assert_eq!(boundary_distance(&[], [0.0, 0.0]), f64::INFINITY);
    }

    #[test]
    fn random_boundary_distances_match_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..200 {
            let pts: Vec<Point> = (0..8)
                .map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)])
                .collect();
            let hull = convex_hull(&pts);
            for _ in 0..10 {
                let p = [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)];
                // Brute force: the nearest of many points along every edge.
                let mut brute = f64::INFINITY;
                for i in 0..hull.len() {
                    let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
                    for k in 0..=1000 {
                        let t = k as f64 / 1000.0;
                        let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                        brute = brute.min(norm(sub(p, q)));
                    }
                }
                let d = boundary_distance(&hull, p);
                assert!(d <= brute + 1e-15 && brute - d <= 2e-3, "{d} vs {brute}");
                // Inside iff to the left of every edge.
                let inside = polygon_contains(&hull, p, 0.0);
                let left_of_all = (0..hull.len()).all(|i| {
                    let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
                    cross(sub(b, a), sub(p, a)) >= 0.0
                });
                assert_eq!(inside, left_of_all);
            }
        }
    }

    #[test]
    fn zonogon_of_a_box_and_a_diamond() {
        let mut gens = [[0.0, -0.5], [1.0, 0.0]];
        sort_generators(&mut gens);
        assert_eq!(gens, [[1.0, 0.0], [0.0, 0.5]]);
        let walk = zonogon_walk([1.0, 1.0], &gens);
        assert_eq!(
            walk,
            vec![[0.0, 0.5], [2.0, 0.5], [2.0, 1.5], [0.0, 1.5], [0.0, 0.5]]
        );
        assert_eq!(signed_area(&walk[..4]), 2.0);
        let mut gens = [[-0.5, -0.5], [-0.5, 0.5]];
        sort_generators(&mut gens);
        assert_eq!(gens, [[0.5, 0.5], [-0.5, 0.5]]);
        let walk = zonogon_walk([0.0, 0.0], &gens);
        assert_eq!(
            walk[..4],
            [[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]
        );
        assert_eq!(zonogon_walk([3.0, 4.0], &[]), vec![[3.0, 4.0]]);
    }

    #[test]
    fn random_zonogons_are_the_hulls_of_their_sign_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let m = rng.random_range(1..6);
            let c = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let mut gens: Vec<Point> = (0..m)
                .map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)])
                .collect();
            let signs: Vec<Point> = (0..1u32 << m)
                .map(|mask| {
                    gens.iter().enumerate().fold(c, |s, (i, g)| {
                        let t = if mask >> i & 1 == 1 { 1.0 } else { -1.0 };
                        [s[0] + t * g[0], s[1] + t * g[1]]
                    })
                })
                .collect();
            sort_generators(&mut gens);
            let walk = zonogon_walk(c, &gens);
            assert_eq!(walk.len(), 2 * m + 1);
            let (first, last) = (walk[0], walk[2 * m]);
            assert!(norm(sub(first, last)) < 1e-14);
            let hull = convex_hull(&signs);
            assert_eq!(
                hull.len(),
                2 * m,
                "random generators are pairwise non-parallel"
            );
            assert!((signed_area(&walk[..2 * m]) - signed_area(&hull)).abs() < 1e-12);
            for v in &walk[..2 * m] {
                assert!(hull.iter().any(|h| norm(sub(*h, *v)) < 1e-12));
            }
        }
    }
}
