//! The world beyond walls: half-planes at any angle, convex polygons and discs, the last two
//! optionally moving at constant velocity (docs/api.md, "Obstacles, time and paths").
//!
//! Two jobs, kept apart on purpose:
//! - [`Obstacle::separator`] picks, for one predicted step, a half-plane that has the
//!   obstacle on its far side. The MPC constrains the predicted set to it exactly as it does
//!   a wall (support function plus the tightening of (5.71)). Free space around a polygon or
//!   a disc is not convex; a half-plane inside it is, and whatever half-plane is chosen, a set
//!   that satisfies it does not touch the obstacle. That is the whole soundness argument: the
//!   choice only decides how good the plan is, never whether it is safe.
//! - [`Obstacle::clearance`] is the exact signed distance between a set's position polygon
//!   and the obstacle, computed from the polygon's own vertices: the metrics and the tests
//!   use it, so a safety claim never rests on the planner's own choice of half-planes.
//!
//! Times are seconds; an obstacle's position at time t is its given one shifted by
//! `velocity · t`.

use std::f64::consts::TAU;

use super::config::Walls;
use super::footprint::{minkowski_sum, Footprint};
use super::geometry::{
    boundary_distance, cross, dot, norm, polygon_contains, segment_distance, sub, Point,
};
use super::halfspace::Polygon;
use super::interval::Interval;
use super::unicycle::State;
use super::zonotope::Zonotope;

/// The most obstacles one request may carry.
pub const MAX_OBSTACLES: usize = 64;
/// The fewest and the most vertices of a polygon.
pub const MIN_VERTICES: usize = 3;
pub const MAX_VERTICES: usize = 64;
/// Below this fraction of the edge lengths' product, a turn counts as straight: the polygon
/// would have three collinear vertices in a row, a degenerate corner.
const STRAIGHT_TURN: f64 = 1e-9;

/// The region an obstacle occupies at time 0.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// The obstacle is {p : normal · p > offset}; `normal` is a unit vector.
    HalfPlane {
        normal: Point,
        offset: f64,
    },
    /// A convex polygon, counter-clockwise, every turn strictly to the left.
    Polygon {
        vertices: Vec<Point>,
    },
    Disc {
        center: Point,
        radius: f64,
    },
}

/// One obstacle: a shape and its constant velocity (zero for a half-plane).
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    shape: Shape,
    velocity: Point,
    /// A polygon's inward unit edge normals, edge i from vertex i to i + 1 (empty for the
    /// other shapes): every separator's candidates, computed once.
    inward: Vec<Point>,
}

/// The inward unit normal of each edge of a counter-clockwise polygon.
fn inward_normals(vertices: &[Point]) -> Vec<Point> {
    let n = vertices.len();
    (0..n)
        .map(|i| {
            let e = sub(vertices[(i + 1) % n], vertices[i]);
            let len = norm(e);
            [-e[1] / len, e[0] / len]
        })
        .collect()
}

/// Why an obstacle was rejected; the wire layer names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObstacleError {
    #[error("must be finite numbers")]
    NonFinite,
    #[error("the normal must not be zero")]
    ZeroNormal,
    #[error("a polygon needs {MIN_VERTICES} to {MAX_VERTICES} vertices, got {0}")]
    VertexCount(usize),
    #[error("vertices {0} and {1} coincide")]
    RepeatedVertex(usize, usize),
    #[error("vertices {0}, {1} and {2} are collinear: the polygon is degenerate there")]
    Collinear(usize, usize, usize),
    #[error("the polygon is not convex (it turns both ways, at vertex {0})")]
    NotConvex(usize),
    #[error("the polygon intersects itself (its boundary winds {0} times)")]
    SelfIntersecting(i64),
    #[error("the radius must be positive")]
    NonPositiveRadius,
}

impl Obstacle {
    /// The half-plane {p : normal · p ≤ offset} is free; the normal is normalised.
    pub fn half_plane(normal: Point, offset: f64) -> Result<Self, ObstacleError> {
        if !normal.iter().chain([&offset]).all(|x| x.is_finite()) {
            return Err(ObstacleError::NonFinite);
        }
        let len = norm(normal);
        if len == 0.0 || !len.is_normal() {
            return Err(ObstacleError::ZeroNormal);
        }
        Ok(Self {
            shape: Shape::HalfPlane {
                normal: [normal[0] / len, normal[1] / len],
                offset: offset / len,
            },
            velocity: [0.0, 0.0],
            inward: Vec::new(),
        })
    }

