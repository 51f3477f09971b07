//! Closed intervals and the exact maxima of |sin|, |cos| over them, needed by the
//! element-wise maxima of the Hessians (5.55)/(5.56). Exact means: the endpoints and every
//! interior critical point are examined, never a sample or a numerical optimiser.

use std::f64::consts::{FRAC_PI_2, PI};

/// A closed interval [lo, hi] with lo ≤ hi.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    /// The whole line: the range of a component no bound reads.
    pub const WHOLE: Self = Self {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// # Panics
    /// If lo > hi or either is NaN (a programming error in the core).
    pub fn new(lo: f64, hi: f64) -> Self {
        assert!(lo <= hi, "interval [{lo}, {hi}] is empty or NaN");
        Self { lo, hi }
    }

    pub fn point(x: f64) -> Self {
        Self { lo: x, hi: x }
    }

    /// c + [−r, r].
    pub fn centered(c: f64, r: f64) -> Self {
        Self::new(c - r, c + r)
    }

    /// The smallest interval containing both.
    pub fn hull(&self, other: &Self) -> Self {
        Self {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// Minkowski sum [a, b] + [c, d] = [a + c, b + d].
    pub fn add(&self, other: &Self) -> Self {
        Self {
            lo: self.lo + other.lo,
            hi: self.hi + other.hi,
        }
    }

    pub fn shift(&self, t: f64) -> Self {
        Self {
            lo: self.lo + t,
            hi: self.hi + t,
        }
    }

    /// max |x| over the interval.
    pub fn mag(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// max |x − p| over the interval.
    pub fn max_distance_from(&self, p: f64) -> f64 {
        (self.lo - p).abs().max((self.hi - p).abs())
    }

    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }
}

/// Whether some point offset + kπ (k integer) lies in the interval.
fn contains_shifted_multiple_of_pi(iv: &Interval, offset: f64) -> bool {
    if iv.width() >= PI {
        return true;
    }
    let k = ((iv.lo - offset) / PI).ceil();
    // Check the neighbours too: the division can round across an integer.
    [k - 1.0, k, k + 1.0]
        .iter()
        .any(|&k| iv.contains(offset + k * PI))
}

/// max |cos θ| for θ in the interval: 1 if it contains a multiple of π, else the larger
/// endpoint value (|cos| is monotone between its critical points).
pub fn max_abs_cos(iv: &Interval) -> f64 {
    let peak = contains_shifted_multiple_of_pi(iv, 0.0);
    peak_or_endpoints(peak, || (iv.lo.cos(), iv.hi.cos()))
}

/// max |sin θ| for θ in the interval: 1 if it contains π/2 + kπ, else the larger endpoint.
pub fn max_abs_sin(iv: &Interval) -> f64 {
    let peak = contains_shifted_multiple_of_pi(iv, FRAC_PI_2);
    peak_or_endpoints(peak, || (iv.lo.sin(), iv.hi.sin()))
}

/// (max |cos θ|, max |sin θ|) over the interval, as [`max_abs_cos`] and [`max_abs_sin`]
/// give them, from one sine-cosine pair per endpoint (half the calls of the two apart).
pub fn max_abs_cos_sin(iv: &Interval) -> (f64, f64) {
    let cos_peak = contains_shifted_multiple_of_pi(iv, 0.0);
    let sin_peak = contains_shifted_multiple_of_pi(iv, FRAC_PI_2);
    if cos_peak && sin_peak {
        return (1.0, 1.0);
    }
    // Both endpoints' sine and cosine are used on every path, so that each pair stays one
    // call (the compiler fuses a sine and cosine of one argument only when both are used).
    let ((s_lo, c_lo), (s_hi, c_hi)) = (iv.lo.sin_cos(), iv.hi.sin_cos());
    let (c, s) = (c_lo.abs().max(c_hi.abs()), s_lo.abs().max(s_hi.abs()));
    (
        if cos_peak { 1.0 } else { c },
        if sin_peak { 1.0 } else { s },
    )
}

/// 1 at a peak of |f| inside the interval, else the larger |f| of the two endpoints
/// (`at_ends`, evaluated only then): |sin| and |cos| are monotone between their peaks.
fn peak_or_endpoints(peak: bool, at_ends: impl FnOnce() -> (f64, f64)) -> f64 {
    if peak {
        1.0
    } else {
        let (lo, hi) = at_ends();
        lo.abs().max(hi.abs())
    }
}

/// max |v cos θ| over the box v ∈ V, θ ∈ Θ: the variables are independent, so the
/// maximum of the product of absolute values is the product of the maxima.
pub fn max_abs_v_cos(v: &Interval, theta: &Interval) -> f64 {
    v.mag() * max_abs_cos(theta)
}

/// max |v sin θ| over the box v ∈ V, θ ∈ Θ.
pub fn max_abs_v_sin(v: &Interval, theta: &Interval) -> f64 {
    v.mag() * max_abs_sin(theta)
}
