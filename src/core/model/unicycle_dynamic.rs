//! The dynamic unicycle (docs/unicycle-dynamic.md, (D1)): state z = (x, y, θ, v, ω)
//! (m, m, rad, m/s, rad/s), input u = (a, α) (m/s², rad/s²) held over a step of h seconds.
//!
//! θ, v and ω have closed forms (D2); x and y are integrals without one (D3), computed by a
//! Taylor model on substeps (D4)–(D8) that also bounds its own error. The Jacobians of the
//! flow (D9)–(D10) and the Lagrange remainder of its linearisation over a box (D11)–(D12) are
//! what a planner linearising this model along a nominal plan needs.
//!
//! Out of scope: non-finite states, inputs or steps, and h < 0. For those the point values
//! are NaN and every bound is infinite (never a panic); a finite input whose arithmetic
//! overflows gets infinite bounds too.
//!
//! ## Memory allocation
//! None: every buffer is a fixed-size array or `SMatrix`.

use nalgebra::{SMatrix, SVector, Vector2};

use super::{Boxes, Model};
use crate::core::interval::{max_abs_cos_sin, Interval};

/// (x, y, θ, v, ω): m, m, rad, m/s, rad/s.
pub type DynState = SVector<f64, 5>;
/// (a, α): m/s², rad/s².
pub type DynInput = Vector2<f64>;

/// The Taylor order K of [`flow`] and [`flow_enclosure`]: with [`SUBSTEP_TURN`] and
/// [`SUBSTEP_SPIN`] the truncation remainder (D7) is below 1e-16 m a substep in the range of
/// docs/unicycle-dynamic.md (6e-17 at worst on a grid over it), far below the rounding bound (D8).
pub const DEFAULT_ORDER: usize = 16;
/// The largest order [`flow_enclosure_with`] takes (a larger one is clamped to it).
pub const MAX_ORDER: usize = 32;
/// The automatic substep count keeps τ Ω ≤ this on every substep, Ω the largest |ω| (D4).
pub const SUBSTEP_TURN: f64 = 0.5;
/// ... and τ² |α| ≤ this: the α part of the majorant (D7) decays only like 1/(k/2)!, so it
/// needs the shorter substeps.
pub const SUBSTEP_SPIN: f64 = 0.1;
/// The most substeps of one step (the count is clamped to it; the bounds only widen).
pub const MAX_SUBSTEPS: usize = 1024;
/// Pieces of [0, h] over which the second derivatives are bounded (D12).
pub const REMAINDER_PIECES: usize = 8;

/// The unit roundoff of f64, u = 2⁻⁵³.
const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;
/// Relative and absolute inflation of the enclosure's half-widths (D8): the relative part
/// covers the second-order rounding terms the first-order analysis drops and the rounding of
/// the half-width's own evaluation, the absolute part underflow.
const WIDTH_REL: f64 = 1e-9;
const WIDTH_ABS: f64 = 1e-300;
/// Inflation of the remainder bound (D12), as the unicycle's (`model::unicycle`).
const INFLATION_REL: f64 = 1e-9;
const INFLATION_ABS: f64 = 1e-12;
/// Below this h every step is one substep: h/n stays a normal number, which the exactness of
/// the substep lengths (D4) relies on.
const ONE_SUBSTEP_BELOW: f64 = 1e-280;
/// The moments ∫ σ^l cos θ, l = 0..3, that the flow and its Jacobians need (D6), (D9).
const MOMENTS: usize = 4;

/// docs/unicycle-dynamic.md (D1): ż = (v cos θ, v sin θ, ω, a, α).
pub fn dynamics(z: &DynState, u: &DynInput) -> DynState {
    let (s, c) = z[2].sin_cos();
    DynState::new(z[3] * c, z[3] * s, z[4], u[0], u[1])
}

/// The Taylor model's settings: the order K and the substep count (automatic when `None`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaylorSettings {
    /// K of (D5)–(D7), clamped to 1..=[`MAX_ORDER`].
    pub order: usize,
    /// n of (D4), clamped to 1..=[`MAX_SUBSTEPS`]; `None` for the count of (D4).
    pub substeps: Option<usize>,
}

