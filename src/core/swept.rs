//! Clearance between the samples (docs/obstacles.md, "Between the samples: swept rows").
//!
//! Under a zero-order hold the exact unicycle (4.1) moves along a circular arc (or a
//! straight line) during each step, with centripetal acceleration |p̈| = |v|·|ω|. For one
//! trajectory over [t_j, t_j + h] write τ = s·h and g(s) = p(sh) − (1 − s) p(0) − s p(h):
//! g(0) = g(1) = 0 and g″(s) = h² p̈, so for every unit n the scalar n·g has
//! |(n·g)″| ≤ M = h² |v| |ω| and, by the linear-interpolation error bound,
//! n·g(s) ≤ M s (1 − s) / 2 ≤ M / 8. Every instant of the step therefore satisfies
//!
//!     n·p(τ) ≤ (1 − s) n·p(0) + s n·p(h) + h² |v| |ω| / 8,
//!
//! so a half-plane n·p ≤ b − B imposed on both ends of the step, with
//! B = h² v̄ ω̄ / 8 ([`bulge`]), keeps the whole arc in n·p ≤ b. Subtracting a term linear
//! in τ (a half-plane translating with a moving obstacle) leaves g″ unchanged, so the same
//! B serves a moving half-plane. No restriction on ωh is needed.
//!
//! The stop ([`can_stop`], [`stop_horizon`]): with v = 0 and ω = 0 the kinematic unicycle
//! stays exactly where it is, so a set X clear of every obstacle over [t, t + T] (each
//! obstacle swept along its velocity) is a certified place to stop for T seconds.

use super::config::InputLimits;
use super::mpc::InputBox;
use super::unicycle::Input;

/// The most an exact unicycle trajectory strays, over one step of length `h` under a
/// constant input with |v| ≤ `v_max` and |ω| ≤ `w_max`, beyond the chord between its own
/// endpoints along any direction: h² v̄ ω̄ / 8 (m). Inflated by a relative 1e-9 for
/// rounding, as the error bounds are.
pub fn bulge(h: f64, v_max: f64, w_max: f64) -> f64 {
    let b = h * h * v_max.abs() * w_max.abs() / 8.0;
    b * (1.0 + 1e-9)
}

/// [`bulge`] for every input of the box u* + `du_box` (the QP's bounds on du_j): the
/// largest |v| and |ω| of the box.
pub fn bulge_over(h: f64, u_op: &Input, du_box: &InputBox) -> f64 {
    let mag = |lo: f64, hi: f64| lo.abs().max(hi.abs());
    let v = mag(u_op[0] + du_box.lo[0], u_op[0] + du_box.hi[0]);
    let w = mag(u_op[1] + du_box.lo[1], u_op[1] + du_box.hi[1]);
    bulge(h, v, w)
}

/// Whether the stop (v = 0, ω = 0) is an input of u* + U: v ∈ [v*, v* + dv_max] and
/// ω ∈ [ω* − dω_max, ω* + dω_max] both contain 0.
pub fn can_stop(u_op: &Input, limits: &InputLimits) -> bool {
    u_op[0] <= 0.0 && 0.0 <= u_op[0] + limits.dv_max && u_op[1].abs() <= limits.dw_max
}

/// How long a plan's last set must stay clear of the moving obstacles with the vehicle
/// stopped (s): the plan horizon N·h. A certified stop that begins when a plan's tail runs
/// out therefore covers at least as long as that plan did; after that a new plan (or a new
/// stop certificate for the stopped vehicle's set) is needed.
pub fn stop_horizon(horizon: usize, step: f64) -> f64 {
    horizon as f64 * step
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stop_needs_zero_in_both_input_ranges() {
        let limits = InputLimits {
            dv_max: 0.3,
            dw_max: 0.5,
        };
        assert!(can_stop(&Input::new(0.0, 0.0), &limits));
        assert!(can_stop(&Input::new(-0.1, 0.2), &limits));
        assert!(!can_stop(&Input::new(0.05, 0.0), &limits));
        assert!(!can_stop(&Input::new(0.0, 0.6), &limits));
        assert_eq!(stop_horizon(6, 0.1), 6.0 * 0.1);
    }

    #[test]
    fn the_bulge_takes_the_largest_magnitudes_of_the_box() {
        let b = InputBox {
            lo: Input::new(0.0, -0.7),
            hi: Input::new(0.3, 0.2),
        };
        let got = bulge_over(0.1, &Input::new(-0.5, 0.0), &b);
        assert!((got - 0.01 * 0.5 * 0.7 / 8.0).abs() < 1e-12);
    }
}