    /// A convex polygon in either orientation (stored counter-clockwise).
    pub fn polygon(vertices: &[Point], velocity: Point) -> Result<Self, ObstacleError> {
        let n = vertices.len();
        if !(MIN_VERTICES..=MAX_VERTICES).contains(&n) {
            return Err(ObstacleError::VertexCount(n));
        }
        if !vertices
            .iter()
            .chain([&velocity])
            .flatten()
            .all(|x| x.is_finite())
        {
            return Err(ObstacleError::NonFinite);
        }
        for i in 0..n {
            if vertices[i] == vertices[(i + 1) % n] {
                return Err(ObstacleError::RepeatedVertex(i, (i + 1) % n));
            }
        }
        // Orientation from the turn signs: a convex polygon turns one way at every vertex.
        let turn = |i: usize| {
            let (a, b, c) = (
                vertices[(i + n - 1) % n],
                vertices[i],
                vertices[(i + 1) % n],
            );
            let (e, f) = (sub(b, a), sub(c, b));
            (cross(e, f), norm(e) * norm(f), dot(e, f))
        };
        let mut sign = 0.0;
        let mut winding = 0.0;
        for i in 0..n {
            let (c, scale, d) = turn(i);
            if c.abs() <= STRAIGHT_TURN * scale {
                return Err(ObstacleError::Collinear((i + n - 1) % n, i, (i + 1) % n));
            }
            if sign == 0.0 {
                sign = c.signum();
            } else if c.signum() != sign {
                return Err(ObstacleError::NotConvex(i));
            }
            winding += c.atan2(d);
        }
        // Turning one way at every vertex still allows a star (a pentagram turns 4π).
        let turns = (winding.abs() / std::f64::consts::TAU).round() as i64;
        if turns != 1 {
            return Err(ObstacleError::SelfIntersecting(turns));
        }
        let mut vertices = vertices.to_vec();
        if sign < 0.0 {
            vertices.reverse();
        }
        Ok(Self {
            inward: inward_normals(&vertices),
            shape: Shape::Polygon { vertices },
            velocity,
        })
    }

    pub fn disc(center: Point, radius: f64, velocity: Point) -> Result<Self, ObstacleError> {
        if !center
            .iter()
            .chain(&velocity)
            .chain([&radius])
            .all(|x| x.is_finite())
        {
            return Err(ObstacleError::NonFinite);
        }
        if radius <= 0.0 {
            return Err(ObstacleError::NonPositiveRadius);
        }
        Ok(Self {
            shape: Shape::Disc { center, radius },
            velocity,
            inward: Vec::new(),
        })
    }

    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    pub fn velocity(&self) -> Point {
        self.velocity
    }

    pub fn is_moving(&self) -> bool {
        self.velocity != [0.0, 0.0]
    }

