//! Field validation at the boundary: every number finite and within stated limits, every
//! violation named by its JSON pointer (RFC 6901) so both transports can report it.

use crate::api::FieldViolation;

/// Sizes and magnitudes the service accepts. Each error message states the limit.
pub mod limits {
    /// Largest MPC horizon N.
    pub const MAX_HORIZON: u64 = 64;
    /// Steps of h in the passive-safety failure horizon T.
    pub const MAX_PASSIVE_STEPS: u64 = 64;
    /// QP rows of passive safety (each is dense over the inputs of its step and before).
    pub const MAX_PASSIVE_ROWS: usize = 5_000;
    /// Largest number of generators of a state or measurement zonotope.
    pub const MAX_GENERATORS: usize = 64;
    /// Largest number of closed-loop steps K = round(duration / step).
    pub const MAX_STEPS: usize = 10_000;
    /// Step h range (s).
    pub const MIN_STEP: f64 = 1e-4;
    pub const MAX_STEP: f64 = 1.0;
    /// Largest |coordinate| of positions, references and walls below "no wall" (m).
    pub const MAX_COORDINATE: f64 = 1e6;
    /// Largest start time of a plan request (s).
    pub const MAX_TIME: f64 = 1e6;
    /// Largest |θ| (rad).
    pub const MAX_ANGLE: f64 = 1e3;
    /// Largest |generator entry| (m or rad).
    pub const MAX_GENERATOR_ENTRY: f64 = 1e3;
    /// Largest input limit or |operating input| (m/s, rad/s).
    pub const MAX_INPUT: f64 = 100.0;
    /// Largest cost weight.
    pub const MAX_WEIGHT: f64 = 1e12;
    /// Largest request body (bytes) for REST and gRPC.
    pub const MAX_BODY_BYTES: usize = 1 << 20;
}

/// Collects violations while a request is converted.
#[derive(Debug, Default)]
pub struct Violations(Vec<FieldViolation>);

impl Violations {
    pub fn push(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.0.push(FieldViolation {
            field: field.into(),
            message: message.into(),
        });
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn into_vec(self) -> Vec<FieldViolation> {
        self.0
    }

    /// `got` items of `noun` within the limit `max`; records "at most {max} {noun} are
    /// allowed, got {got}" and returns `false` otherwise.
    pub fn at_most(
        &mut self,
        field: impl Into<String>,
        noun: &str,
        got: usize,
        max: usize,
    ) -> bool {
        let ok = got <= max;
        if !ok {
            self.push(
                field,
                format!("at most {max} {noun} are allowed, got {got}"),
            );
        }
        ok
    }

    /// A finite number in [lo, hi]; records a violation and returns `None` otherwise.
    pub fn number(&mut self, field: &str, v: f64, lo: f64, hi: f64) -> Option<f64> {
        if !v.is_finite() {
            self.push(field, "must be a finite number");
            None
        } else if v < lo || v > hi {
            self.push(field, format!("must be between {lo} and {hi}, got {v}"));
            None
        } else {
            Some(v)
        }
    }

    /// A finite number in (0, hi].
    pub fn positive(&mut self, field: &str, v: f64, hi: f64) -> Option<f64> {
        if !v.is_finite() {
            self.push(field, "must be a finite number");
            None
        } else if v <= 0.0 || v > hi {
            self.push(field, format!("must be > 0 and at most {hi}, got {v}"));
            None
        } else {
            Some(v)
        }
    }

    /// A vector of exactly `len` numbers, each in [−bound, bound].
    pub fn vector<const N: usize>(
        &mut self,
        field: &str,
        v: &[f64],
        bound: f64,
    ) -> Option<[f64; N]> {
        if v.len() != N {
            self.push(
                field,
                format!("must have exactly {N} entries, got {}", v.len()),
            );
            return None;
        }
        let mut out = [0.0; N];
        let mut ok = true;
        for (i, x) in v.iter().enumerate() {
            match self.number(&format!("{field}/{i}"), *x, -bound, bound) {
                Some(x) => out[i] = x,
                None => ok = false,
            }
        }
        ok.then_some(out)
    }
}
