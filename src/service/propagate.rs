//! `POST /v1/propagate`: the wire request of the §5.2 algorithm checked field by field and
//! turned into a [`PropagationRequest`] (the answer is rendered by `api::render::propagation`).

use nalgebra::{DMatrix, DVector};

use super::validate::{limits, Violations};
use crate::api::json::{
    BlockJson, CcgJson, ConstraintsJson, PropagateRequestJson, PropagationInputJson,
};
use crate::api::FieldViolation;
use crate::core::ccg::{Block, Ccg, Norm};
use crate::core::propagation::{
    AngularVelocity, Model, PropagationError, PropagationRequest, MIN_DIRECTIONS,
};

/// Sizes a propagate request may have. Each outer polygon costs one conic solve per
/// direction, so directions × (ω samples + envelope) is bounded too.
pub mod propagate_limits {
    pub const MAX_GENERATORS: usize = 64;
    pub const MAX_CONSTRAINTS: usize = 64;
    pub const MAX_BLOCKS: usize = 64;
    pub const MAX_DIRECTIONS: u64 = 1024;
    pub const DEFAULT_DIRECTIONS: u64 = 256;
    pub const MAX_SAMPLES: u64 = 16;
    pub const DEFAULT_SAMPLES: u64 = 3;
    /// directions × (number of sets) at most this.
    pub const MAX_SOLVES: u64 = 8192;
    /// With constraints on the position set each direction of each set is one conic solve
    /// (milliseconds for a large set): directions × sets at most this then.
    pub const MAX_CONIC_SOLVES: u64 = 512;
    pub const MAX_SPEED: f64 = 100.0;
    pub const MAX_ANGULAR_VELOCITY: f64 = 100.0;
}

use propagate_limits as pl;

/// A checked propagate request.
#[derive(Debug, Clone)]
pub struct PropagateRequest {
    pub core: PropagationRequest,
}

impl TryFrom<PropagateRequestJson> for PropagateRequest {
    type Error = super::request::InvalidRequest;

    fn try_from(r: PropagateRequestJson) -> Result<Self, Self::Error> {
        let mut v = Violations::default();
        let set = ccg2(&mut v, "/position_set", &r.position_set);
        let nominal = v.number(
            "/heading/nominal",
            r.heading.nominal,
            -limits::MAX_ANGLE,
            limits::MAX_ANGLE,
        );
        let deviation = v.number(
            "/heading/deviation",
            r.heading.deviation,
            0.0,
            std::f64::consts::PI,
        );
        let step = v.number("/step", r.step, limits::MIN_STEP, limits::MAX_STEP);
        let (speed, angular_velocity, sets) = match &r.input {
            PropagationInputJson::Known(u) => {
                let u = v.vector::<2>("/input", u, pl::MAX_SPEED.max(pl::MAX_ANGULAR_VELOCITY));
                let speed = u.and_then(|u| v.number("/input/0", u[0], 0.0, pl::MAX_SPEED));
                (speed, u.map(|u| AngularVelocity::Value(u[1])), Some(1))
            }
            PropagationInputJson::Uncertain(u) => {
                let speed = v.number("/input/speed", u.speed, 0.0, pl::MAX_SPEED);
                let range = v.vector::<2>(
                    "/input/angular_velocity",
                    &u.angular_velocity,
                    pl::MAX_ANGULAR_VELOCITY,
                );
                if let Some([lo, hi]) = range {
                    if lo > hi {
                        v.push(
                            "/input/angular_velocity",
                            format!("must be [min, max] with min <= max, got [{lo}, {hi}]"),
                        );
                    }
                }
                let samples = u.samples.unwrap_or(pl::DEFAULT_SAMPLES);
                let samples_ok = (2..=pl::MAX_SAMPLES).contains(&samples);
                if !samples_ok {
                    v.push(
                        "/input/samples",
                        format!(
                            "must be between 2 and {} (both ends are sampled), got {samples}",
                            pl::MAX_SAMPLES
                        ),
                    );
                }
                let av = range.map(|[min, max]| AngularVelocity::Interval {
                    min,
                    max,
                    samples: samples as usize,
                });
                (
                    speed,
                    av.filter(|_| samples_ok),
                    samples_ok.then_some(samples + 1),
                )
            }
        };
        let model = match r.model.as_deref() {
            None | Some("exact") => Some(Model::Exact),
            Some("thesis") => Some(Model::Thesis),
            Some(other) => {
                v.push("/model", format!("must be exact or thesis; got {other:?}"));
                None
            }
        };
        let directions = r.directions.unwrap_or(pl::DEFAULT_DIRECTIONS);
        if directions < MIN_DIRECTIONS as u64 || directions > pl::MAX_DIRECTIONS {
            v.push(
                "/directions",
                format!(
                    "must be between {MIN_DIRECTIONS} and {}, got {directions}",
                    pl::MAX_DIRECTIONS
                ),
            );
        } else if let Some(sets) = sets {
            let constrained = r
                .position_set
                .constraints
                .as_ref()
                .is_some_and(|k| !k.matrix.is_empty());
            let max = if constrained {
                pl::MAX_CONIC_SOLVES
            } else {
                pl::MAX_SOLVES
            };
            if directions * sets > max {
                v.push(
                    "/directions",
                    format!(
                        "directions × sets ({directions} × {sets}) must be at most {max} support evaluations{}",
                        if constrained { " for a position set with constraints" } else { "" }
                    ),
                );
            }
        }
        let value = match (
            set,
            nominal,
            deviation,
            step,
            speed,
            angular_velocity,
            model,
        ) {
            (
                Some(set),
                Some(nominal),
                Some(deviation),
                Some(step),
                Some(speed),
                Some(av),
                Some(model),
            ) => Some(PropagateRequest {
                core: PropagationRequest {
                    position_set: set,
                    heading_nominal: nominal,
                    heading_deviation: deviation,
                    speed,
                    angular_velocity: av,
                    step,
                    model,
                    directions: directions as usize,
                },
            }),
            _ => None,
        };
        super::request::finish(v, value)
    }
}