    /// The kind's name on the wire.
    pub fn kind(&self) -> &'static str {
        match self.shape {
            Shape::HalfPlane { .. } => "half_plane",
            Shape::Polygon { .. } => "polygon",
            Shape::Disc { .. } => "disc",
        }
    }

    fn shift(&self, t: f64) -> Point {
        [self.velocity[0] * t, self.velocity[1] * t]
    }

    /// The shape at time t (moved by velocity · t).
    pub fn at(&self, t: f64) -> Shape {
        let s = self.shift(t);
        let mv = |p: Point| [p[0] + s[0], p[1] + s[1]];
        match &self.shape {
            Shape::HalfPlane { normal, offset } => Shape::HalfPlane {
                normal: *normal,
                offset: *offset,
            },
            Shape::Polygon { vertices } => Shape::Polygon {
                vertices: vertices.iter().map(|&v| mv(v)).collect(),
            },
            Shape::Disc { center, radius } => Shape::Disc {
                center: mv(*center),
                radius: *radius,
            },
        }
    }

    /// A half-plane (a, β), |a| = 1, whose free side {p : a · p ≤ β} does not meet the
    /// obstacle at time t, chosen to face a set expected at `toward` with half-extent
    /// `extent(a)` = max over the set of a · (p − toward) (the support of its generators).
    ///
    /// - half-plane: itself.
    /// - polygon: the free side of the edge whose line the set clears most, i.e. the edge
    ///   maximising (n_i · toward − d_i) − extent(n_i) with n_i its outward normal. When the
    ///   expected set overlaps the polygon this is the face of least penetration; ties go to
    ///   the lowest edge index. Any edge would be sound; this one leaves the most room.
    /// - disc: the tangent facing `toward` (normal from the centre to `toward`); when
    ///   `toward` is within 1e-12 m of the centre, the tangent on the −x side, a fixed choice.
    pub fn separator(&self, t: f64, toward: Point, extent: impl Fn(Point) -> f64) -> (Point, f64) {
        let s = self.shift(t);
        match &self.shape {
            Shape::HalfPlane { normal, offset } => (*normal, *offset),
            Shape::Polygon { vertices } => {
                let n = vertices.len();
                let mut best = ([0.0, 0.0], 0.0, f64::NEG_INFINITY);
                for i in 0..n {
                    let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                    let e = sub(b, a);
                    let len = norm(e);
                    let outward = [e[1] / len, -e[0] / len];
                    let offset = dot(outward, [a[0] + s[0], a[1] + s[1]]);
                    let minus = [-outward[0], -outward[1]];
                    let room = dot(outward, toward) - offset - extent(minus);
                    if room > best.2 {
                        best = (minus, -offset, room);
                    }
                }
                (best.0, best.1)
            }
            Shape::Disc { center, radius } => {
                let c = [center[0] + s[0], center[1] + s[1]];
                let d = sub(toward, c);
                let len = norm(d);
                let u = if len > 1e-12 {
                    [d[0] / len, d[1] / len]
                } else {
                    [-1.0, 0.0]
                };
                // Free side: u · p ≥ u · c + r, written as (−u) · p ≤ −(u · c + r).
                ([-u[0], -u[1]], -(dot(u, c) + radius))
            }
        }
    }

    /// One shared half-plane for a whole predicted step [t, t + h] (docs/obstacles.md,
    /// "Between the samples"): (a, β_start, β_end), |a| = 1, such that the obstacle lies in
    /// {p : a·p ≥ β_start + a·w·τ} at time t + τ (τ ∈ [0, h], w its velocity), so
    /// β_end = β_start + a·w·h. The MPC imposes a·p ≤ β_start − B on X_{k+j} and
    /// a·p ≤ β_end − B on X_{k+j+1} (each less the set's extent), B the arc's bulge
    /// (`core::swept::bulge`); then every instant of the step is clear.
    ///
    /// Chosen to face both ends of the step: the sets are expected at `from` (time t) and
    /// `to` (time t + h) with half-extents `extent_from`, `extent_to` (as in
    /// [`Self::separator`]); among the candidates the one maximising the smaller of the
    /// two rooms β − a·p̂ − extent(a) is taken (ties: the first candidate).
    ///
    /// - half-plane: itself (it does not move);
    /// - polygon: the free sides of its edges, and the two lines parallel to the expected
    ///   chord in the obstacle's frame (from → to − w·h) through its extreme vertex;
    /// - disc: the tangents whose normals point from the centre toward the nearest point of
    ///   that chord, toward `from` and toward `to − w·h`.
    ///
    /// Whatever the choice, each candidate has the whole obstacle on its far side.
    pub fn swept_separator(
        &self,
        t: f64,
        h: f64,
        from: Point,
        to: Point,
        extent_from: impl Fn(Point) -> f64,
        extent_to: impl Fn(Point) -> f64,
    ) -> (Point, f64, f64) {
        let w = self.velocity;
        let to_rel = [to[0] - w[0] * h, to[1] - w[1] * h];
        let score = |a: Point, beta: f64| {
            let drift = dot(a, w) * h;
            let start = beta - dot(a, from) - extent_from(a);
            let end = beta + drift - dot(a, to) - extent_to(a);
            start.min(end)
        };
        let (a, beta) = self.best_candidate(t, from, to_rel, score);
        (a, beta, beta + dot(a, w) * h)
    }

    /// A half-plane (a, β) such that a set S with a·p ≤ β for every p ∈ S is clear of the
    /// obstacle over the whole of [t, t + `horizon`] while S stands still: the obstacle at
    /// t + τ lies in {a·p ≥ β₀ + a·w·τ}, so β = β₀ + min(0, a·w·horizon). Chosen to leave
    /// the set expected at `at` with half-extent `extent` the most room, among the
    /// candidates of [`Self::swept_separator`] (in the obstacle's frame the stopped set
    /// moves from `at` to `at − w·horizon`).
    pub fn stop_separator(
        &self,
        t: f64,
        horizon: f64,
        at: Point,
        extent: impl Fn(Point) -> f64,
    ) -> (Point, f64) {
        let w = self.velocity;
        let shift = |a: Point| (dot(a, w) * horizon).min(0.0);
        // In the obstacle's frame the stopped set moves by −w·τ.
        let back = [at[0] - w[0] * horizon, at[1] - w[1] * horizon];
        let score = |a: Point, beta: f64| beta + shift(a) - dot(a, at) - extent(a);
        let (a, beta) = self.best_candidate(t, at, back, score);
        (a, beta + shift(a))
    }

    /// β(a) = the least a·x over the obstacle at time t, for the unit a: the obstacle lies in
    /// {p : a·p ≥ β(a)}. `None` for a half-plane obstacle, which lies on one side of no line
    /// but its own ([`Self::swept_separator`] gives that one).
    pub fn support_offset(&self, t: f64, a: Point) -> Option<f64> {
        let s = self.shift(t);
        match &self.shape {
            Shape::HalfPlane { .. } => None,
            Shape::Polygon { vertices } => Some(
                vertices
                    .iter()
                    .map(|v| dot(a, [v[0] + s[0], v[1] + s[1]]))
                    .fold(f64::INFINITY, f64::min),
            ),
            Shape::Disc { center, radius } => {
                Some(dot(a, [center[0] + s[0], center[1] + s[1]]) - radius)
            }
        }
    }

    /// The candidate half-plane (a, β) (obstacle in a·p ≥ β at time t) with the highest
    /// `score`, for a set moving from `p` to `q` in the obstacle's frame.
    fn best_candidate(
        &self,
        t: f64,
        p: Point,
        q: Point,
        score: impl Fn(Point, f64) -> f64,
    ) -> (Point, f64) {
        let s = self.shift(t);
        let mut best = ([0.0, 0.0], 0.0, f64::NEG_INFINITY);
        let mut consider = |a: Point, beta: f64| {
            let room = score(a, beta);
            if room > best.2 {
                best = (a, beta, room);
            }
        };
        match &self.shape {
            Shape::HalfPlane { normal, offset } => return (*normal, *offset),
            Shape::Polygon { vertices } => {
                let low = |a: Point| {
                    vertices
                        .iter()
                        .map(|v| dot(a, [v[0] + s[0], v[1] + s[1]]))
                        .fold(f64::INFINITY, f64::min)
                };
                for (u, &inward) in vertices.iter().zip(&self.inward) {
                    consider(inward, dot(inward, [u[0] + s[0], u[1] + s[1]]));
                }
                let r = sub(q, p);
                let len = norm(r);
                if len > 1e-12 {
                    for sign in [1.0, -1.0] {
                        let a = [-sign * r[1] / len, sign * r[0] / len];
                        consider(a, low(a));
                    }
                }
            }
            Shape::Disc { center, radius } => {
                let c = [center[0] + s[0], center[1] + s[1]];
                let r = sub(q, p);
                let len2 = dot(r, r);
                let f = if len2 > 0.0 {
                    (dot(sub(c, p), r) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let nearest = [p[0] + f * r[0], p[1] + f * r[1]];
                for toward in [nearest, p, q] {
                    let d = sub(toward, c);
                    let len = norm(d);
                    let u = if len > 1e-12 {
                        [d[0] / len, d[1] / len]
                    } else {
                        [-1.0, 0.0]
                    };
                    // Far side: u·x ≤ u·c + r for the disc, i.e. (−u)·x ≥ −(u·c + r).
                    consider([-u[0], -u[1]], -(dot(u, c) + radius));
                }
            }
        }
        (best.0, best.1)
    }

    /// The exact signed distance (m) between the convex polygon `set` (a set's position
    /// projection; one or two vertices for a point or a segment) and the obstacle at time t:
    /// the gap when they are apart, minus the penetration depth when they overlap, 0 when they
    /// touch.
    pub fn clearance(&self, t: f64, set: &[Point]) -> f64 {
        match self.at(t) {
            Shape::HalfPlane { normal, offset } => {
                offset
                    - set
                        .iter()
                        .map(|&p| dot(normal, p))
                        .fold(f64::NEG_INFINITY, f64::max)
            }
            Shape::Polygon { vertices } => polygon_clearance(set, &vertices),
            Shape::Disc { center, radius } => point_signed_distance(set, center) - radius,
        }
    }

    /// Whether the point p lies in the obstacle (its interior or boundary) at time t.
    pub fn contains_point(&self, t: f64, p: Point) -> bool {
        self.clearance(t, &[p]) <= 0.0
    }
}

/// Signed distance from the point c to the convex polygon (negative inside: minus the
/// distance to the boundary).
fn point_signed_distance(poly: &[Point], c: Point) -> f64 {
    match poly {
        [] => f64::INFINITY,
        [a] => norm(sub(c, *a)),
        [a, b] => segment_distance(c, *a, *b),
        _ => {
            let d = boundary_distance(poly, c);
            if polygon_contains(poly, c, 0.0) {
                -d
            } else {
                d
            }
        }
    }
}

/// The unit normals of a polygon's edges (a segment has the two normals of its line).
fn edge_normals(poly: &[Point]) -> Vec<Point> {
    let n = poly.len();
    let edges = match n {
        0 | 1 => 0,
        2 => 1,
        _ => n,
    };
    let mut out = Vec::with_capacity(2 * edges);
    for i in 0..edges {
        let e = sub(poly[(i + 1) % n], poly[i]);
        let len = norm(e);
        if len > 0.0 {
            out.push([e[1] / len, -e[0] / len]);
            if n == 2 {
                out.push([-e[1] / len, e[0] / len]);
            }
        }
    }
    out
}

/// Signed distance between two convex polygons, `a` possibly degenerate and `b` proper.
///
/// Overlap: by the separating-axis theorem the penetration depth (the least translation
/// that separates them) is the least overlap along the edge normals of both, since those are
/// the edge normals of the Minkowski difference. Apart: the distance between disjoint convex
/// polygons is reached between a vertex of one and an edge of the other.
fn polygon_clearance(a: &[Point], b: &[Point]) -> f64 {
    if a.is_empty() {
        return f64::INFINITY;
    }
    let mut gap = f64::NEG_INFINITY;
    for axis in edge_normals(a).into_iter().chain(edge_normals(b)) {
        let (a_lo, a_hi) = extent(a, axis);
        let (b_lo, b_hi) = extent(b, axis);
        gap = gap.max((b_lo - a_hi).max(a_lo - b_hi));
    }
    if gap <= 0.0 {
        return gap;
    }
    let vertex_edge = |p: &[Point], q: &[Point]| {
        p.iter()
            .map(|&v| point_signed_distance(q, v).abs())
            .fold(f64::INFINITY, f64::min)
    };
    vertex_edge(a, b).min(vertex_edge(b, a))
}

fn extent(poly: &[Point], axis: Point) -> (f64, f64) {
    poly.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| {
            let s = dot(axis, p);
            (lo.min(s), hi.max(s))
        })
}

