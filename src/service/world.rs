//! Wire obstacles, per-step references and paths to domain values (docs/api.md, "Obstacles,
//! time and paths"), every violation named by its JSON pointer: `/obstacles/3/vertices`,
//! `/path/waypoints/2`, `/reference/5`.

use super::validate::{limits, Violations};
use crate::api::json::{ObstacleJson, PathJson, ReferenceJson};
use crate::core::config::{Path, Reference};
use crate::core::world::{Obstacle, World, MAX_OBSTACLES, MAX_VERTICES};
use crate::core::zonotope::Zonotope;

/// Largest |velocity| component of a moving obstacle (m/s).
pub const MAX_OBSTACLE_SPEED: f64 = 100.0;
/// The most waypoints of a path.
pub const MAX_WAYPOINTS: usize = 1024;
/// `switch_radius` when a path gives none (m).
pub const DEFAULT_SWITCH_RADIUS: f64 = 0.05;
/// The largest `path.speed` (m/s).
pub const MAX_PATH_SPEED: f64 = 100.0;

/// Up to [`MAX_OBSTACLES`] obstacles; `None` if any is invalid.
pub fn obstacles(v: &mut Violations, list: &[ObstacleJson]) -> Option<Vec<Obstacle>> {
    if !v.at_most("/obstacles", "obstacles", list.len(), MAX_OBSTACLES) {
        return None;
    }
    let before = v.len();
    let out: Vec<Option<Obstacle>> = list
        .iter()
        .enumerate()
        .map(|(i, o)| obstacle(v, &format!("/obstacles/{i}"), o))
        .collect();
    (v.len() == before).then(|| out.into_iter().flatten().collect())
}

fn obstacle(v: &mut Violations, field: &str, o: &ObstacleJson) -> Option<Obstacle> {
    let bound = limits::MAX_COORDINATE;
    let velocity = |v: &mut Violations, vel: &Option<Vec<f64>>| match vel {
        Some(x) => v.vector::<2>(&format!("{field}/velocity"), x, MAX_OBSTACLE_SPEED),
        None => Some([0.0, 0.0]),
    };
    let (built, at) = match o {
        ObstacleJson::HalfPlane { normal, offset } => {
            let normal = v.vector::<2>(&format!("{field}/normal"), normal, bound);
            let offset = v.number(&format!("{field}/offset"), *offset, -bound, bound);
            let (normal, offset) = (normal?, offset?);
            (Obstacle::half_plane(normal, offset), "normal")
        }
        ObstacleJson::Polygon {
            vertices,
            velocity: vel,
        } => {
            let vel = velocity(v, vel);
            if !(3..=MAX_VERTICES).contains(&vertices.len()) {
                v.push(
                    format!("{field}/vertices"),
                    format!(
                        "a polygon needs 3 to {MAX_VERTICES} vertices, got {}",
                        vertices.len()
                    ),
                );
                return None;
            }
            let points = points(v, &format!("{field}/vertices"), vertices);
            (Obstacle::polygon(&points?, vel?), "vertices")
        }
        ObstacleJson::Disc {
            center,
            radius,
            velocity: vel,
        } => {
            let vel = velocity(v, vel);
            let center = v.vector::<2>(&format!("{field}/center"), center, bound);
            let radius = v.positive(&format!("{field}/radius"), *radius, bound);
            (Obstacle::disc(center?, radius?, vel?), "radius")
        }
    };
    match built {
        Ok(o) => Some(o),
        Err(e) => {
            v.push(format!("{field}/{at}"), e.to_string());
            None
        }
    }
}

/// A point, or exactly N points (steps 1..N) for a plan of horizon N.
pub fn reference(
    v: &mut Violations,
    r: &ReferenceJson,
    horizon: Option<usize>,
) -> Option<Reference> {
    let bound = limits::MAX_COORDINATE;
    match r {
        ReferenceJson::Point(p) => v.vector::<2>("/reference", p, bound).map(Reference::Point),
        ReferenceJson::PerStep(list) => {
            if let Some(n) = horizon {
                if list.len() != n {
                    v.push(
                        "/reference",
                        format!(
                            "must be one point [x, y] or one point per predicted step \
                             (N = {n}), got {} points",
                            list.len()
                        ),
                    );
                    return None;
                }
            }
            points(v, "/reference", list).map(Reference::PerStep)
        }
    }
}

/// 1 to [`MAX_WAYPOINTS`] waypoints, a positive switch radius and, optionally, a speed in
/// (0, [`MAX_PATH_SPEED`]].
pub fn path(v: &mut Violations, p: &PathJson) -> Option<Path> {
    let n = p.waypoints.len();
    if n == 0 || n > MAX_WAYPOINTS {
        v.push(
            "/path/waypoints",
            format!("must have between 1 and {MAX_WAYPOINTS} waypoints, got {n}"),
        );
        return None;
    }
    let points = points(v, "/path/waypoints", &p.waypoints);
    let radius = v.positive(
        "/path/switch_radius",
        p.switch_radius.unwrap_or(DEFAULT_SWITCH_RADIUS),
        limits::MAX_COORDINATE,
    );
    let speed = match p.speed {
        Some(speed) => Some(v.positive("/path/speed", speed, MAX_PATH_SPEED)?),
        None => None,
    };
    Some(Path {
        waypoints: points?,
        switch_radius: radius?,
        speed,
    })
}

/// Points [x, y] within the coordinate limit, each violation named `{field}/i`; `None` if
/// any is bad (all of them are checked).
fn points(v: &mut Violations, field: &str, list: &[Vec<f64>]) -> Option<Vec<[f64; 2]>> {
    let checked: Vec<Option<[f64; 2]>> = list
        .iter()
        .enumerate()
        .map(|(i, p)| v.vector::<2>(&format!("{field}/{i}"), p, limits::MAX_COORDINATE))
        .collect();
    checked.into_iter().collect()
}

/// A start set that already touches an obstacle (at the start time) is refused, naming the
/// obstacle: no plan can make it safe.
pub fn start_clear(v: &mut Violations, world: &World, time: f64, start: &Zonotope) {
    let clearances = world.obstacle_clearances(time, start);
    for (i, (o, d)) in world.obstacles.iter().zip(clearances).enumerate() {
        if d <= 0.0 {
            v.push(
                format!("/obstacles/{i}"),
                format!(
                    "the start set touches this {} at time {time} s (signed distance {d:.6} m): \
                     no plan can keep it clear",
                    o.kind()
                ),
            );
        }
    }
}