/// A 2-D CCG: dimensions agree, entries finite and bounded, blocks cover the generators.
fn ccg2(v: &mut Violations, field: &str, c: &CcgJson) -> Option<Ccg> {
    let before = v.len();
    let center = v.vector::<2>(
        &format!("{field}/center"),
        &c.center,
        limits::MAX_COORDINATE,
    );
    let n_g = c.generators.len();
    let (generators, max) = (format!("{field}/generators"), pl::MAX_GENERATORS);
    if !v.at_most(generators, "generators", n_g, max) {
        return None;
    }
    let mut g = DMatrix::zeros(2, n_g);
    for (j, col) in c.generators.iter().enumerate() {
        if let Some(col) = v.vector::<2>(
            &format!("{field}/generators/{j}"),
            col,
            limits::MAX_GENERATOR_ENTRY,
        ) {
            g[(0, j)] = col[0];
            g[(1, j)] = col[1];
        }
    }
    let (a, b) = match &c.constraints {
        None => (DMatrix::zeros(0, n_g), DVector::zeros(0)),
        Some(k) => constraints(v, &format!("{field}/constraints"), k, n_g)?,
    };
    let blocks = match &c.blocks {
        None => vec![Block {
            norm: Norm::Inf,
            size: n_g,
        }],
        Some(list) => blocks(v, &format!("{field}/blocks"), list, n_g)?,
    };
    if v.len() > before {
        return None;
    }
    let center = DVector::from_column_slice(&center?);
    match Ccg::new(center, g, a, b, blocks) {
        Ok(set) => Some(set),
        Err(e) => {
            v.push(field, e.to_string());
            None
        }
    }
}

fn constraints(
    v: &mut Violations,
    field: &str,
    k: &ConstraintsJson,
    n_g: usize,
) -> Option<(DMatrix<f64>, DVector<f64>)> {
    let rows = k.matrix.len();
    let (matrix, max) = (format!("{field}/matrix"), pl::MAX_CONSTRAINTS);
    if !v.at_most(matrix, "constraints", rows, max) {
        return None;
    }
    if k.vector.len() != rows {
        v.push(
            format!("{field}/vector"),
            format!(
                "must have one entry per matrix row ({rows}), got {}",
                k.vector.len()
            ),
        );
        return None;
    }
    let mut a = DMatrix::zeros(rows, n_g);
    let mut ok = true;
    for (i, row) in k.matrix.iter().enumerate() {
        if row.len() != n_g {
            v.push(
                format!("{field}/matrix/{i}"),
                format!(
                    "must have one entry per generator ({n_g}), got {}",
                    row.len()
                ),
            );
            ok = false;
            continue;
        }
        for (j, x) in row.iter().enumerate() {
            match v.number(
                &format!("{field}/matrix/{i}/{j}"),
                *x,
                -limits::MAX_GENERATOR_ENTRY,
                limits::MAX_GENERATOR_ENTRY,
            ) {
                Some(x) => a[(i, j)] = x,
                None => ok = false,
            }
        }
    }
    let mut b = DVector::zeros(rows);
    for (i, x) in k.vector.iter().enumerate() {
        match v.number(
            &format!("{field}/vector/{i}"),
            *x,
            -limits::MAX_COORDINATE,
            limits::MAX_COORDINATE,
        ) {
            Some(x) => b[i] = x,
            None => ok = false,
        }
    }
    ok.then_some((a, b))
}

fn blocks(v: &mut Violations, field: &str, list: &[BlockJson], n_g: usize) -> Option<Vec<Block>> {
    if !v.at_most(field, "blocks", list.len(), pl::MAX_BLOCKS) {
        return None;
    }
    let mut out = Vec::with_capacity(list.len());
    let mut total = 0u64;
    let mut ok = true;
    for (i, b) in list.iter().enumerate() {
        let norm = match b.norm.as_str() {
            "inf" => Some(Norm::Inf),
            "2" => Some(Norm::Two),
            other => {
                v.push(
                    format!("{field}/{i}/norm"),
                    format!("must be \"inf\" or \"2\"; got {other:?}"),
                );
                None
            }
        };
        if b.size == 0 {
            v.push(format!("{field}/{i}/size"), "must be at least 1");
            ok = false;
        }
        total = total.saturating_add(b.size);
        match norm {
            Some(norm) if ok => out.push(Block {
                norm,
                size: b.size as usize,
            }),
            _ => ok = false,
        }
    }
    if ok && total != n_g as u64 {
        v.push(
            field,
            format!("block sizes must add up to the {n_g} generators, got {total}"),
        );
        ok = false;
    }
    ok.then_some(out)
}

/// A core error after validation (e.g. a solver failure) as one field violation.
pub fn core_violation(e: &PropagationError) -> FieldViolation {
    match e {
        PropagationError::Invalid { field, message } => FieldViolation {
            field: format!("/{}", field.replace('.', "/")),
            message: message.clone(),
        },
        PropagationError::Ccg(e) => FieldViolation {
            field: "/position_set".into(),
            message: e.to_string(),
        },
    }
}
