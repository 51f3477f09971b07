//! Clearance in continuous time, and the certificates of the inputs a session applies
//! (issue 26, parts 2 and 3; docs/obstacles.md, "Between the samples").
//!
//! **The arc's bulge.** Within a step of length h the input u = (v, ω) is constant and the
//! exact unicycle (4.1) moves on an arc. With p(τ) its position and
//! g(s) = p(s·h) − (1 − s)·p(0) − s·p(h), s ∈ [0, 1], g(0) = g(1) = 0 and
//! |g''(s)| = h²·|p̈| = h²·|v|·|ω|, so |g(s)| ≤ s(1 − s)/2 · h²|v||ω| ≤ h²|v||ω|/8 = B
//! ([`arc_bulge`]): every intermediate position lies within B of the chord between the
//! step's own end points. Both end points of a state of X_k lie in X_k and X_{k+1}, so the
//! positions swept by the step lie in conv(P_k ∪ P_{k+1}) ⊕ disc(B), P the (x, y)
//! projections. For an obstacle moving at w, the same holds in the obstacle's frame: the
//! relative position p(τ) − w·τ differs from p by a linear term, which g does not see, so the
//! swept relative positions lie in conv(P_k ∪ (P_{k+1} − w·h)) ⊕ disc(B), checked against
//! the obstacle at t_k ([`step_clearance`]).
//!
//! **The stop.** Held at the braking input u_b (v = 0, ω = 0 when U allows it), the vehicle
//! moves at most |v_b|·τ in time τ, whatever its heading. Over a horizon T its positions lie
//! in P ⊕ disc(|v_b|·T); against an obstacle moving at w, in the obstacle's frame at t, in
//! conv(P ∪ (P − w·T)) ⊕ disc(|v_b|·T). When that set is clear of every wall and obstacle,
//! the stop is certified for T ([`stop_is_certified`]). With v_b = 0 only the moving
//! obstacles can end the certificate.

use super::config::PlannerConfig;
use super::geometry::{convex_hull, Point};
use super::interval::Interval;
use super::unicycle::{Input, State};
use super::world::{heading_range, polygon_box, position_polygon, walls_clearance, World};
use super::zonotope::Zonotope;

/// B = h²·|v|·|ω|/8 (m): how far the exact flow of one step under the constant input u
/// strays from the chord between its end points (module docs); h in s, v in m/s, ω in rad/s.
pub fn arc_bulge(h: f64, u: &Input) -> f64 {
    super::swept::bulge(h, u[0], u[1])
}

/// The (x, y) centre and half-widths of a set's interval hull (what the walls are checked
/// against, exact for axis-aligned walls).
fn position_box(set: &Zonotope) -> PositionBox {
    let (c, r) = (set.center(), set.radius());
    ([c[0], c[1]], [r[0], r[1]])
}

/// The convex hull of P and P' shifted by `shift`.
fn hull_with_shifted(p: &[Point], q: &[Point], shift: Point) -> Vec<Point> {
    let points: Vec<Point> = p
        .iter()
        .copied()
        .chain(q.iter().map(|v| [v[0] + shift[0], v[1] + shift[1]]))
        .collect();
    convex_hull(&points)
}

/// A sound lower bound (m) on the signed distance from every position the vehicle takes
/// during the step [t, t + h] under the constant input `u` to the walls and obstacles, for a
/// step from the set `from` (X_k) to the set `to` (X_{k+1}) that contains the successors of
/// its states: conv(X_k ∪ X_{k+1}) (for each moving obstacle, in its frame) minus
/// [`arc_bulge`] (module docs). Negative when the swept set may touch something; `None`
/// without walls or obstacles. Exact for the hull (an exact polygon distance, exact for
/// axis-aligned walls); the bulge is the only slack.
pub fn step_clearance(
    world: &World,
    t: f64,
    from: &Zonotope,
    to: &Zonotope,
    u: &Input,
    h: f64,
) -> Option<f64> {
    let bulge = arc_bulge(h, u);
    // θ moves linearly within a step, so it stays in the hull of both sets' headings (read
    // only by a body).
    let headings = if world.footprint.is_point() {
        Interval::WHOLE
    } else {
        heading_range(from).hull(&heading_range(to))
    };
    swept_clearance(world, t, (from, to), headings, bulge, h)
}