impl Default for TaylorSettings {
    fn default() -> Self {
        Self {
            order: DEFAULT_ORDER,
            substeps: None,
        }
    }
}

/// The exact flow φ(z0, u, h) after h seconds of constant u, docs/unicycle-dynamic.md (D2),
/// (D3), by the Taylor model (D4)–(D6): the value of [`flow_enclosure`], within its
/// half-widths (below 1e-13 in the stated range).
pub fn flow(x0: &DynState, u: &DynInput, h: f64) -> DynState {
    flow_enclosure(x0, u, h).0
}

/// The flow with rigorous half-widths w: the exact φ(z0, u, h) lies in [value − w, value + w]
/// componentwise, docs/unicycle-dynamic.md (D2), (D4)–(D8). Below 1e-12 for h ≤ 0.5 s, |v| ≤ 3, |ω| ≤ 3, |a| ≤ 3,
/// |α| ≤ 5 (measured: docs/unicycle-dynamic.md, "What is measured"); wider, still rigorous,
/// beyond. Rests on the platform's sine and cosine being within 1 ulp (D8).
pub fn flow_enclosure(x0: &DynState, u: &DynInput, h: f64) -> (DynState, [f64; 5]) {
    flow_enclosure_with(x0, u, h, TaylorSettings::default())
}

/// [`flow_enclosure`] with a chosen order and substep count (a low order gives wide but
/// still rigorous bounds: the tests use it to check that the remainder (D7) is not vacuous).
pub fn flow_enclosure_with(
    x0: &DynState,
    u: &DynInput,
    h: f64,
    settings: TaylorSettings,
) -> (DynState, [f64; 5]) {
    let run = integrate(x0, u, h, settings);
    (run.value, run.widths)
}

/// φ(z0, u, h) with A = ∂φ/∂z0 (5×5) and B = ∂φ/∂(a, α) (5×2) at the point,
/// docs/unicycle-dynamic.md (D9)–(D10).
/// The value is [`flow`]'s, bit for bit.
pub fn flow_and_jacobians(
    x0: &DynState,
    u: &DynInput,
    h: f64,
) -> (DynState, SMatrix<f64, 5, 5>, SMatrix<f64, 5, 2>) {
    let run = integrate(x0, u, h, TaylorSettings::default());
    let (v0, a) = (x0[3], u[0]);
    let (ic, is) = (run.cos_moments, run.sin_moments);
    // Eq. (D9).
    let mut jac_z = SMatrix::<f64, 5, 5>::identity();
    jac_z[(0, 2)] = -(v0 * is[0] + a * is[1]);
    jac_z[(0, 3)] = ic[0];
    jac_z[(0, 4)] = -(v0 * is[1] + a * is[2]);
    jac_z[(1, 2)] = v0 * ic[0] + a * ic[1];
    jac_z[(1, 3)] = is[0];
    jac_z[(1, 4)] = v0 * ic[1] + a * ic[2];
    jac_z[(2, 4)] = h;
    let mut jac_u = SMatrix::<f64, 5, 2>::zeros();
    jac_u[(0, 0)] = ic[1];
    jac_u[(0, 1)] = -0.5 * (v0 * is[2] + a * is[3]);
    jac_u[(1, 0)] = is[1];
    jac_u[(1, 1)] = 0.5 * (v0 * ic[2] + a * ic[3]);
    jac_u[(2, 1)] = 0.5 * h * h;
    jac_u[(3, 0)] = h;
    jac_u[(4, 1)] = h;
    (run.value, jac_z, jac_u)
}

/// What one run of the Taylor model over [0, h] gives.
struct Integration {
    value: DynState,
    widths: [f64; 5],
    /// I_j = ∫₀ʰ s^j cos θ(s) ds, j = 0..3 (D10).
    cos_moments: [f64; MOMENTS],
    /// I_j = ∫₀ʰ s^j sin θ(s) ds.
    sin_moments: [f64; MOMENTS],
}