/// The vertices of the (x, y) projection of a state set; `None` for non-finite entries.
pub fn position_polygon(set: &Zonotope) -> Option<Vec<Point>> {
    Polygon::projection(set, [0, 1])
        .ok()
        .map(|p| p.vertices().to_vec())
}

/// The walls and the obstacles of one request, and the footprint of the vehicle that must
/// stay clear of them (docs/footprint.md): every clearance here is the body's.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct World {
    pub walls: Walls,
    pub obstacles: Vec<Obstacle>,
    pub footprint: Footprint,
}

impl From<Walls> for World {
    fn from(walls: Walls) -> Self {
        Self::new(walls, Vec::new())
    }
}

/// The heading interval of a state set: its centre's θ ± the θ row sum of |G|.
pub fn heading_range(set: &Zonotope) -> Interval {
    let (c, r) = (set.center(), set.radius());
    if c.len() < 3 || !(c[2].is_finite() && r[2].is_finite()) {
        return Interval::new(0.0, TAU);
    }
    Interval::centered(c[2], r[2])
}

/// The least signed distance from a polygon to the walls (through its bounding box, exact
/// for axis-aligned walls); `None` without walls.
pub fn walls_clearance(walls: &Walls, polygon: &[Point]) -> Option<f64> {
    let (centre, radius) = polygon_box(polygon);
    walls.clearance(centre, radius)
}

