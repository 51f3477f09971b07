//! Acceleration limits as QP rows (docs/acceleration-limits.md): with v_j = v* + dv_j and
//! ω_j = ω* + dω_j, the limits on consecutive inputs are linear in (du_{j−1}, du_j),
//!
//!   a_min h ≤ dv_j − dv_{j−1} ≤ a_max h,   |dω_j − dω_{j−1}| ≤ α_max h   (j = 1..N−1),
//!
//! and the first input is limited against the last applied one u_prev:
//!
//!   a_min h ≤ v* + dv_0 − v_prev ≤ a_max h,   |ω* + dω_0 − ω_prev| ≤ α_max h.
//!
//! Four rows per predicted input, always (a plan without u_prev gets the row 0 ≤ 1 at
//! j = 0), so a session's QP pattern never changes. The rows are exact: no linearisation is
//! involved, so they need no remainder.
//!
//! **The stop** ([`Braking`]). Without limits the swept plan ends in a set where v = 0 holds
//! the vehicle still (docs/obstacles.md, "The terminal condition"). Under a_min < 0 it cannot
//! stop at once: braking from v at a_min per step, v_i = (|v| − i|a_min|h)_+, moves it at most
//! Σ_{i≥1} v_i h ≤ ∫₀^∞ (|v| − |a_min| t)_+ dt = v²/(2|a_min|), whatever it turns, within
//! |v|/|a_min| + h seconds. On the box [lo, hi] of the last input's v, v² lies below its
//! chord (lo + hi) v − lo·hi, so the distance is at most the linear slope·v + offset and the
//! terminal rows a·p_N + h_G(a) + slope·v_{N−1} + offset ≤ β (one per wall and obstacle,
//! the obstacle's half-plane over the braking time and the stop horizon) keep every state of
//! X_{k+N} able to brake clear. docs/acceleration-limits.md derives it.

use super::config::AccelerationLimits;
use super::qp::ExtraRow;
use super::unicycle::Input;

/// Rows per plan of horizon N (the braking rows aside).
pub fn row_count(horizon: usize) -> usize {
    4 * horizon
}

/// The braking distance bound d(v) ≤ slope·v + offset (m) over v ∈ [lo, hi], and the time
/// it takes (s), under a_min < 0 in steps of h (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Braking {
    pub slope: f64,
    pub offset: f64,
    pub time: f64,
}

impl Braking {
    /// `None` when a_min ≥ 0 (the limits never brake; the plan has no stop to certify).
    pub fn new(limits: &AccelerationLimits, h: f64, lo: f64, hi: f64) -> Option<Self> {
        let decel = -limits.linear[0];
        if decel <= 0.0 {
            return None;
        }
        // Rounding: a relative 1e-9 outward, as the error bounds are inflated.
        let inflate = 1.0 + 1e-9;
        Some(Self {
            slope: (lo + hi) / (2.0 * decel),
            offset: -lo * hi / (2.0 * decel) * inflate + 1e-12,
            time: lo.abs().max(hi.abs()) / decel + h,
        })
    }

    /// The bound at v.
    pub fn distance(&self, v: f64) -> f64 {
        self.slope * v + self.offset
    }
}

/// How far a vehicle at speed |v| that brakes at a_min from the next step on moves (m), its
/// first step of h at v included: h|v| + v²/(2|a_min|); with a_min ≥ 0, |v| over `horizon`.
pub fn braking_reach(limits: &AccelerationLimits, h: f64, v: f64, horizon: f64) -> f64 {
    let decel = -limits.linear[0];
    let held = v.abs() * horizon;
    if decel <= 0.0 {
        return held;
    }
    held.min((h * v.abs() + v * v / (2.0 * decel)) * (1.0 + 1e-9))
}