/// [`step_clearance`] for any motion model: the hull of both sets (for each moving obstacle
/// in its frame) less `bulge`, the most a trajectory of the step strays from its chord, with
/// the footprint covered over `headings`, the headings the step passes through.
pub fn swept_clearance(
    world: &World,
    t: f64,
    (from, to): (&Zonotope, &Zonotope),
    headings: Interval,
    bulge: f64,
    h: f64,
) -> Option<f64> {
    if !world.footprint.is_point() {
        return body_step_clearance(world, t, from, to, headings, h, bulge);
    }
    let walls = walls_swept(world, (position_box(from), position_box(to)), bulge);
    if world.obstacles.is_empty() {
        return walls;
    }
    let (Some(p0), Some(p1)) = (position_polygon(from), position_polygon(to)) else {
        return Some(f64::NEG_INFINITY);
    };
    obstacles_swept(world, t, (&p0, &p1), h, bulge, walls)
}

/// The least over s ∈ [0, 1] of φ(s) = (1 − s) r₀ + s r₁ − 4B s(1 − s): a lower bound on the
/// room to a half-plane of every position of a step whose start has room r₀ to it and whose
/// end has r₁, each trajectory within 4B s(1 − s) of its own chord (module docs; the argument
/// of the planner's first-step margin, `core::swept::first_step_margin`). Never below
/// min(r₀, r₁) − B, and larger where the ends' rooms differ.
pub fn chord_room(r0: f64, r1: f64, bulge: f64) -> f64 {
    let m = 8.0 * bulge;
    if m.is_nan() || m <= 0.0 {
        // φ is linear: its least value is at an end.
        return r0.min(r1);
    }
    let s = ((r0 - r1 + 0.5 * m) / m).clamp(0.0, 1.0);
    let phi = (1.0 - s) * r0 + s * r1 - 0.5 * m * s * (1.0 - s);
    // Rounding: a few ulps below, never below the plain bound.
    let phi = phi - 1e-15 * (r0.abs() + r1.abs() + m);
    phi.max(r0.min(r1) - bulge)
}

/// A position box: its (x, y) centre and half-widths.
type PositionBox = ([f64; 2], [f64; 2]);

/// The walls' least room over a step between the boxes (centre, half-widths) of its ends:
/// [`chord_room`] of each wall's rooms at both ends; `None` without walls.
fn walls_swept(world: &World, (start, end): (PositionBox, PositionBox), bulge: f64) -> Option<f64> {
    let ((c0, r0), (c1, r1)) = (start, end);
    let (start, end) = (world.walls.rooms(c0, r0), world.walls.rooms(c1, r1));
    start
        .into_iter()
        .zip(end)
        .filter_map(|(a, b)| Some(chord_room(a?, b?, bulge)))
        .reduce(f64::min)
}