fn all_finite(x0: &DynState, u: &DynInput, h: f64) -> bool {
    x0.iter().chain(u.iter()).all(|v| v.is_finite()) && h.is_finite()
}

/// The substep count of (D4): τ Ω ≤ [`SUBSTEP_TURN`] with Ω the largest |ω| of the step,
/// and τ² |α| ≤ [`SUBSTEP_SPIN`].
fn automatic_substeps(w0: f64, alpha: f64, h: f64) -> usize {
    let omega = w0.abs().max((w0 + alpha * h).abs());
    let n = (h * omega / SUBSTEP_TURN)
        .max(h * (alpha.abs() / SUBSTEP_SPIN).sqrt())
        .ceil();
    // A NaN count (out of scope anyway) saturates to 0, then 1.
    (n as usize).clamp(1, MAX_SUBSTEPS)
}

/// The Taylor model of (D4)–(D8) over [0, h], with the moments of (D10) on the way.
fn integrate(x0: &DynState, u: &DynInput, h: f64, settings: TaylorSettings) -> Integration {
    let (th0, v0, w0) = (x0[2], x0[3], x0[4]);
    let (a, alpha) = (u[0], u[1]);
    if !all_finite(x0, u, h) || h < 0.0 {
        return Integration {
            value: DynState::repeat(f64::NAN),
            widths: [f64::INFINITY; 5],
            cos_moments: [f64::NAN; MOMENTS],
            sin_moments: [f64::NAN; MOMENTS],
        };
    }
    let order = settings.order.clamp(1, MAX_ORDER);
    let n = if h < ONE_SUBSTEP_BELOW {
        1
    } else {
        settings
            .substeps
            .unwrap_or_else(|| automatic_substeps(w0, alpha, h))
            .clamp(1, MAX_SUBSTEPS)
    };
    let uround = UNIT_ROUNDOFF;
    let mut dx = [0.0; 2];
    let mut magnitude = [0.0; 2];
    let mut width = [0.0; 2];
    let mut ic = [0.0; MOMENTS];
    let mut is = [0.0; MOMENTS];
    let mut t = 0.0;
    for i in 0..n {
        // (D4): t_{i+1} − t_i is exact (Sterbenz), so the pieces tile [0, h] exactly.
        let t_next = if i + 1 == n {
            h
        } else {
            h * (i + 1) as f64 / n as f64
        };
        let tau = t_next - t;
        let piece = Piece::new(th0, v0, w0, a, alpha, t, tau, order);
        for (c, p) in [&piece.cos, &piece.sin].into_iter().enumerate() {
            // (D6): ∫ (v_i + aσ) cos θ(t_i + σ) dσ = v_i J_0 + a J_1.
            dx[c] += piece.v * p.moments[0] + a * p.moments[1];
            let mag =
                piece.v.abs() * piece.majorant_moments[0] + a.abs() * piece.majorant_moments[1];
            magnitude[c] += mag;
            // (D7) truncation, (D8) rounding of the piece and of its start values.
            width[c] += piece.v.abs() * piece.remainder[0]
                + a.abs() * piece.remainder[1]
                + (8 * order + 16) as f64 * uround * mag
                + piece.start_perturbation;
        }
        // (D10): s^j = (t_i + σ)^j, binomially.
        let t2 = t * t;
        for (total, p) in [(&mut ic, &piece.cos), (&mut is, &piece.sin)] {
            let m = &p.moments;
            total[0] += m[0];
            total[1] += t * m[0] + m[1];
            total[2] += t2 * m[0] + 2.0 * t * m[1] + m[2];
            total[3] += t2 * t * m[0] + 3.0 * t2 * m[1] + 3.0 * t * m[2] + m[3];
        }
        t = t_next;
    }
    let (th, dth) = heading_at(th0, w0, alpha, h);
    let (v, dv) = linear_at(v0, a, h);
    let (w, dw) = linear_at(w0, alpha, h);
    let value = DynState::new(x0[0] + dx[0], x0[1] + dx[1], th, v, w);
    let mut widths = [0.0; 5];
    for c in 0..2 {
        // (D8): n + 1 additions onto x0.
        let sum = (n + 1) as f64 * uround * (x0[c].abs() + magnitude[c]);
        widths[c] = width[c] + sum;
    }
    widths[2] = dth;
    widths[3] = dv;
    widths[4] = dw;
    for (wd, val) in widths.iter_mut().zip(value.iter()) {
        let inflated = *wd * (1.0 + WIDTH_REL) + WIDTH_ABS;
        *wd = if inflated.is_finite() && val.is_finite() {
            inflated
        } else {
            f64::INFINITY
        };
    }
    Integration {
        value,
        widths,
        cos_moments: ic,
        sin_moments: is,
    }
}

