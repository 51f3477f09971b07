//! An exact 2-D collision check written apart from the planner and from `core::world`: the
//! position polygon of a zonotope from its own generators, and the separating-axis test
//! against convex polygons, discs and half-planes. A safety claim checked with it does not
//! rest on the half-planes the planner chose, nor on the code that measures its metrics.

use zonoplan::core::config::Walls;
use zonoplan::core::world::{Obstacle, Shape};
use zonoplan::core::zonotope::Zonotope;

use super::sample::segment_distance;

type P = [f64; 2];

/// The vertices of the (x, y) projection of `z`, counter-clockwise: from the lowest point,
/// the generators turned upward and sorted by angle, each walked twice.
pub fn position_polygon(z: &Zonotope) -> Vec<P> {
    let c = z.center();
    let mut gens: Vec<P> = z
        .generators()
        .column_iter()
        .map(|g| {
            if g[1] < 0.0 || (g[1] == 0.0 && g[0] < 0.0) {
                [-g[0], -g[1]]
            } else {
                [g[0], g[1]]
            }
        })
        .filter(|g| g[0] != 0.0 || g[1] != 0.0)
        .collect();
    gens.sort_by(|a, b| a[1].atan2(a[0]).total_cmp(&b[1].atan2(b[0])));
    let mut v = [c[0], c[1]];
    for g in &gens {
        v = [v[0] - g[0], v[1] - g[1]];
    }
    let mut out = vec![v];
    for sign in [2.0, -2.0] {
        for g in &gens {
            v = [v[0] + sign * g[0], v[1] + sign * g[1]];
            out.push(v);
        }
    }
    out.pop();
    out
}

fn normals(poly: &[P]) -> Vec<P> {
    let n = poly.len();
    (0..n)
        .filter_map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let len = e[0].hypot(e[1]);
            (len > 1e-15).then(|| [e[1] / len, -e[0] / len])
        })
        .collect()
}

fn range(poly: &[P], d: P) -> (f64, f64) {
    poly.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let s = d[0] * p[0] + d[1] * p[1];
            (lo.min(s), hi.max(s))
        })
}

/// Whether p lies in the convex polygon (closed).
fn inside(poly: &[P], p: P) -> bool {
    let n = poly.len();
    n >= 3
        && (0..n).all(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0.0
        })
}

/// Whether the set's position polygon and the obstacle at time t share a point.
pub fn touches(set: &[P], obstacle: &Obstacle, t: f64) -> bool {
    match obstacle.at(t) {
        Shape::HalfPlane { normal, offset } => range(set, normal).1 >= offset,
        Shape::Polygon { vertices } => {
            normals(set).into_iter().chain(normals(&vertices)).all(|d| {
                let (a, b) = (range(set, d), range(&vertices, d));
                a.1 >= b.0 && b.1 >= a.0
            })
        }
        Shape::Disc { center, radius } => {
            if inside(set, center) {
                return true;
            }
            let n = set.len();
            let d = (0..n)
                .map(|i| segment_distance(center, set[i], set[(i + 1) % n]))
                .fold(f64::INFINITY, f64::min);
            d <= radius
        }
    }
}

/// Whether p is inside an obstacle or across a wall at time t (the independent check).
pub fn point_violates(p: P, walls: &Walls, obstacles: &[Obstacle], t: f64) -> bool {
    walls.x_max.is_some_and(|q| p[0] > q)
        || walls.x_min.is_some_and(|o| p[0] < o)
        || walls.y_max.is_some_and(|q| p[1] > q)
        || walls.y_min.is_some_and(|o| p[1] < o)
        || obstacles.iter().any(|o| point_in(p, o, t))
}

/// Whether the point p is in the obstacle at time t.
pub fn point_in(p: P, obstacle: &Obstacle, t: f64) -> bool {
    touches(&[p], obstacle, t)
}
