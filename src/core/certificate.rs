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
use super::world::{heading_range, position_polygon, walls_clearance, World};
use super::zonotope::Zonotope;

/// B = h²·|v|·|ω|/8 (m): how far the exact flow of one step under the constant input u
/// strays from the chord between its end points (module docs); h in s, v in m/s, ω in rad/s.
pub fn arc_bulge(h: f64, u: &Input) -> f64 {
    super::swept::bulge(h, u[0], u[1])
}

/// The (x, y) centre and half-widths of a set's interval hull (what the walls are checked
/// against, exact for axis-aligned walls).
fn position_box(set: &Zonotope) -> ([f64; 2], [f64; 2]) {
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
    let (c0, r0) = position_box(from);
    let (c1, r1) = position_box(to);
    let walls = match (world.walls.clearance(c0, r0), world.walls.clearance(c1, r1)) {
        (Some(a), Some(b)) => Some(a.min(b) - bulge),
        _ => None,
    };
    if world.obstacles.is_empty() {
        return walls;
    }
    let (Some(p0), Some(p1)) = (position_polygon(from), position_polygon(to)) else {
        return Some(f64::NEG_INFINITY);
    };
    let obstacles = world.obstacles.iter().map(|o| {
        let w = o.velocity();
        let hull = hull_with_shifted(&p0, &p1, [-w[0] * h, -w[1] * h]);
        o.clearance(t, &hull) - bulge
    });
    obstacles.fold(walls, |best, d| Some(best.map_or(d, |b: f64| b.min(d))))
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
    let walls = match (
        walls_clearance(&world.walls, b0),
        walls_clearance(&world.walls, b1),
    ) {
        (Some(a), Some(b)) => Some(a.min(b) - bulge),
        _ => None,
    };
    let obstacles = world.obstacles.iter().map(|o| {
        let w = o.velocity();
        o.clearance(t, &hull_with_shifted(b0, b1, [-w[0] * h, -w[1] * h])) - bulge
    });
    obstacles.fold(walls, |best, d| Some(best.map_or(d, |b: f64| b.min(d))))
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
        // A clear step: both ends in front of the wall, turning, the bulge included.
        let turn = Input::new(0.5, 0.5);
        let clear = small_box(0.40, 0.02, 0.01);
        let d = step_clearance(&world, 0.0, &before, &clear, &turn, 0.1).unwrap();
        let expected = 0.5 - 0.46 - arc_bulge(0.1, &turn);
        assert!((d - expected).abs() < 1e-12, "{d} vs {expected}");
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