/// Eq. (D2): θ(t) = θ0 + t (ω0 + α t/2), with its rounding half-width (D8).
fn heading_at(th0: f64, w0: f64, alpha: f64, t: f64) -> (f64, f64) {
    let value = th0 + t * (w0 + 0.5 * alpha * t);
    let scale = th0.abs() + t * (w0.abs() + 0.5 * alpha.abs() * t);
    (value, 5.0 * UNIT_ROUNDOFF * scale)
}

/// Eq. (D2): v(t) = v0 + a t (and ω), with its rounding half-width (D8).
fn linear_at(y0: f64, rate: f64, t: f64) -> (f64, f64) {
    (
        y0 + rate * t,
        3.0 * UNIT_ROUNDOFF * (y0.abs() + rate.abs() * t),
    )
}

/// The moments J_l = Σ_{k≤K} c_k τ^{k+l+1}/(k+l+1) of one of cos θ, sin θ on a piece (D6).
struct PieceMoments {
    moments: [f64; MOMENTS],
}

/// One substep [t_i, t_i + τ]: start values, the moments of cos θ and sin θ, the majorant
/// moments and the truncation remainders (D5)–(D8).
struct Piece {
    /// v(t_i) as computed.
    v: f64,
    cos: PieceMoments,
    sin: PieceMoments,
    /// M_l = Σ_{k≤K} m_k τ^{k+l+1}/(k+l+1), l = 0, 1 (D7): bound |J_l|.
    majorant_moments: [f64; 2],
    /// R_l = m_{K+1} τ^{K+l+2}/(K+l+2), l = 0, 1 (D7).
    remainder: [f64; 2],
    /// The effect on the piece's integral of the rounding of θ(t_i), v(t_i), ω(t_i) (D8).
    start_perturbation: f64,
}

impl Piece {
    fn new(th0: f64, v0: f64, w0: f64, a: f64, alpha: f64, t: f64, tau: f64, order: usize) -> Self {
        let (th, dth) = heading_at(th0, w0, alpha, t);
        let (v, dv) = linear_at(v0, a, t);
        let (w, dw) = linear_at(w0, alpha, t);
        // (D5): cos and sin of the quadratic θ(t_i + σ) = θ_i + ω_i σ + α σ²/2.
        let mut c = [0.0; MAX_ORDER + 1];
        let mut s = [0.0; MAX_ORDER + 1];
        (s[0], c[0]) = th.sin_cos();
        c[1] = -w * s[0];
        s[1] = w * c[0];
        for k in 2..=order {
            let kf = k as f64;
            c[k] = -(w * s[k - 1] + alpha * s[k - 2]) / kf;
            s[k] = (w * c[k - 1] + alpha * c[k - 2]) / kf;
        }
        // (D7): the majorant m_k of |c_k|, |s_k| at every point of the piece.
        let omega = w.abs().max((w + alpha * tau).abs());
        let mut m = [0.0; MAX_ORDER + 2];
        m[0] = 1.0;
        m[1] = omega;
        for k in 2..=order + 1 {
            m[k] = (omega * m[k - 1] + alpha.abs() * m[k - 2]) / k as f64;
        }
        // τ^{j+1} / (j+1), j = 0..K+4.
        let mut pw = [0.0; MAX_ORDER + 2 + MOMENTS];
        let mut p = tau;
        for (j, slot) in pw.iter_mut().enumerate().take(order + 2 + MOMENTS) {
            *slot = p / (j + 1) as f64;
            p *= tau;
        }
        let moments = |coef: &[f64]| {
            let mut out = [0.0; MOMENTS];
            for (l, o) in out.iter_mut().enumerate() {
                *o = (0..=order).map(|k| coef[k] * pw[k + l]).sum();
            }
            out
        };
        let cos = PieceMoments {
            moments: moments(&c),
        };
        let sin = PieceMoments {
            moments: moments(&s),
        };
        let mm = moments(&m);
        let remainder = [m[order + 1] * pw[order + 1], m[order + 1] * pw[order + 2]];
        // (D8): |∂P/∂θ_i| ≤ τ(|v| + |a|τ/2), |∂P/∂ω_i| ≤ τ²|v|/2 + |a|τ³/3, |∂P/∂v_i| ≤ τ.
        let vmax = v.abs() + dv;
        let start_perturbation = tau * (vmax + 0.5 * a.abs() * tau) * dth
            + tau * tau * (0.5 * vmax + a.abs() * tau / 3.0) * dw
            + tau * dv;
        Self {
            v,
            cos,
            sin,
            majorant_moments: [mm[0], mm[1]],
            remainder,
            start_perturbation,
        }
    }
}

