//! The steering limit of an Ackermann vehicle as QP rows (docs/ackermann.md): with
//! v_j = v* + dv_j, ω_j = ω* + dω_j and the direction s_j ∈ {+1, −1} of step j,
//! |ω_j| ≤ κ s_j v_j is
//!
//!   dω_j − s_j κ dv_j ≤ s_j κ v* − ω*,   −dω_j − s_j κ dv_j ≤ s_j κ v* + ω*,
//!
//! two rows per predicted input, exact (no linearisation). Their sum is s_j v_j ≥ 0: the
//! rows also hold the step to its direction. |ω| ≤ κ|v| itself is not convex (two cones
//! meeting at v = 0), so each step plans in the cone of its direction
//! ([`directions`]); both contain the stop.

use super::qp::ExtraRow;
use super::unicycle::Input;

/// Rows per plan of horizon N.
pub fn row_count(horizon: usize) -> usize {
    2 * horizon
}

/// The rows of the module docs for the directions `s` (one per step) and curvature limit
/// `kappa`, about u*.
pub fn rows(kappa: f64, s: &[f64], u_op: &Input, out: &mut Vec<ExtraRow>) {
    for (j, &s) in s.iter().enumerate() {
        let slope = s * kappa;
        let row = |input: [f64; 2], bound: f64| ExtraRow {
            step: j,
            state: [0.0; 3],
            input,
            previous: [0.0; 2],
            bound,
        };
        out.push(row([-slope, 1.0], slope * u_op[0] - u_op[1]));
        out.push(row([-slope, -1.0], slope * u_op[0] + u_op[1]));
    }
}

/// The direction of each of `n` steps: forward (+1) when U has no v < 0, reverse (−1) when
/// it has no v > 0; else the sign of the nominal speed v̄_j of `nominal` (the previous plan,
/// shifted), and where that is 0 or unknown the side of the vehicle's heading `heading` the
/// step's reference lies on (`ahead[j]`: (r_j − p)·(cos θ, sin θ), forward when ≥ 0).
pub fn directions(
    (v_lo, v_hi): (f64, f64),
    nominal: Option<&[Input]>,
    ahead: impl Fn(usize) -> f64,
    n: usize,
) -> Vec<f64> {
    (0..n)
        .map(|j| {
            if v_lo >= 0.0 {
                return 1.0;
            }
            if v_hi <= 0.0 {
                return -1.0;
            }
            match nominal.and_then(|u| u.get(j)).map(|u| u[0]) {
                Some(v) if v > 0.0 => 1.0,
                Some(v) if v < 0.0 => -1.0,
                _ if ahead(j) >= 0.0 => 1.0,
                _ => -1.0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rows_hold_the_cone_of_the_direction_and_nothing_else() {
        let (kappa, u_op) = (2.0, Input::new(0.05, 0.1));
        let mut out = Vec::new();
        rows(kappa, &[1.0, -1.0], &u_op, &mut out);
        assert_eq!(out.len(), row_count(2));
        let holds = |j: usize, u: Input| {
            let du = [u[0] - u_op[0], u[1] - u_op[1]];
            out.iter()
                .filter(|r| r.step == j)
                .all(|r| r.room([0.0; 3], du, [0.0; 2]) >= -1e-12)
        };
        // Forward: |ω| ≤ 2v, v ≥ 0.
        assert!(holds(0, Input::new(0.5, 1.0)));
        assert!(holds(0, Input::new(0.5, -1.0)));
        assert!(holds(0, Input::new(0.0, 0.0)));
        assert!(!holds(0, Input::new(0.5, 1.01)));
        assert!(!holds(0, Input::new(-0.5, 0.0)));
        // Reverse: |ω| ≤ −2v, v ≤ 0.
        assert!(holds(1, Input::new(-0.5, 1.0)));
        assert!(holds(1, Input::new(-0.5, -1.0)));
        assert!(!holds(1, Input::new(-0.5, -1.01)));
        assert!(!holds(1, Input::new(0.5, 0.0)));
    }

    #[test]
    fn directions_follow_u_then_the_nominal_then_the_reference() {
        let ahead = |j: usize| if j == 2 { -1.0 } else { 1.0 };
        assert_eq!(directions((0.0, 1.0), None, ahead, 3), vec![1.0; 3]);
        assert_eq!(directions((-1.0, 0.0), None, ahead, 3), vec![-1.0; 3]);
        let nominal = [
            Input::new(-0.2, 0.0),
            Input::new(0.0, 0.0),
            Input::new(0.0, 0.0),
        ];
        assert_eq!(
            directions((-1.0, 1.0), Some(&nominal), ahead, 3),
            vec![-1.0, 1.0, -1.0]
        );
    }
}
