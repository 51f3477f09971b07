//! `config.footprint` (docs/footprint.md): the vehicle's body, validated.

use crate::api::json::FootprintJson;
use crate::core::footprint::Footprint;
use crate::core::world::{Obstacle, Shape};

use super::validate::Violations;

/// The largest reach (m) of a footprint from the reference point.
pub const MAX_FOOTPRINT_REACH: f64 = 100.0;
/// The most vertices of a polygon footprint.
pub const MAX_FOOTPRINT_VERTICES: usize = 32;

/// A disc of positive radius, or a convex polygon of 3 to [`MAX_FOOTPRINT_VERTICES`]
/// vertices (either orientation, stored counter-clockwise) within [`MAX_FOOTPRINT_REACH`] of
/// the reference point; `point` is the default. Each fault names its field.
pub fn footprint(v: &mut Violations, field: &str, f: &FootprintJson) -> Option<Footprint> {
    let stray = |v: &mut Violations, name: &str, given: bool| {
        if given {
            v.push(
                format!("{field}/{name}"),
                format!("a {} footprint has no {name}", f.kind),
            );
        }
        !given
    };
    match f.kind.as_str() {
        "point" => (stray(v, "radius", f.radius.is_some())
            & stray(v, "vertices", f.vertices.is_some()))
        .then_some(Footprint::Point),
        "disc" => {
            let ok = stray(v, "vertices", f.vertices.is_some());
            let Some(r) = f.radius else {
                v.push(
                    format!("{field}/radius"),
                    "a disc footprint needs a radius (m)",
                );
                return None;
            };
            let radius = v.positive(&format!("{field}/radius"), r, MAX_FOOTPRINT_REACH)?;
            ok.then_some(Footprint::Disc { radius })
        }
        "polygon" => polygon(v, field, f),
        other => {
            v.push(
                format!("{field}/kind"),
                format!("unknown footprint kind {other:?}; known: point, disc, polygon"),
            );
            None
        }
    }
}

fn polygon(v: &mut Violations, field: &str, f: &FootprintJson) -> Option<Footprint> {
    let at = format!("{field}/vertices");
    if f.radius.is_some() {
        v.push(
            format!("{field}/radius"),
            "a polygon footprint has no radius",
        );
        return None;
    }
    let Some(list) = &f.vertices else {
        v.push(
            &at,
            "a polygon footprint needs vertices [[x, y], ...] (m, body frame)",
        );
        return None;
    };
    if !(3..=MAX_FOOTPRINT_VERTICES).contains(&list.len()) {
        v.push(
            &at,
            format!(
                "a footprint polygon needs 3 to {MAX_FOOTPRINT_VERTICES} vertices, got {}",
                list.len()
            ),
        );
        return None;
    }
    let points: Option<Vec<[f64; 2]>> = list
        .iter()
        .enumerate()
        .map(|(i, p)| v.vector::<2>(&format!("{at}/{i}"), p, MAX_FOOTPRINT_REACH))
        .collect();
    // The obstacles' polygon check: convex, simple, no repeated or collinear vertices.
    match Obstacle::polygon(&points?, [0.0, 0.0]) {
        Ok(o) => match o.shape() {
            Shape::Polygon { vertices } => Some(Footprint::Polygon {
                vertices: vertices.clone(),
            }),
            _ => None,
        },
        Err(e) => {
            v.push(&at, format!("not a convex footprint: {e}"));
            None
        }
    }
}