/// The (x, y) centre and half-widths of a polygon's bounding box.
pub fn polygon_box(polygon: &[Point]) -> ([f64; 2], [f64; 2]) {
    let (lo, hi) = polygon.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        },
    );
    (
        [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])],
        [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])],
    )
}

impl World {
    pub fn new(walls: Walls, obstacles: Vec<Obstacle>) -> Self {
        Self {
            walls,
            obstacles,
            footprint: Footprint::Point,
        }
    }

    /// The same world for a vehicle with this body.
    pub fn with_footprint(mut self, footprint: Footprint) -> Self {
        self.footprint = footprint;
        self
    }

    /// A convex polygon holding the body of every vehicle whose reference point lies in
    /// `polygon` with a heading in `headings` (docs/footprint.md (F3)); `polygon` itself for
    /// the point footprint.
    pub fn body(&self, polygon: &[Point], headings: Interval) -> Vec<Point> {
        minkowski_sum(polygon, &self.footprint.cover(headings))
    }

    pub fn is_empty(&self) -> bool {
        self.walls.is_empty() && self.obstacles.is_empty()
    }

    /// The least signed distance from the set's position to the walls (through its interval
    /// hull, exact for axis-aligned walls) and to every obstacle at time t (through the exact
    /// polygon of its (x, y) projection); `None` when there is nothing to hit.
    pub fn clearance(&self, t: f64, set: &Zonotope) -> Option<f64> {
        if !self.footprint.is_point() {
            let Some(polygon) = position_polygon(set) else {
                return Some(f64::NEG_INFINITY);
            };
            let body = self.body(&polygon, heading_range(set));
            return self.obstacles_clearance(t, &body, walls_clearance(&self.walls, &body));
        }
        let (c, r) = (set.center(), set.radius());
        let walls = self.walls.clearance([c[0], c[1]], [r[0], r[1]]);
        if self.obstacles.is_empty() {
            return walls;
        }
        let Some(polygon) = position_polygon(set) else {
            // A set with non-finite entries touches everything.
            return Some(f64::NEG_INFINITY);
        };
        self.obstacles_clearance(t, &polygon, walls)
    }

    /// The signed distance from the set's position to each obstacle at time t.
    pub fn obstacle_clearances(&self, t: f64, set: &Zonotope) -> Vec<f64> {
        let polygon = position_polygon(set).map(|p| self.body(&p, heading_range(set)));
        self.obstacles
            .iter()
            .map(|o| {
                polygon
                    .as_ref()
                    .map_or(f64::NEG_INFINITY, |p| o.clearance(t, p))
            })
            .collect()
    }