/// Each obstacle's least clearance over a step between the polygons `p0` (at t) and `p1`
/// (at t + h): the larger of two sound bounds, the hull of both ends (in the obstacle's
/// frame) less the bulge, and [`chord_room`] to the obstacle's swept separator
/// (`Obstacle::swept_separator`, the half-planes the planner's rows use); folded into
/// `walls`.
fn obstacles_swept(
    world: &World,
    t: f64,
    (p0, p1): (&[Point], &[Point]),
    h: f64,
    bulge: f64,
    walls: Option<f64>,
) -> Option<f64> {
    let centre = |p: &[Point]| {
        let n = p.len().max(1) as f64;
        let sum = p.iter().fold([0.0, 0.0], |s, v| [s[0] + v[0], s[1] + v[1]]);
        [sum[0] / n, sum[1] / n]
    };
    let farthest = |p: &[Point], a: Point| {
        p.iter()
            .map(|v| a[0] * v[0] + a[1] * v[1])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (c0, c1) = (centre(p0), centre(p1));
    let at = |c: Point, a: Point| a[0] * c[0] + a[1] * c[1];
    let obstacles = world.obstacles.iter().map(|o| {
        let w = o.velocity();
        let hull = o.clearance(t, &hull_with_shifted(p0, p1, [-w[0] * h, -w[1] * h])) - bulge;
        let (a, beta0, beta1) = o.swept_separator(
            t,
            h,
            c0,
            c1,
            |a| farthest(p0, a) - at(c0, a),
            |a| farthest(p1, a) - at(c1, a),
        );
        let separated = chord_room(beta0 - farthest(p0, a), beta1 - farthest(p1, a), bulge);
        // Every supporting line of the obstacle separates. Searching their directions can
        // add at most the bulge (`chord_room` ≤ the hull's distance), so it runs only where
        // the step comes within its bulge of the obstacle, where it can decide a violation.
        let cheap = hull.max(separated);
        if cheap >= bulge {
            return cheap;
        }
        let along = |angle: f64| {
            let a = [angle.cos(), angle.sin()];
            o.support_offset(t, a).map_or(f64::NEG_INFINITY, |beta| {
                let drift = a[0] * w[0] * h + a[1] * w[1] * h;
                chord_room(
                    beta - farthest(p0, a),
                    beta + drift - farthest(p1, a),
                    bulge,
                )
            })
        };
        cheap.max(best_direction(along, a[1].atan2(a[0])))
    });
    obstacles.fold(walls, |best, d| Some(best.map_or(d, |b: f64| b.min(d))))
}

/// Directions sampled, then golden-section steps about the best sample, when
/// [`best_direction`] searches.
const DIRECTION_SAMPLES: usize = 64;
const DIRECTION_REFINES: usize = 48;

/// The largest `room(angle)` found over the directions: `DIRECTION_SAMPLES` of them evenly
/// from `start`, then golden-section steps within one spacing of the best. Any direction's
/// value is a sound bound, so the search need not find the very best.
fn best_direction(room: impl Fn(f64) -> f64, start: f64) -> f64 {
    let spacing = std::f64::consts::TAU / DIRECTION_SAMPLES as f64;
    let (mut best_angle, mut best) = (start, room(start));
    for i in 1..DIRECTION_SAMPLES {
        let angle = start + i as f64 * spacing;
        let r = room(angle);
        if r > best {
            (best_angle, best) = (angle, r);
        }
    }
    if best == f64::NEG_INFINITY {
        return best;
    }
    let ratio = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (best_angle - spacing, best_angle + spacing);
    let (mut x1, mut x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let (mut f1, mut f2) = (room(x1), room(x2));
    for _ in 0..DIRECTION_REFINES {
        if f1 < f2 {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + ratio * (hi - lo);
            f2 = room(x2);
        } else {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - ratio * (hi - lo);
            f1 = room(x1);
        }
    }
    best.max(f1).max(f2)
}

/// [`step_clearance`] with a footprint (docs/footprint.md (F3)): the position polygons
/// inflated by the body's cover over the step's headings, then the same hulls, walls through
/// the inflated polygons' boxes.
fn body_step_clearance(
    world: &World,
    t: f64,
    from: &Zonotope,
    to: &Zonotope,
    headings: Interval,
    h: f64,
    bulge: f64,
) -> Option<f64> {
    let (Some(p0), Some(p1)) = (position_polygon(from), position_polygon(to)) else {
        return Some(f64::NEG_INFINITY);
    };
    let (b0, b1) = (world.body(&p0, headings), world.body(&p1, headings));
    hull_clearance(world, t, (&b0, &b1), h, bulge)
}

/// The clearance of the hull of the polygons at both ends of a step of h (for each moving
/// obstacle in its frame) less the bulge; walls through each end's bounding box.
fn hull_clearance(
    world: &World,
    t: f64,
    (b0, b1): (&[Point], &[Point]),
    h: f64,
    bulge: f64,
) -> Option<f64> {
    let walls = walls_swept(world, (polygon_box(b0), polygon_box(b1)), bulge);
    obstacles_swept(world, t, (b0, b1), h, bulge, walls)
}

/// [`step_clearance`] for one vehicle: a sound lower bound on the signed distance of every
/// position of the step from `p0` (at t) to `p1` (at t + h) under `u` from the walls and
/// obstacles (the chord, in each moving obstacle's frame, minus [`arc_bulge`]); with a
/// footprint, the chord's ends carry the body's cover over the headings between `x0`'s and
/// `x1`'s.
pub fn segment_clearance(
    world: &World,
    t: f64,
    x0: &State,
    x1: &State,
    u: &Input,
    h: f64,
) -> Option<f64> {
    let headings = Interval::new(x0[2].min(x1[2]), x0[2].max(x1[2]));
    let pose = |x: &State| [x[0], x[1], x[2]];
    chord_clearance(world, t, (pose(x0), pose(x1)), headings, arc_bulge(h, u), h)
}

/// [`segment_clearance`] for any motion model: poses (x, y, θ) at both ends, the headings
/// the step passes through and the bulge of its trajectory beyond the chord.
pub fn chord_clearance(
    world: &World,
    t: f64,
    (x0, x1): ([f64; 3], [f64; 3]),
    headings: Interval,
    bulge: f64,
    h: f64,
) -> Option<f64> {
    let (p0, p1) = ([x0[0], x0[1]], [x1[0], x1[1]]);
    if !world.footprint.is_point() {
        let (b0, b1) = (world.body(&[p0], headings), world.body(&[p1], headings));
        return hull_clearance(world, t, (&b0, &b1), h, bulge);
    }
    let walls = match (
        world.walls.clearance(p0, [0.0, 0.0]),
        world.walls.clearance(p1, [0.0, 0.0]),
    ) {
        (Some(a), Some(b)) => Some(a.min(b) - bulge),
        _ => None,
    };
    let obstacles = world.obstacles.iter().map(|o| {
        let w = o.velocity();
        let chord = [p0, [p1[0] - w[0] * h, p1[1] - w[1] * h]];
        o.clearance(t, &chord) - bulge
    });
    obstacles.fold(walls, |best, d| Some(best.map_or(d, |b: f64| b.min(d))))
}

/// The braking input u_b: the input of u* + U (du ∈ [0, dv_max] × [−dω_max, dω_max] for the
/// thesis's U)
/// nearest to v = 0, ω = 0, coordinate by coordinate. It is (0, 0) exactly when U contains
/// the stop; with the thesis's u* = (0.05, 0) and dv ≥ 0 it is u* itself (a 5 mm-per-step
/// creep), and its certificate accounts for that speed.
pub fn braking_input(config: &PlannerConfig) -> Input {
    let (u, l) = (config.operating_input, config.input_set());
    // max-then-min rather than `clamp`, which panics on a reversed or NaN range.
    let nearest = |lo: f64, hi: f64| 0.0_f64.max(lo).min(hi);
    Input::new(
        nearest(u[0] + l.lo[0], u[0] + l.hi[0]),
        nearest(u[1] + l.lo[1], u[1] + l.hi[1]),
    )
}

/// The least clearance (m) over [t, t + horizon] of a vehicle in `set` at time t that holds
/// an input of speed |v| ≤ `speed` (m/s) from t on, against every wall and obstacle, moving
/// ones included (module docs): a sound lower bound; `None` without walls or obstacles.
pub fn stop_clearance(
    world: &World,
    t: f64,
    set: &Zonotope,
    horizon: f64,
    speed: f64,
) -> Option<f64> {
    let reach = speed.abs() * horizon.max(0.0);
    if !world.footprint.is_point() {
        return body_stop_clearance(world, t, set, horizon, reach);
    }
    let (c, r) = position_box(set);
    let walls = world.walls.clearance(c, r).map(|d| d - reach);
    if world.obstacles.is_empty() {
        return walls;
    }
    let Some(p) = position_polygon(set) else {
        return Some(f64::NEG_INFINITY);
    };
    let obstacles = world.obstacles.iter().map(|o| {
        let w = o.velocity();
        let swept = if o.is_moving() {
            hull_with_shifted(&p, &p, [-w[0] * horizon, -w[1] * horizon])
        } else {
            p.clone()
        };
        o.clearance(t, &swept) - reach
    });
    obstacles.fold(walls, |best, d| Some(best.map_or(d, |b: f64| b.min(d))))
}

/// [`stop_clearance`] with a footprint: the braking input may turn, so the body is covered
/// at every heading (its reach, docs/footprint.md (F4)).
fn body_stop_clearance(
    world: &World,
    t: f64,
    set: &Zonotope,
    horizon: f64,
    reach: f64,
) -> Option<f64> {
    let Some(p) = position_polygon(set) else {
        return Some(f64::NEG_INFINITY);
    };
    let body = world.body(&p, Interval::new(0.0, std::f64::consts::TAU));
    let walls = walls_clearance(&world.walls, &body).map(|d| d - reach);
    let obstacles = world.obstacles.iter().map(|o| {
        let w = o.velocity();
        let swept = hull_with_shifted(&body, &body, [-w[0] * horizon, -w[1] * horizon]);
        o.clearance(t, &swept) - reach
    });
    obstacles.fold(walls, |best, d| Some(best.map_or(d, |b: f64| b.min(d))))
}

/// The stop certificate, one rule for the session's fallback and the plan's terminal set:
/// a vehicle anywhere in `set` at time t (s) that brakes to an input of speed at most
/// `speed` (m/s; 0 for v = 0, see [`braking_input`]) stays clear of every wall and obstacle,
/// moving ones included, over [t, t + horizon] ([`stop_clearance`] ≥ 0). True when there is
/// nothing to hit.
pub fn stop_is_certified(world: &World, t: f64, set: &Zonotope, horizon: f64, speed: f64) -> bool {
    stop_clearance(world, t, set, horizon, speed).is_none_or(|d| d >= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::config::Walls;
    use crate::core::unicycle::{flow, State};
    use crate::core::world::Obstacle;
    use nalgebra::{DMatrix, DVector};

    fn small_box(x: f64, y: f64, r: f64) -> Zonotope {
        Zonotope::new(
            DVector::from_vec(vec![x, y, 0.0]),
            DMatrix::from_diagonal(&DVector::from_vec(vec![r, r, 0.01])),
        )
        .expect("a box")
    }

    /// A 1 cm wall across y = 0..1 at x ∈ [0.5, 0.51].
    fn thin_wall() -> World {
        let wall = Obstacle::polygon(
            &[[0.5, -1.0], [0.51, -1.0], [0.51, 1.0], [0.5, 1.0]],
            [0.0, 0.0],
        )
        .expect("a polygon");
        World::new(Walls::default(), vec![wall])
    }

    #[test]
    fn the_bulge_bounds_the_exact_arc() {
        // The arc's largest distance from its chord is at mid-step; within B of it.
        for &(v, w) in &[(1.0, 0.785), (0.3, -2.0), (0.05, 0.0), (2.0, 3.0)] {
            let (x0, u, h) = (State::new(0.1, -0.2, 0.7), Input::new(v, w), 0.1);
            let (p0, p1) = ([x0[0], x0[1]], {
                let x = flow(&x0, &u, h);
                [x[0], x[1]]
            });
            let b = arc_bulge(h, &u);
            for i in 0..=100 {
                let s = i as f64 / 100.0;
                let x = flow(&x0, &u, s * h);
                let chord = [p0[0] + s * (p1[0] - p0[0]), p0[1] + s * (p1[1] - p0[1])];
                let d = (x[0] - chord[0]).hypot(x[1] - chord[1]);
                assert!(d <= b + 1e-15, "v {v} ω {w} s {s}: {d} > {b}");
            }
        }
    }

    #[test]
    fn a_jump_through_a_thin_wall_is_a_violation() {
        let world = thin_wall();
        let u = Input::new(1.0, 0.0);
        let (before, after) = (small_box(0.45, 0.0, 0.01), small_box(0.56, 0.0, 0.01));
        // Both samples are clear ...
        assert!(world.clearance(0.0, &before).unwrap() > 0.0);
        assert!(world.clearance(0.1, &after).unwrap() > 0.0);
        // ... the step between them is not.
        let d = step_clearance(&world, 0.0, &before, &after, &u, 0.1).unwrap();
        assert!(d < 0.0, "{d}");
        // A clear step: both ends in front of the wall, turning. The end is 0.09 m from the
        // wall, so far that the arc's nearest point is its start: 0.04 m, not 0.04 m less the
        // bulge (`chord_room`).
        let turn = Input::new(0.5, 0.5);
        let clear = small_box(0.40, 0.02, 0.01);
        let d = step_clearance(&world, 0.0, &before, &clear, &turn, 0.1).unwrap();
        let expected = 0.5 - 0.46;
        assert!((d - expected).abs() < 1e-12, "{d} vs {expected}");
        assert!(d > expected - arc_bulge(0.1, &turn) + 1e-4);
    }

    #[test]
    fn the_chord_room_is_the_planner_s_first_step_argument() {
        let b = 1e-3;
        // Equal rooms: the trajectory's mid-step is the nearest, r − B.
        assert!((chord_room(0.01, 0.01, b) - (0.01 - b)).abs() < 1e-15);
        // Without a bulge: the nearer end.
        assert_eq!(chord_room(0.02, 0.01, 0.0), 0.01);
        // The first-step margin of a room r₀ is the least end room with φ ≥ 0 on [0, 1].
        for r0 in [0.0, 1e-4, 1e-3, 3e-3] {
            let r1 = crate::core::swept::first_step_margin(r0, b);
            let d = chord_room(r0, r1, b);
            assert!((-1e-12..1e-9).contains(&d), "r0 {r0}: {d}");
            // And above the plain bound min(r₀, r₁) − B whenever the rooms differ.
            if r0 > r1 {
                assert!(d > r1 - b + 1e-6, "r0 {r0}: {d}");
            }
        }
    }

    #[test]
    fn the_swept_clearance_bounds_every_trajectory_of_the_step() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
        let h = 0.1;
        let (mut improved, mut tight) = (0, 0);
        for _ in 0..2000 {
            // A set with one heading: its successors are its translate (4.1).
            let x0 = State::new(0.0, 0.0, rng.random_range(-3.2..3.2));
            let u = Input::new(rng.random_range(0.0..2.0), rng.random_range(-3.0..3.0));
            let r = rng.random_range(0.0..0.02);
            let x1 = flow(&x0, &u, h);
            let (from, to) = (small_box_at(x0, r), small_box_at(x1, r));
            // A disc or a box somewhere beside the arc.
            let c = [rng.random_range(-0.4..0.4), rng.random_range(-0.4..0.4)];
            let o = if rng.random_bool(0.5) {
                Obstacle::disc(c, rng.random_range(0.01..0.2), [0.0, 0.0]).unwrap()
            } else {
                let e = rng.random_range(0.01..0.2);
                let v = [
                    [c[0] - e, c[1] - e],
                    [c[0] + e, c[1] - e],
                    [c[0] + e, c[1] + e],
                    [c[0] - e, c[1] + e],
                ];
                Obstacle::polygon(&v, [0.0, 0.0]).unwrap()
            };
            let world = World::new(Walls::default(), vec![o.clone()]);
            let Some(d) = step_clearance(&world, 0.0, &from, &to, &u, h) else {
                panic!("an obstacle")
            };
            // The plain bound: the hull less the bulge.
            let p = |z: &Zonotope| position_polygon(z).unwrap();
            let plain = o.clearance(0.0, &hull_with_shifted(&p(&from), &p(&to), [0.0, 0.0]))
                - arc_bulge(h, &u);
            let mut truth = f64::INFINITY;
            let grid = (0..25).map(|i| ((i % 5) as f64 / 2.0 - 1.0, (i / 5) as f64 / 2.0 - 1.0));
            for (sx, sy) in grid {
                let start = State::new(x0[0] + sx * r, x0[1] + sy * r, x0[2]);
                for i in 0..=100 {
                    let x = flow(&start, &u, h * i as f64 / 100.0);
                    truth = truth.min(o.clearance(0.0, &[[x[0], x[1]]]));
                }
            }
            assert!(d <= truth + 1e-12, "{d} > {truth}");
            assert!(d >= plain, "{d} < {plain}");
            improved += usize::from(d > plain + 1e-9);
            tight += usize::from(truth - d < 0.25 * arc_bulge(h, &u) && d > plain + 1e-9);
        }
        println!(
            "{improved} of 2000 above the plain bound, {tight} of them within B/4 of the truth"
        );
        assert!(improved > 200 && tight > 20, "{improved}, {tight}");
    }

    fn small_box_at(x: State, r: f64) -> Zonotope {
        Zonotope::new(
            DVector::from_vec(vec![x[0], x[1], x[2]]),
            DMatrix::from_diagonal(&DVector::from_vec(vec![r, r, 0.0])),
        )
        .expect("a box")
    }

    #[test]
    fn a_moving_obstacle_is_checked_in_its_own_frame() {
        // A post crossing the way: at t_k it is above the vehicle, at t_k + h below it.
        // Both samples are clear; relative to the post the vehicle passes through it.
        let post = Obstacle::disc([0.0, 0.3], 0.05, [0.0, -6.0]).unwrap();
        let world = World::new(Walls::default(), vec![post]);
        let set = small_box(0.0, 0.0, 0.01);
        let u = Input::zeros();
        assert!(world.clearance(0.0, &set).unwrap() > 0.0);
        assert!(world.clearance(0.1, &set).unwrap() > 0.0);
        assert!(step_clearance(&world, 0.0, &set, &set, &u, 0.1).unwrap() < 0.0);
        // The stop is not certified against it, and a later one is (it has passed).
        assert!(!stop_is_certified(&world, 0.0, &set, 0.4, 0.0));
        assert!(stop_is_certified(&world, 0.2, &set, 0.4, 0.0));
        // Static world: a stopped vehicle is certified for any horizon, not when creeping.
        let world = thin_wall();
        let near = small_box(0.47, 0.0, 0.01);
        assert!(stop_is_certified(&world, 0.0, &near, 100.0, 0.0));
        assert!(stop_is_certified(&world, 0.0, &near, 0.4, 0.04));
        assert!(!stop_is_certified(&world, 0.0, &near, 0.4, 0.1));
    }

    #[test]
    fn the_braking_input_is_the_stop_when_u_allows_it() {
        let mut cfg = PlannerConfig::default();
        assert_eq!(braking_input(&cfg), cfg.operating_input);
        cfg.operating_input = Input::new(0.0, 0.1);
        assert_eq!(braking_input(&cfg), Input::zeros());
        cfg.operating_input = Input::new(-0.2, 1.0);
        let l = cfg.input_limits;
        assert_eq!(braking_input(&cfg), Input::new(0.0, 1.0 - l.dw_max));
    }
}
