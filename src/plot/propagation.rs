//! The §5.2 figure (thesis Fig. 5.4): the initial position set, the exact end positions of
//! sampled starts, each ω value's set T and, for an ω interval, the sound envelope.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::geometry::{polygon_contains, Bounds, Point};
use super::sets::{sets_svg, LabelledPoints, LabelledPolygon, SetsFigureOptions};
use super::style::{PolygonStyle, Rgb};
use super::{Figure, PlotError};
use crate::core::propagation::{AngularVelocity, Model, Propagation, PropagationRequest};
use crate::core::unicycle::{flow, Input, State};

const SET_COLOURS: [Rgb; 4] = [Rgb::BLUE, Rgb::ORANGE, Rgb::GREEN, Rgb::PURPLE];

/// Exact end positions of `count` starts drawn uniformly in the initial polygon, the heading
/// interval and the ω interval (seeded): the "white sets" of Fig. 5.4 as points.
pub fn exact_end_positions(
    req: &PropagationRequest,
    initial: &[Point],
    count: usize,
    seed: u64,
) -> Vec<Point> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut bounds = Bounds::default();
    bounds.include_all(initial);
    if bounds.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = (bounds.min, bounds.max);
    let (w_lo, w_hi) = match req.angular_velocity {
        AngularVelocity::Value(w) => (w, w),
        AngularVelocity::Interval { min, max, .. } => (min, max),
    };
    let d = req.heading_deviation;
    let mut out = Vec::with_capacity(count);
    // Rejection sampling in the bounding box; bounded tries so a sliver cannot hang it.
    for _ in 0..count.saturating_mul(20) {
        if out.len() == count {
            break;
        }
        let p = [
            lo[0] + (hi[0] - lo[0]) * rng.random::<f64>(),
            lo[1] + (hi[1] - lo[1]) * rng.random::<f64>(),
        ];
        if initial.len() >= 3 && !polygon_contains(initial, p) {
            continue;
        }
        let theta = req.heading_nominal + d * (2.0 * rng.random::<f64>() - 1.0);
        let w = w_lo + (w_hi - w_lo) * rng.random::<f64>();
        let x = flow(
            &State::new(p[0], p[1], theta),
            &Input::new(req.speed, w),
            req.step,
        );
        out.push([x[0], x[1]]);
    }
    out
}

/// Draws Fig. 5.4 for one propagation: `initial` is the outer polygon of the position set.
///
/// # Errors
/// As [`sets_svg`].
pub fn propagation_svg(
    req: &PropagationRequest,
    out: &Propagation,
    initial: &[Point],
    samples: &[Point],
) -> Result<Figure, PlotError> {
    let mut polygons = vec![LabelledPolygon {
        label: "initial position set Z".into(),
        vertices: initial.to_vec(),
        style: PolygonStyle::outline(Rgb::BLACK, 2),
    }];
    for (i, s) in out.sets.iter().enumerate() {
        polygons.push(LabelledPolygon {
            label: format!("T for ω = {:.4} rad/s", s.angular_velocity[0]),
            vertices: s.polygon.clone(),
            style: if out.envelope.is_none() {
                PolygonStyle::filled(Rgb::RED)
            } else {
                PolygonStyle::outline(SET_COLOURS[i % SET_COLOURS.len()], 1)
            },
        });
    }
    if let Some(e) = &out.envelope {
        polygons.push(LabelledPolygon {
            label: format!(
                "envelope for ω ∈ [{:.4}, {:.4}] rad/s",
                e.angular_velocity[0], e.angular_velocity[1]
            ),
            vertices: e.polygon.clone(),
            style: PolygonStyle::filled(Rgb::RED),
        });
    }
    let points = if samples.is_empty() {
        Vec::new()
    } else {
        vec![LabelledPoints {
            label: "exact end positions (samples)".into(),
            points: samples.to_vec(),
            colour: Rgb::GREY,
            radius: 1,
        }]
    };
    let model = match req.model {
        Model::Exact => "exact displacement",
        Model::Thesis => "model (5.19)",
    };
    let title = format!(
        "§5.2 set propagation: h = {} s, v = {} m/s, θ ∈ [{:.3}, {:.3}] rad, {model}",
        req.step,
        req.speed,
        req.heading_nominal - req.heading_deviation,
        req.heading_nominal + req.heading_deviation
    );
    sets_svg(&title, &polygons, &points, &SetsFigureOptions::default())
}