    /// The same for one vehicle at pose x = (x, y, θ) (a true state): its body's exact
    /// signed distance (the point's for the point footprint).
    pub fn pose_clearance(&self, t: f64, x: &State) -> Option<f64> {
        let pose = [x[0], x[1], x[2]];
        let walls = (!self.walls.is_empty()).then(|| {
            self.footprint.exact_clearance(pose, |pts| {
                walls_clearance(&self.walls, pts).unwrap_or(f64::INFINITY)
            })
        });
        self.obstacles
            .iter()
            .map(|o| {
                self.footprint
                    .exact_clearance(pose, |pts| o.clearance(t, pts))
            })
            .fold(walls, |best, d| Some(best.map_or(d, |b: f64| b.min(d))))
    }

    fn obstacles_clearance(&self, t: f64, polygon: &[Point], walls: Option<f64>) -> Option<f64> {
        self.obstacles
            .iter()
            .map(|o| o.clearance(t, polygon))
            .fold(walls, |best, d| Some(best.map_or(d, |b: f64| b.min(d))))
    }

    /// The stop certificate (docs/obstacles.md, "The terminal condition"): a vehicle whose
    /// state lies in `set` at time t and then holds v = 0, ω = 0 touches no wall and no
    /// obstacle, moving ones included, before t + `horizon`. The one rule of
    /// [`super::certificate::stop_is_certified`] at speed 0; the plan's terminal rows make
    /// it hold for every X_{k+N} of a swept plan with `horizon` =
    /// `core::swept::stop_horizon` (where U allows the stop, `core::swept::can_stop`).
    pub fn stop_is_clear(&self, t: f64, set: &Zonotope, horizon: f64) -> bool {
        super::certificate::stop_is_certified(self, t, set, horizon, 0.0)
    }