/// The box of (θ0, v0, ω0, a, α) a linearisation must hold over (D11): rad, m/s, rad/s,
/// m/s², rad/s². x0 and y0 enter φ affinely, so they have no range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ranges {
    pub theta: Interval,
    pub v: Interval,
    pub omega: Interval,
    pub a: Interval,
    pub alpha: Interval,
}

/// The Lagrange remainder of the first-order expansion of φ at z̄ = (θ̄, v̄, ω̄, ā, ᾱ)
/// (`at_state`'s θ, v, ω and `at_input`) over `ranges` hulled with z̄,
/// docs/unicycle-dynamic.md (D11)–(D12):
/// |φ_i(z) − φ_i(z̄) − ∇φ_i(z̄)(z − z̄)| ≤ bound_i for every z of the box. The θ, v and ω
/// components are 0 (φ is affine in them); x and y are inflated for rounding. Infinite when
/// anything is non-finite or h < 0.
pub fn remainder_bound(
    ranges: &Ranges,
    at_state: &DynState,
    at_input: &DynInput,
    h: f64,
) -> [f64; 5] {
    let point = [
        at_state[2],
        at_state[3],
        at_state[4],
        at_input[0],
        at_input[1],
    ];
    let boxes = [ranges.theta, ranges.v, ranges.omega, ranges.a, ranges.alpha];
    let finite = point.iter().all(|p| p.is_finite())
        && boxes.iter().all(|b| b.lo.is_finite() && b.hi.is_finite())
        && h.is_finite();
    if !finite || h < 0.0 {
        return [f64::INFINITY; 5];
    }
    let hulled = boxes.map(|b| Interval {
        lo: b.lo.min(b.hi),
        hi: b.hi.max(b.lo),
    });
    let hulled: [Interval; 5] = std::array::from_fn(|j| hulled[j].hull(&Interval::point(point[j])));
    let delta: [f64; 5] = std::array::from_fn(|j| hulled[j].max_distance_from(point[j]));
    let [th, v, w, a, alpha] = hulled;
    let [d_th, d_v, d_w, d_a, d_alpha] = delta;
    // (D12): Q(s) = Δθ + Δω s + Δα s²/2 and P(s) = Δv + Δa s, as polynomial coefficients.
    let q = [d_th, d_w, 0.5 * d_alpha];
    let p = [d_v, d_a];
    let mut q2 = [0.0; 5];
    let mut qp = [0.0; 4];
    for (i, qi) in q.iter().enumerate() {
        for (j, qj) in q.iter().enumerate() {
            q2[i + j] += qi * qj;
        }
        for (j, pj) in p.iter().enumerate() {
            qp[i + j] += qi * pj;
        }
    }
    let mut bound = [0.0; 2];
    let mut s_lo = 0.0;
    for l in 0..REMAINDER_PIECES {
        let s_hi = if l + 1 == REMAINDER_PIECES {
            h
        } else {
            h * (l + 1) as f64 / REMAINDER_PIECES as f64
        };
        // θ(s) = θ0 + ω0 s + α s²/2 and v(s) = v0 + a s over the box and s ∈ [s_lo, s_hi].
        let heading = th
            .add(&times_nonnegative(&w, s_lo, s_hi))
            .add(&times_nonnegative(
                &alpha,
                0.5 * s_lo * s_lo,
                0.5 * s_hi * s_hi,
            ));
        let heading = widen(&heading);
        let (mc, ms) = max_abs_cos_sin(&heading);
        let speed = v.add(&times_nonnegative(&a, s_lo, s_hi)).mag() * (1.0 + 1e-12);
        // ∫ s^d over the piece.
        let mut integral = [0.0; 5];
        let (mut plo, mut phi) = (s_lo, s_hi);
        for (d, slot) in integral.iter_mut().enumerate() {
            *slot = (phi - plo) / (d + 1) as f64;
            plo *= s_lo;
            phi *= s_hi;
        }
        let iq2: f64 = q2.iter().zip(&integral).map(|(c, i)| c * i).sum();
        let iqp: f64 = qp.iter().zip(&integral).map(|(c, i)| c * i).sum();
        // (D12): ½ ∫ (|v| |cos| Q² + 2 |sin| Q P) for x, cos and sin exchanged for y.
        bound[0] += 0.5 * speed * mc * iq2 + ms * iqp;
        bound[1] += 0.5 * speed * ms * iq2 + mc * iqp;
        s_lo = s_hi;
    }
    let inflate = |x: f64| {
        let y = x * (1.0 + INFLATION_REL) + INFLATION_ABS;
        if y.is_finite() {
            y
        } else {
            f64::INFINITY
        }
    };
    [inflate(bound[0]), inflate(bound[1]), 0.0, 0.0, 0.0]
}

