//! Clearance between the samples (docs/obstacles.md, "Between the samples: swept rows").
//!
//! Under a zero-order hold the exact unicycle (4.1) moves along a circular arc (or a
//! straight line) during each step, with centripetal acceleration |p̈| = |v|·|ω|. For one
//! trajectory over [t_j, t_j + h] write τ = s·h and g(s) = p(sh) − (1 − s) p(0) − s p(h):
//! g(0) = g(1) = 0 and g″(s) = h² p̈, so for every unit n the scalar n·g has
//! |(n·g)″| ≤ M = h² |v| |ω| and, by the linear-interpolation error bound,
//! n·g(s) ≤ M s (1 − s) / 2 ≤ M / 8. Every instant of the step therefore satisfies
//!
//! ```text
//! n·p(τ) ≤ (1 − s) n·p(0) + s n·p(h) + h² |v| |ω| / 8,
//! ```
//!
//! so a half-plane n·p ≤ b − B imposed on both ends of the step, with
//! B = h² v̄ ω̄ / 8 ([`bulge`]), keeps the whole arc in n·p ≤ b. Subtracting a term linear
//! in τ (a half-plane translating with a moving obstacle) leaves g″ unchanged, so the same
//! B serves a moving half-plane. No restriction on ωh is needed.
//!
//! The stop ([`can_stop`], [`stop_horizon`]): with v = 0 and ω = 0 the kinematic unicycle
//! stays exactly where it is, so a set X clear of every obstacle over [t, t + T] (each
//! obstacle swept along its velocity) is a certified place to stop for T seconds.

use super::config::InputBox;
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

/// The margin the end of the first step needs when its start is data (docs/obstacles.md,
/// "The first step"): with X_k's own room r₀ ≥ 0 to a half-plane and the end's room r₁, the
/// chord bound n·g(s) ≤ M s(1 − s)/2 (M = 8·`bulge`) keeps the step on the free side iff
/// φ(s) = (1 − s) r₀ + s r₁ − M s(1 − s)/2 ≥ 0 on [0, 1]; the least such r₁ is
/// (√(M/2) − √r₀)² for r₀ < M/2 and 0 beyond. It equals `bulge` at r₀ = `bulge` (the
/// symmetric rule), is smaller for a start further away and larger (up to M/2) for a start
/// nearer, so a set that has come close to a wall or an obstacle can still plan a step.
pub fn first_step_margin(room: f64, bulge: f64) -> f64 {
    let half_m = 4.0 * bulge;
    let r0 = room.max(0.0);
    if r0 >= half_m {
        return 0.0;
    }
    let d = half_m.sqrt() - r0.sqrt();
    d * d * (1.0 + 1e-9) + 1e-15
}

/// Whether the stop (v = 0, ω = 0) is an input of u* + U: its v range and its ω range
/// both contain 0.
pub fn can_stop(u_op: &Input, limits: &InputBox) -> bool {
    (0..2).all(|i| u_op[i] + limits.lo[i] <= 0.0 && 0.0 <= u_op[i] + limits.hi[i])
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
        let limits = crate::core::config::InputLimits {
            dv_max: 0.3,
            dw_max: 0.5,
        }
        .input_box();
        assert!(can_stop(&Input::new(0.0, 0.0), &limits));
        assert!(can_stop(&Input::new(-0.1, 0.2), &limits));
        assert!(!can_stop(&Input::new(0.05, 0.0), &limits));
        assert!(!can_stop(&Input::new(0.0, 0.6), &limits));
        // Absolute bounds that allow reverse: v ∈ [−0.2, 0.5] about v* = 0.1.
        let reverse = InputBox {
            lo: Input::new(-0.3, -0.5),
            hi: Input::new(0.4, 0.5),
        };
        assert!(can_stop(&Input::new(0.1, 0.0), &reverse));
        assert!(!can_stop(&Input::new(0.35, 0.0), &reverse));
        assert_eq!(stop_horizon(6, 0.1), 6.0 * 0.1);
    }

    #[test]
    fn the_first_step_margin_keeps_the_parabola_above_zero() {
        let b = 1e-3;
        assert!((first_step_margin(b, b) - b).abs() < 1e-11);
        assert!((first_step_margin(0.0, b) - 4.0 * b).abs() < 1e-11);
        assert_eq!(first_step_margin(4.0 * b, b), 0.0);
        for i in 0..=100 {
            let r0 = 5.0 * b * f64::from(i) / 100.0;
            let r1 = first_step_margin(r0, b);
            let m = 8.0 * b;
            let least = (0..=1000)
                .map(|k| {
                    let s = f64::from(k) / 1000.0;
                    (1.0 - s) * r0 + s * r1 - m * s * (1.0 - s) / 2.0
                })
                .fold(f64::INFINITY, f64::min);
            assert!(least >= -1e-15, "r0 {r0}: {least}");
        }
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