    /// The index of the first obstacle that the vehicle at pose x touches at time t (for
    /// the point footprint: that contains its position).
    pub fn obstacle_at(&self, t: f64, x: &State) -> Option<usize> {
        let pose = [x[0], x[1], x[2]];
        self.obstacles.iter().position(|o| {
            if self.footprint.is_point() {
                o.contains_point(t, [x[0], x[1]])
            } else {
                self.footprint
                    .exact_clearance(pose, |pts| o.clearance(t, pts))
                    <= 0.0
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Vec<Point> {
        vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    }

    #[test]
    fn polygons_are_validated_and_oriented() {
        let cw: Vec<Point> = square().into_iter().rev().collect();
        let p = Obstacle::polygon(&cw, [0.0, 0.0]).unwrap();
        let Shape::Polygon { vertices } = p.shape() else {
            panic!("a polygon")
        };
        assert_eq!(vertices, &square());
        let bowtie = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(matches!(
            Obstacle::polygon(&bowtie, [0.0, 0.0]),
            Err(ObstacleError::NotConvex(_))
        ));
        let dart = [[0.0, 0.0], [2.0, 1.0], [0.0, 2.0], [0.5, 1.0]];
        assert!(matches!(
            Obstacle::polygon(&dart, [0.0, 0.0]),
            Err(ObstacleError::NotConvex(_))
        ));
        // A pentagram turns left at every vertex but winds twice.
        let star: Vec<Point> = (0..5)
            .map(|i| {
                let a = std::f64::consts::TAU * (2 * i) as f64 / 5.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert_eq!(
            Obstacle::polygon(&star, [0.0, 0.0]),
            Err(ObstacleError::SelfIntersecting(2))
        );
        let collinear = [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            Obstacle::polygon(&collinear, [0.0, 0.0]),
            Err(ObstacleError::Collinear(0, 1, 2))
        );
        assert_eq!(
            Obstacle::polygon(&square()[..2], [0.0, 0.0]),
            Err(ObstacleError::VertexCount(2))
        );
        assert_eq!(
            Obstacle::polygon(&[[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]], [0.0, 0.0]),
            Err(ObstacleError::RepeatedVertex(0, 1))
        );
        assert_eq!(
            Obstacle::half_plane([0.0, 0.0], 1.0),
            Err(ObstacleError::ZeroNormal)
        );
        assert_eq!(
            Obstacle::disc([0.0, 0.0], 0.0, [0.0, 0.0]),
            Err(ObstacleError::NonPositiveRadius)
        );
        assert_eq!(
            Obstacle::disc([f64::NAN, 0.0], 1.0, [0.0, 0.0]),
            Err(ObstacleError::NonFinite)
        );
    }

    #[test]
    fn half_planes_are_normalised() {
        let h = Obstacle::half_plane([2.0, 0.0], 0.44).unwrap();
        assert_eq!(
            h.shape(),
            &Shape::HalfPlane {
                normal: [1.0, 0.0],
                offset: 0.22
            }
        );
        // x_max = 0.22 as a half-plane: a box reaching 0.25 is 0.03 m over it.
        let boxed = [[0.0, 0.0], [0.25, 0.0], [0.25, 0.1], [0.0, 0.1]];
        assert!((h.clearance(0.0, &boxed) + 0.03).abs() < 1e-15);
    }

    #[test]
    fn clearances_are_exact_distances() {
        let sq = Obstacle::polygon(&square(), [0.0, 0.0]).unwrap();
        // Corner to corner: (2, 2) to (1, 1).
        assert!((sq.clearance(0.0, &[[2.0, 2.0]]) - 2f64.sqrt()).abs() < 1e-15);
        // A segment passing under the square at distance 0.5.
        assert!((sq.clearance(0.0, &[[-1.0, -0.5], [3.0, -0.5]]) - 0.5).abs() < 1e-15);
        // A triangle poking 0.1 into the bottom edge: penetration depth 0.1.
        let tri = [[0.4, -0.5], [0.6, -0.5], [0.5, 0.1]];
        assert!((sq.clearance(0.0, &tri) + 0.1).abs() < 1e-12);
        // Moving: the square at t = 2 with velocity (1, 0) spans x ∈ [2, 3].
        let mv = Obstacle::polygon(&square(), [1.0, 0.0]).unwrap();
        assert!((mv.clearance(2.0, &[[1.5, 0.5]]) - 0.5).abs() < 1e-15);
        assert!(mv.contains_point(2.0, [2.5, 0.5]));
        assert!(!mv.contains_point(0.0, [2.5, 0.5]));
        let disc = Obstacle::disc([0.0, 0.0], 0.5, [0.0, 0.0]).unwrap();
        assert!((disc.clearance(0.0, &[[3.0, 4.0]]) - 4.5).abs() < 1e-15);
        // Centre inside a unit box around it: depth = 1 (to the boundary) + 0.5.
        let around = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
        assert!((disc.clearance(0.0, &around) + 1.5).abs() < 1e-15);
    }

    #[test]
    fn separators_never_meet_the_obstacle() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let obstacles = [
            Obstacle::polygon(&square(), [0.3, -0.1]).unwrap(),
            Obstacle::polygon(&[[0.0, 0.0], [2.0, 0.5], [0.5, 1.5]], [0.0, 0.0]).unwrap(),
            Obstacle::disc([0.2, 0.3], 0.4, [-0.2, 0.1]).unwrap(),
        ];
        for _ in 0..2000 {
            let toward = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
            let t = rng.random_range(0.0..2.0);
            let r = rng.random_range(0.0..0.3);
            for o in &obstacles {
                let (a, beta) = o.separator(t, toward, |d| r * d[0].abs() + r * d[1].abs());
                assert!((norm(a) - 1.0).abs() < 1e-12);
                // Every point of the obstacle is on the far side: a · p ≥ β.
                match o.at(t) {
                    Shape::Polygon { vertices } => {
                        for v in vertices {
                            assert!(dot(a, v) >= beta - 1e-12);
                        }
                    }
                    Shape::Disc { center, radius } => {
                        assert!(dot(a, center) - radius >= beta - 1e-12);
                    }
                    Shape::HalfPlane { .. } => unreachable!(),
                }
                // A point strictly on the free side is clear of the obstacle.
                let p = [toward[0] - a[0] * 10.0, toward[1] - a[1] * 10.0];
                if dot(a, p) < beta {
                    assert!(o.clearance(t, &[p]) > 0.0);
                }
            }
        }
    }

    #[test]
    fn the_separator_faces_the_expected_set() {
        let sq = Obstacle::polygon(&square(), [0.0, 0.0]).unwrap();
        // From below, the bottom edge: free side y ≤ 0.
        let (a, beta) = sq.separator(0.0, [0.5, -1.0], |_| 0.0);
        assert_eq!((a, beta), ([0.0, 1.0], 0.0));
        // From the left, the left edge: x ≤ 0.
        let (a, beta) = sq.separator(0.0, [-1.0, 0.4], |_| 0.0);
        assert_eq!((a, beta), ([1.0, 0.0], 0.0));
        // Inside, nearer the right edge: the face of least penetration, x ≥ 1.
        let (a, beta) = sq.separator(0.0, [0.9, 0.5], |_| 0.0);
        assert_eq!((a, beta), ([-1.0, 0.0], -1.0));
        // Below-left of the corner, nearer the left line; but a set wide in x clears the
        // bottom line by more, so the bottom edge is chosen.
        assert_eq!(sq.separator(0.0, [-0.5, -0.3], |_| 0.0).0, [1.0, 0.0]);
        let wide = |d: Point| 0.45 * d[0].abs() + 0.05 * d[1].abs();
        assert_eq!(sq.separator(0.0, [-0.5, -0.3], wide).0, [0.0, 1.0]);
    }

    /// The exact signed distance (m) between the convex polygon `set` and the region the
    /// obstacle sweeps over [t, t + `horizon`] (the convex hull of its shape at both ends;
    /// for a disc, the capsule around its centre's path): the clearance of a set that stands
    /// still for that long. For a static obstacle, its clearance at t.
    fn stop_clearance(o: &Obstacle, t: f64, horizon: f64, set: &[Point]) -> f64 {
        use crate::core::geometry::convex_hull;
        if !o.is_moving() || horizon <= 0.0 {
            return o.clearance(t, set);
        }
        match (o.at(t), o.at(t + horizon)) {
            (Shape::Polygon { vertices: a }, Shape::Polygon { vertices: b }) => {
                let mut all = a;
                all.extend(b);
                polygon_clearance(set, &convex_hull(&all))
            }
            (Shape::Disc { center: c0, radius }, Shape::Disc { center: c1, .. }) => {
                let axis = [c0, c1];
                let d = if set.len() >= 3 {
                    polygon_clearance(&axis, set)
                } else {
                    set.iter()
                        .map(|&p| segment_distance(p, c0, c1))
                        .fold(f64::INFINITY, f64::min)
                };
                d - radius
            }
            _ => o.clearance(t, set),
        }
    }

    #[test]
    fn swept_and_stop_separators_keep_the_obstacle_on_their_far_side() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
        let obstacles = [
            Obstacle::polygon(&square(), [0.3, -0.1]).unwrap(),
            Obstacle::polygon(&[[0.0, 0.0], [2.0, 0.5], [0.5, 1.5]], [0.0, 0.0]).unwrap(),
            Obstacle::disc([0.2, 0.3], 0.4, [-0.2, 0.1]).unwrap(),
            Obstacle::half_plane([1.0, 1.0], 2.0).unwrap(),
        ];
        let far_side = |o: &Obstacle, t: f64, a: Point, beta: f64| match o.at(t) {
            Shape::Polygon { vertices } => vertices.iter().all(|&v| dot(a, v) >= beta - 1e-12),
            Shape::Disc { center, radius } => dot(a, center) - radius >= beta - 1e-12,
            Shape::HalfPlane { normal, offset } => {
                (dot(a, normal) - 1.0).abs() < 1e-12 && offset >= beta - 1e-12
            }
        };
        for _ in 0..2000 {
            let p = |rng: &mut rand_chacha::ChaCha8Rng| {
                [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)]
            };
            let (from, to) = (p(&mut rng), p(&mut rng));
            let (t, h) = (rng.random_range(0.0..2.0), rng.random_range(0.01..0.5));
            let r = rng.random_range(0.0..0.3);
            let ext = |d: Point| r * d[0].abs() + r * d[1].abs();
            for o in &obstacles {
                let (a, start, end) = o.swept_separator(t, h, from, to, ext, ext);
                assert!((norm(a) - 1.0).abs() < 1e-12);
                // The plane moves with the obstacle: valid at both ends and in between.
                for s in [0.0, 0.3, 1.0] {
                    let beta = start + s * (end - start);
                    assert!(far_side(o, t + s * h, a, beta), "{o:?} at {s}");
                }
                let horizon = rng.random_range(0.0..1.0);
                let (a, beta) = o.stop_separator(t, horizon, from, ext);
                for s in [0.0, 0.5, 1.0] {
                    assert!(far_side(o, t + s * horizon, a, beta), "{o:?} stop at {s}");
                }
                // A point strictly inside the stop half-plane is clear over the horizon,
                // and the exact stop clearance agrees.
                let q = [from[0] - a[0] * 10.0, from[1] - a[1] * 10.0];
                if dot(a, q) < beta {
                    assert!(stop_clearance(o, t, horizon, &[q]) > 0.0, "{o:?}");
                }
            }
        }
    }

    #[test]
    fn the_stop_clearance_covers_the_obstacle_path() {
        // A unit square moving at (1, 0): over [0, 2] it sweeps x ∈ [0, 3].
        let sq = Obstacle::polygon(&square(), [1.0, 0.0]).unwrap();
        let point = [[2.5, 0.5]];
        assert!(sq.clearance(0.0, &point) > 0.0);
        assert!(stop_clearance(&sq, 0.0, 2.0, &point) < 0.0);
        assert!((stop_clearance(&sq, 0.0, 2.0, &[[3.5, 0.5]]) - 0.5).abs() < 1e-12);
        // A disc moving up: the capsule from (0, 0) to (0, 1), radius 0.1.
        let d = Obstacle::disc([0.0, 0.0], 0.1, [0.0, 0.5]).unwrap();
        let set = [[0.3, 0.4], [0.5, 0.4], [0.5, 0.6], [0.3, 0.6]];
        assert!((stop_clearance(&d, 0.0, 2.0, &set) - 0.2).abs() < 1e-12);
        assert!((d.clearance(0.0, &set) - (0.3f64.hypot(0.4) - 0.1)).abs() < 1e-12);
    }
}