/// iv · [s_lo, s_hi] for 0 ≤ s_lo ≤ s_hi.
fn times_nonnegative(iv: &Interval, s_lo: f64, s_hi: f64) -> Interval {
    Interval {
        lo: (iv.lo * s_lo).min(iv.lo * s_hi),
        hi: (iv.hi * s_lo).max(iv.hi * s_hi),
    }
}

/// The interval widened outward past the rounding of the arithmetic that made it.
fn widen(iv: &Interval) -> Interval {
    let pad = 1e-12 * (1.0 + iv.mag());
    Interval {
        lo: iv.lo - pad,
        hi: iv.hi + pad,
    }
}

/// The dynamic unicycle (its `config.model` kind `unicycle_dynamic` once the planner plans it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct UnicycleDynamic;

/// An interval widened by a relative 1e-15 of its magnitude (and the least normal number),
/// past the rounding of the interval sums of (D2).
fn outward(iv: Interval) -> Interval {
    let r = 1e-15 * iv.lo.abs().max(iv.hi.abs()) + f64::MIN_POSITIVE;
    Interval::new(iv.lo - r, iv.hi + r)
}

impl Model<5, 2> for UnicycleDynamic {
    const KIND: &'static str = "unicycle_dynamic";
    const FLOW_WORK: u64 = 40;

    /// [`flow`], without the Jacobians (the same value, bit for bit).
    fn flow(&self, x: &DynState, u: &DynInput, h: f64) -> DynState {
        flow(x, u, h)
    }

    fn flow_widths(&self, x: &DynState, u: &DynInput, h: f64) -> [f64; 5] {
        flow_enclosure(x, u, h).1
    }

    fn flow_and_jacobians(
        &self,
        x: &DynState,
        u: &DynInput,
        h: f64,
    ) -> (DynState, SMatrix<f64, 5, 5>, SMatrix<f64, 5, 2>) {
        flow_and_jacobians(x, u, h)
    }