/// The rows of a plan of horizon `n` about u* = `u_op`, steps of `h` s, after `previous`.
pub fn rows(
    limits: &AccelerationLimits,
    h: f64,
    n: usize,
    u_op: &Input,
    previous: Option<&Input>,
    out: &mut Vec<ExtraRow>,
) {
    let [a_min, a_max] = limits.linear;
    let alpha = limits.angular * h;
    let row = |step: usize, input: [f64; 2], previous: [f64; 2], bound: f64| ExtraRow {
        step,
        state: [0.0; 3],
        input,
        previous,
        bound,
    };
    match previous {
        Some(p) => {
            let (dv, dw) = (p[0] - u_op[0], p[1] - u_op[1]);
            out.push(row(0, [1.0, 0.0], [0.0; 2], a_max * h + dv));
            out.push(row(0, [-1.0, 0.0], [0.0; 2], -(a_min * h + dv)));
            out.push(row(0, [0.0, 1.0], [0.0; 2], alpha + dw));
            out.push(row(0, [0.0, -1.0], [0.0; 2], alpha - dw));
        }
        None => out.extend((0..4).map(|_| row(0, [0.0; 2], [0.0; 2], 1.0))),
    }
    for j in 1..n {
        out.push(row(j, [1.0, 0.0], [-1.0, 0.0], a_max * h));
        out.push(row(j, [-1.0, 0.0], [1.0, 0.0], -a_min * h));
        out.push(row(j, [0.0, 1.0], [0.0, -1.0], alpha));
        out.push(row(j, [0.0, -1.0], [0.0, 1.0], alpha));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rows_are_the_limits_on_consecutive_inputs() {
        let limits = AccelerationLimits {
            linear: [-1.0, 0.3],
            angular: 2.84,
        };
        let (h, u_op, prev) = (0.1, Input::new(0.5, 0.0), Input::new(0.45, 0.1));
        let mut out = Vec::new();
        rows(&limits, h, 3, &u_op, Some(&prev), &mut out);
        assert_eq!(out.len(), row_count(3));
        // A plan as deltas; each row holds exactly when its limit does.
        let check = |du: &[Input]| {
            out.iter().all(|r| {
                let mut lhs = r.input[0] * du[r.step][0] + r.input[1] * du[r.step][1];
                if r.step > 0 {
                    lhs += r.previous[0] * du[r.step - 1][0] + r.previous[1] * du[r.step - 1][1];
                }
                lhs <= r.bound + 1e-12
            })
        };
        let within = |du: &[Input]| {
            let mut last = prev;
            du.iter().all(|d| {
                let u = u_op + d;
                let ok = limits.allows(&u, &last, h, 1e-12);
                last = u;
                ok
            })
        };
        for du in [
            vec![
                Input::new(-0.05, 0.1),
                Input::new(-0.02, 0.3),
                Input::new(0.01, 0.1),
            ],
            vec![
                Input::new(-0.01, 0.1),
                Input::new(-0.05, 0.1),
                Input::new(0.0, 0.1),
            ],
            vec![
                Input::new(-0.2, 0.1),
                Input::new(-0.2, 0.1),
                Input::new(-0.2, 0.1),
            ],
            vec![
                Input::new(-0.05, 0.5),
                Input::new(-0.05, 0.5),
                Input::new(-0.05, 0.5),
            ],
            vec![
                Input::new(-0.05, 0.1),
                Input::new(0.0, 0.1),
                Input::new(0.1, 0.1),
            ],
        ] {
            assert_eq!(check(&du), within(&du), "{du:?}");
        }
        let mut free = Vec::new();
        rows(&limits, h, 2, &u_op, None, &mut free);
        assert!(free[..4]
            .iter()
            .all(|r| r.input == [0.0; 2] && r.bound == 1.0));
    }

    #[test]
    fn the_braking_bound_covers_every_discrete_stop() {
        let limits = AccelerationLimits {
            linear: [-1.0, 0.3],
            angular: 2.0,
        };
        let h = 0.1;
        for (lo, hi) in [(0.0, 1.0), (0.2, 0.7), (-0.5, 0.5)] {
            let b = Braking::new(&limits, h, lo, hi).unwrap();
            for i in 0..=100 {
                let v: f64 = lo + (hi - lo) * i as f64 / 100.0;
                // The discrete ramp from v: v_i = (|v| − i h)_+, i ≥ 1.
                let (mut moved, mut t, mut s) = (0.0, 0.0, v.abs());
                while s > 0.0 {
                    s = (s - h).max(0.0);
                    moved += s * h;
                    t += h;
                }
                assert!(moved <= b.distance(v), "{v}: {moved} > {}", b.distance(v));
                assert!(t <= b.time + 1e-12, "{v}: {t}");
            }
        }
        let none = AccelerationLimits {
            linear: [0.0, 0.3],
            angular: 2.0,
        };
        assert!(Braking::new(&none, h, 0.0, 1.0).is_none());
        assert_eq!(braking_reach(&none, h, 0.5, 2.0), 1.0);
        assert!(
            (braking_reach(&limits, h, 0.5, 2.0) - (0.05 + 0.125) * (1.0 + 1e-9)).abs() < 1e-15
        );
    }

    #[test]
    fn a_fallback_input_is_moved_within_reach() {
        let limits = AccelerationLimits {
            linear: [-1.0, 0.3],
            angular: 2.0,
        };
        let prev = Input::new(0.8, 0.0);
        let u = limits.reachable(&Input::new(0.0, 1.0), &prev, 0.1);
        assert!((u[0] - 0.7).abs() < 1e-15 && (u[1] - 0.2).abs() < 1e-15);
        assert!(limits.allows(&u, &prev, 0.1, 1e-12));
        assert_eq!(
            limits.reachable(&Input::new(0.75, 0.1), &prev, 0.1),
            Input::new(0.75, 0.1)
        );
    }
}
