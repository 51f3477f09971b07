//! The omnidirectional (holonomic) base, `omni` (docs/omni.md): state (x, y, θ), inputs
//! (v_x, v_y, ω) in the body frame (Nav2's `Omni` motion model, mecanum or omni wheels),
//!
//!   ẋ = v_x cos θ − v_y sin θ,   ẏ = v_x sin θ + v_y cos θ,   θ̇ = ω      (O1)
//!
//! Under a constant input the body velocity is a constant vector turning with θ, so the
//! position moves along the unicycle's arc for each component: v_x along θ, v_y along
//! θ + π/2. Its flow, Jacobians and remainder bound are the unicycle's (`core::unicycle`,
//! `core::model::unicycle::remainder_bound`) applied to the two components.

use nalgebra::{Matrix3, Vector3};

use super::unicycle::{heading_ranges, remainder_bound as unicycle_remainder};
use super::{Boxes, Model};
use crate::core::interval::Interval;
use crate::core::unicycle::{sinc, sinc_derivative, State};

/// (v_x, v_y, ω): m/s forward and to the left in the body frame, rad/s.
pub type OmniInput = Vector3<f64>;

/// (O1): ẋ = f(x, u).
pub fn dynamics(x: &State, u: &OmniInput) -> State {
    let (s, c) = x[2].sin_cos();
    State::new(u[0] * c - u[1] * s, u[0] * s + u[1] * c, u[2])
}

/// (O2): the exact flow over h under a constant u: with ψ = θ + ωh/2 and S = sinc(ωh/2),
/// φ(x, u) = x + (h S (v_x cos ψ − v_y sin ψ), h S (v_x sin ψ + v_y cos ψ), ω h).
pub fn flow(x: &State, u: &OmniInput, h: f64) -> State {
    flow_and_jacobians(x, u, h).0
}

/// φ(x, u) over `h` with its Jacobians ∂φ/∂x (O3) and ∂φ/∂u (O4), from one evaluation of
/// the sines and cosines they share.
pub fn flow_and_jacobians(x: &State, u: &OmniInput, h: f64) -> (State, Matrix3<f64>, Matrix3<f64>) {
    let (vx, vy, w) = (u[0], u[1], u[2]);
    let half = 0.5 * w * h;
    let psi = x[2] + half;
    let (s, ds) = (sinc(half), sinc_derivative(half));
    let (sn, c) = psi.sin_cos();
    // The displacement's direction terms R(ψ) v and their derivative in ψ.
    let (rx, ry) = (vx * c - vy * sn, vx * sn + vy * c);
    let next = State::new(x[0] + h * s * rx, x[1] + h * s * ry, x[2] + w * h);
    // (O3): x and y enter affinely; θ rotates the displacement: ∂/∂θ (dx, dy) = (−dy, dx).
    let a = Matrix3::new(1.0, 0.0, -h * s * ry, 0.0, 1.0, h * s * rx, 0.0, 0.0, 1.0);
    // (O4): ∂/∂v_x = h S (cos ψ, sin ψ), ∂/∂v_y = h S (−sin ψ, cos ψ), and
    // ∂/∂ω of h S(ωh/2) R(ψ) v = h (h/2) (S' R(ψ) v + S R'(ψ) v), R'(ψ) v = (−ry, rx).
    let b = Matrix3::new(
        h * s * c,
        -h * s * sn,
        h * 0.5 * h * (ds * rx - s * ry),
        h * s * sn,
        h * s * c,
        h * 0.5 * h * (ds * ry + s * rx),
        0.0,
        0.0,
        h,
    );
    (next, a, b)
}

/// The ranges of a remainder bound: θ ∈ Θ, v_x ∈ V_x, v_y ∈ V_y, ω ∈ Ω.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OmniRanges {
    pub theta: Interval,
    pub vx: Interval,
    pub vy: Interval,
    pub w: Interval,
}