    fn remainder_bound(
        &self,
        boxes: &Boxes<5, 2>,
        (x, u): (&DynState, &DynInput),
        h: f64,
    ) -> [f64; 5] {
        let [_, _, theta, v, omega] = boxes.state;
        let [a, alpha] = boxes.input;
        let ranges = Ranges {
            theta,
            v,
            omega,
            a,
            alpha,
        };
        remainder_bound(&ranges, x, u, h)
    }

    /// (D2) over the boxes: θ + h·Ω + (h²/2)·A_α, v + h·A, ω + h·A_α, each widened by a
    /// relative 1e-15 of its magnitude for the rounding of the interval sums.
    fn next_ranges(&self, state: &[Interval; 5], input: &[Interval; 2], h: f64) -> [Interval; 5] {
        let [_, _, theta, v, omega] = *state;
        let [a, alpha] = *input;
        let scaled = |iv: Interval, k: f64| Interval::new(k * iv.lo, k * iv.hi);
        [
            Interval::WHOLE,
            Interval::WHOLE,
            outward(
                theta
                    .add(&scaled(omega, h))
                    .add(&scaled(alpha, 0.5 * h * h)),
            ),
            outward(v.add(&scaled(a, h))),
            outward(omega.add(&scaled(alpha, h))),
        ]
    }

    /// Within a step θ(τ) = θ + ωτ + ατ²/2 need not be monotone (ω and α of opposite signs
    /// turn it back), so its range is θ + hull(0, h·Ω) + hull(0, (h²/2)·A_α) over τ ∈ [0, h];
    /// v and ω are linear in τ (the default's hull of both ends).
    fn step_ranges(&self, state: &[Interval; 5], input: &[Interval; 2], h: f64) -> [Interval; 5] {
        let [_, _, theta, v, omega] = *state;
        let [a, alpha] = *input;
        let from_zero =
            |iv: Interval, k: f64| Interval::new((k * iv.lo).min(0.0), (k * iv.hi).max(0.0));
        [
            Interval::WHOLE,
            Interval::WHOLE,
            outward(
                theta
                    .add(&from_zero(omega, h))
                    .add(&from_zero(alpha, 0.5 * h * h)),
            ),
            outward(v.hull(&v.add(&Interval::new(h * a.lo, h * a.hi)))),
            outward(omega.hull(&omega.add(&Interval::new(h * alpha.lo, h * alpha.hi)))),
        ]
    }

    /// p̈ = a (cos θ, sin θ) + v ω (−sin θ, cos θ) (D1), so |p̈| = √(a² + v²ω²).
    /// v̇ = a and ω̇ = α (D1).
    fn rate_of(&self, input: usize) -> Option<usize> {
        [Some(3), Some(4)].get(input).copied().flatten()
    }

