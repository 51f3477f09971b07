//! The thesis's kinematic unicycle (4.1) behind [`Model`]: state (x, y, θ), input (v, ω).
//! Its flow and Jacobians are `core::unicycle`'s (5.47); its Lagrange-remainder bound, the
//! one `tight`, the passive-safety rows and the estimator use (docs/error-bounds.md), lives
//! here.

use nalgebra::{Matrix3, Matrix3x2};

use super::{Boxes, Model};
use crate::core::interval::{max_abs_cos_sin, Interval};
use crate::core::unicycle::{flow_and_jacobians, Input, State};

/// Relative and absolute inflation of every bound, to absorb floating-point rounding.
const INFLATION_REL: f64 = 1e-9;
const INFLATION_ABS: f64 = 1e-12;

/// `{"kind": "unicycle"}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Unicycle;

impl Model<3, 2> for Unicycle {
    const KIND: &'static str = "unicycle";

    fn flow_and_jacobians(
        &self,
        x: &State,
        u: &Input,
        h: f64,
    ) -> (State, Matrix3<f64>, Matrix3x2<f64>) {
        flow_and_jacobians(x, u, h)
    }

    /// x and y enter affinely and θ(h) = θ + ωh is linear: only the position has a
    /// remainder, over θ ∈ Θ, v ∈ V, ω ∈ Ω.
    fn remainder_bound(&self, boxes: &Boxes<3, 2>, (x, u): (&State, &Input), h: f64) -> [f64; 3] {
        let [v, w] = boxes.input;
        let [lx, ly] = remainder_bound(boxes.state[2], v, w, (x[2], u[0], u[1]), h);
        [lx, ly, 0.0]
    }

    /// Θ + h·Ω: θ has no model error (the recursion of `tight` and of Algorithm 1's θ
    /// interval).
    fn next_ranges(&self, state: &[Interval; 3], input: &[Interval; 2], h: f64) -> [Interval; 3] {
        heading_ranges(state[2], input[1], h)
    }

    /// |p̈| = |v|·|ω| (the arc's centripetal acceleration, `core::swept`).
    fn position_acceleration(&self, _ranges: &[Interval; 3], input: &[Interval; 2]) -> f64 {
        input[0].mag() * input[1].mag()
    }
}

/// The ranges after a step of h of a planar base turning at ω ∈ Ω from θ ∈ Θ: Θ + h·Ω for
/// the heading, the position unbounded (no bound reads it).
pub fn heading_ranges(theta: Interval, w: Interval, h: f64) -> [Interval; 3] {
    [
        Interval::WHOLE,
        Interval::WHOLE,
        theta.add(&Interval::new(h * w.lo, h * w.hi)),
    ]
}

/// The remainder bound [ℓ_x, ℓ_y] of the first-order expansion of φ at z̄ = (θ̄, v̄, ω̄)
/// over θ ∈ Θ, v ∈ V, ω ∈ Ω (docs/error-bounds.md: Lagrange form, interval bounds on the second
/// derivatives; the box is hulled with z̄). φ is affine in x and y, so they do not enter.
///
/// With g = v h S(ωh/2) cos ψ, ψ = θ + ωh/2, S = sinc: |S| ≤ 1, |∂S/∂ω| ≤ (h/2)² |ω|/3,
/// |∂²S/∂ω²| ≤ (h/2)²/3, and
/// ℓ_x = ½ v h mc Δθ² + h ms ΔθΔv + v h (S1 ms + mc h/2) ΔθΔω + h (S1 mc + ms h/2) ΔvΔω
///       + ½ v h (S2 mc + S1 ms h + mc h²/4) Δω²; ℓ_y exchanges mc and ms.
pub fn remainder_bound(
    theta: Interval,
    v: Interval,
    w: Interval,
    at: (f64, f64, f64),
    h: f64,
) -> [f64; 2] {
    let ww = w.hull(&Interval::point(at.2));
    Remainder::new(
        theta,
        v,
        w,
        at,
        Interval::new(0.5 * h * ww.lo, 0.5 * h * ww.hi),
    )
    .at(h)
}

/// [`remainder_bound`] for every step length τ ∈ [0, `tau_max`] at once: the heading
/// ψ = θ + ωτ/2 is bounded over the whole range (θ + [min(0, ω) τ_max/2, max(0, ω) τ_max/2]),
/// a superset of each τ's own, so [`Remainder::at`] of any such τ is a valid bound; the
/// maxima of |cos ψ| and |sin ψ| are then computed once (the failure continuations of
/// `fail_safe` need one bound per sample of one trajectory).
pub fn remainder_up_to(
    theta: Interval,
    v: Interval,
    w: Interval,
    at: (f64, f64, f64),
    tau_max: f64,
) -> Remainder {
    let ww = w.hull(&Interval::point(at.2));
    let half = 0.5 * tau_max.max(0.0);
    let turn = Interval::new(half * ww.lo.min(0.0), half * ww.hi.max(0.0));
    Remainder::new(theta, v, w, at, turn)
}

/// The remainder bound of [`remainder_bound`] with the step length left free: the
/// distances of the box from the expansion point and the maxima of |cos ψ|, |sin ψ|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Remainder {
    d_th: f64,
    d_v: f64,
    d_w: f64,
    vm: f64,
    wm: f64,
    mc: f64,
    ms: f64,
}

impl Remainder {
    /// Over θ ∈ Θ, v ∈ V, ω ∈ Ω hulled with z̄, and ψ ∈ Θ + `turn`.
    fn new(theta: Interval, v: Interval, w: Interval, at: (f64, f64, f64), turn: Interval) -> Self {
        let (th0, v0, w0) = at;
        let th = theta.hull(&Interval::point(th0));
        let vv = v.hull(&Interval::point(v0));
        let ww = w.hull(&Interval::point(w0));
        let psi = th.add(&turn);
        let (mc, ms) = max_abs_cos_sin(&psi);
        Self {
            d_th: th.max_distance_from(th0),
            d_v: vv.max_distance_from(v0),
            d_w: ww.max_distance_from(w0),
            vm: vv.mag(),
            wm: ww.mag(),
            mc,
            ms,
        }
    }

    /// [ℓ_x, ℓ_y] for step length `h` (valid for the h the heading range was made for).
    pub fn at(&self, h: f64) -> [f64; 2] {
        let Self {
            d_th,
            d_v,
            d_w,
            vm,
            wm,
            mc,
            ms,
        } = *self;
        let q = 0.25 * h * h;
        let (s1, s2) = (q * wm / 3.0, q / 3.0);
        let bound = |c: f64, s: f64| {
            0.5 * vm * h * c * d_th * d_th
                + h * s * d_th * d_v
                + vm * h * (s1 * s + c * h / 2.0) * d_th * d_w
                + h * (s1 * c + s * h / 2.0) * d_v * d_w
                + 0.5 * vm * h * (s2 * c + s1 * s * h + c * h * h / 4.0) * d_w * d_w
        };
        let inflate = |x: f64| x * (1.0 + INFLATION_REL) + INFLATION_ABS;
        [inflate(bound(mc, ms)), inflate(bound(ms, mc))]
    }
}