/// (O5): [ℓ_x, ℓ_y] bounding the Lagrange remainder of the first-order expansion of φ at
/// z̄ = (θ̄, v̄_x, v̄_y, ω̄) = `at` over the ranges (each hulled with z̄; x, y enter affinely,
/// θ(h) = θ + ωh is linear, so only the position has a remainder).
///
/// The displacement is g(θ, v_x, ω) + g(θ + π/2, v_y, ω), g the unicycle's
/// (v h S(ωh/2) cos(θ + ωh/2), v h S(ωh/2) sin(θ + ωh/2)). No second derivative mixes v_x
/// and v_y, so the remainder of the sum is the sum of the two remainders, each bounded by
/// the unicycle's (tight.rs, docs/error-bounds.md) over its own speed range. Turning g by
/// π/2 exchanges |cos ψ| and |sin ψ| and the x and y rows, so the v_y part is the unicycle's
/// bound over the same Θ with its components swapped: no rounded shift by π/2 enters. Each
/// part is already inflated for rounding; their sum adds one rounding, far inside it.
pub fn remainder_bound(ranges: &OmniRanges, at: (f64, f64, f64, f64), h: f64) -> [f64; 2] {
    let (theta, vx, vy, w) = at;
    let along = unicycle_remainder(ranges.theta, ranges.vx, ranges.w, (theta, vx, w), h);
    let across = unicycle_remainder(ranges.theta, ranges.vy, ranges.w, (theta, vy, w), h);
    [along[0] + across[1], along[1] + across[0]]
}

/// The omnidirectional base (its `config.model` kind `omni` once the planner plans it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Omni;

impl Model<3, 3> for Omni {
    const KIND: &'static str = "omni";

    fn flow_and_jacobians(
        &self,
        x: &State,
        u: &OmniInput,
        h: f64,
    ) -> (State, Matrix3<f64>, Matrix3<f64>) {
        flow_and_jacobians(x, u, h)
    }

    fn remainder_bound(
        &self,
        boxes: &Boxes<3, 3>,
        (x, u): (&State, &OmniInput),
        h: f64,
    ) -> [f64; 3] {
        let [vx, vy, w] = boxes.input;
        let ranges = OmniRanges {
            theta: boxes.state[2],
            vx,
            vy,
            w,
        };
        let [lx, ly] = remainder_bound(&ranges, (x[2], u[0], u[1], u[2]), h);
        [lx, ly, 0.0]
    }

    /// Θ + h·Ω, as the unicycle's.
    fn next_ranges(&self, state: &[Interval; 3], input: &[Interval; 3], h: f64) -> [Interval; 3] {
        heading_ranges(state[2], input[2], h)
    }

    /// |p̈| = |ω|·|(v_x, v_y)|: the body velocity is a constant vector turning at ω (O1).
    fn position_acceleration(&self, _ranges: &[Interval; 3], input: &[Interval; 3]) -> f64 {
        input[2].mag() * input[0].mag().hypot(input[1].mag())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::unicycle::{flow_and_jacobians as unicycle_flow, Input};

    #[test]
    fn without_a_sideways_speed_it_is_the_unicycle() {
        for (x, vx, w, h) in [
            (State::new(0.3, -1.0, 1.2), 0.7, -0.4, 0.1),
            (State::new(0.0, 0.0, -2.9), -0.2, 1e-7, 0.5),
            (State::new(2.0, 1.0, 0.0), 1.3, 2.5, 0.2),
        ] {
            let (n, a, b) = flow_and_jacobians(&x, &OmniInput::new(vx, 0.0, w), h);
            let (un, ua, ub) = unicycle_flow(&x, &Input::new(vx, w), h);
            assert!((n - un).amax() <= 1e-15, "{n} {un}");
            assert!((a - ua).amax() <= 1e-15);
            assert!((b.column(0) - ub.column(0)).amax() <= 1e-15);
            assert!((b.column(2) - ub.column(1)).amax() <= 1e-15);
        }
    }

    #[test]
    fn sideways_alone_is_the_unicycle_turned_a_quarter() {
        let (x, vy, w, h) = (State::new(0.5, 0.2, 0.8), 0.9, 0.6, 0.3);
        let (n, _, _) = flow_and_jacobians(&x, &OmniInput::new(0.0, vy, w), h);
        let turned = State::new(x[0], x[1], x[2] + std::f64::consts::FRAC_PI_2);
        let (un, _, _) = unicycle_flow(&turned, &Input::new(vy, w), h);
        assert!((n[0] - un[0]).abs() <= 1e-15 && (n[1] - un[1]).abs() <= 1e-15);
    }
}