    fn position_acceleration(&self, ranges: &[Interval; 5], input: &[Interval; 2]) -> f64 {
        input[0].mag().hypot(ranges[3].mag() * ranges[4].mag())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::unicycle;

    fn state(x: f64, y: f64, th: f64, v: f64, w: f64) -> DynState {
        DynState::new(x, y, th, v, w)
    }

    #[test]
    fn without_accelerations_it_is_the_kinematic_unicycle() {
        let mut worst: f64 = 0.0;
        for &(th, v, w, h) in &[
            (0.3, 1.2, 0.7, 0.1),
            (-2.5, -0.8, 2.9, 0.5),
            (1.0, 3.0, -3.0, 0.5),
            (4.0, 0.5, 1e-9, 0.2),
            (-0.1, 2.0, 0.0, 0.3),
        ] {
            let z0 = state(0.4, -1.1, th, v, w);
            let z = flow(&z0, &DynInput::zeros(), h);
            let k = unicycle::flow(
                &unicycle::State::new(0.4, -1.1, th),
                &unicycle::Input::new(v, w),
                h,
            );
            for c in 0..3 {
                worst = worst.max((z[c] - k[c]).abs());
            }
            assert_eq!((z[3], z[4]), (v, w));
        }
        assert!(worst <= 1e-14, "largest difference {worst:e}");
    }

    #[test]
    fn without_turning_it_is_a_straight_line() {
        for &(th, v, a, h) in &[
            (0.3, 1.2, 0.7, 0.1),
            (-2.5, -0.8, 2.9, 0.5),
            (2.0, 3.0, -3.0, 0.5),
        ] {
            let z0 = state(1.0, 2.0, th, v, 0.0);
            let z = flow(&z0, &DynInput::new(a, 0.0), h);
            let dist = v * h + 0.5 * a * h * h;
            assert!((z[0] - (1.0 + dist * th.cos())).abs() <= 1e-14);
            assert!((z[1] - (2.0 + dist * th.sin())).abs() <= 1e-14);
            assert_eq!(z[2], th);
            assert!((z[3] - (v + a * h)).abs() <= 1e-15);
        }
    }

    #[test]
    fn the_jacobians_carry_the_flows_value() {
        let z0 = state(0.1, 0.2, 0.3, 1.5, -0.7);
        let u = DynInput::new(0.9, 2.1);
        let (z, _, b) = flow_and_jacobians(&z0, &u, 0.4);
        assert_eq!(z, flow(&z0, &u, 0.4));
        assert_eq!(
            (b[(3, 0)], b[(4, 1)], b[(2, 1)]),
            (0.4, 0.4, 0.5 * 0.4 * 0.4)
        );
    }

    #[test]
    fn a_zero_step_is_the_identity_with_tiny_widths() {
        let z0 = state(0.1, 0.2, 0.3, 1.5, -0.7);
        let (z, w) = flow_enclosure(&z0, &DynInput::new(1.0, 1.0), 0.0);
        assert_eq!(z, z0);
        assert!(w.iter().all(|w| *w <= 1e-15), "{w:?}");
    }

    #[test]
    fn out_of_scope_inputs_get_infinite_bounds_not_a_panic() {
        let z0 = state(0.0, 0.0, 0.0, 1.0, 0.0);
        let u = DynInput::new(0.0, 0.0);
        let bad_state = state(0.0, f64::NAN, 0.0, 1.0, 0.0);
        assert!(flow_enclosure(&bad_state, &u, 0.1)
            .1
            .iter()
            .all(|w| w.is_infinite()));
        assert!(flow_enclosure(&z0, &DynInput::new(f64::INFINITY, 0.0), 0.1)
            .1
            .iter()
            .all(|w| w.is_infinite()));
        assert!(flow_enclosure(&z0, &u, -0.1)
            .1
            .iter()
            .all(|w| w.is_infinite()));
        assert!(flow(&z0, &u, f64::NAN).iter().all(|x| x.is_nan()));
        // Finite but overflowing: still no panic, and no finite claim on x.
        let huge = state(0.0, 0.0, 0.0, 1e300, 1e300);
        let (_, w) = flow_enclosure(&huge, &DynInput::new(1e300, 1e300), 1e10);
        assert!(w[0].is_infinite());
        let r = Ranges {
            theta: Interval::point(0.0),
            v: Interval::point(1.0),
            omega: Interval::point(0.0),
            a: Interval {
                lo: f64::NAN,
                hi: 0.0,
            },
            alpha: Interval::point(0.0),
        };
        assert!(remainder_bound(&r, &z0, &u, 0.1)
            .iter()
            .all(|b| b.is_infinite()));
    }

    #[test]
    fn a_box_that_is_the_point_has_only_the_inflation_as_remainder() {
        let z0 = state(0.0, 0.0, 0.3, 1.0, 0.5);
        let u = DynInput::new(0.2, -0.4);
        let r = Ranges {
            theta: Interval::point(0.3),
            v: Interval::point(1.0),
            omega: Interval::point(0.5),
            a: Interval::point(0.2),
            alpha: Interval::point(-0.4),
        };
        assert_eq!(
            remainder_bound(&r, &z0, &u, 0.5),
            [INFLATION_ABS, INFLATION_ABS, 0.0, 0.0, 0.0]
        );
    }
}
