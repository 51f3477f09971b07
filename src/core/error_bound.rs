//! Algorithm 1 (thesis §5.4.1, eqs. (5.48)–(5.67)): sequential estimation of the Lagrange
//! remainder L_{k+j}, j = 0..N, over the reachable sets T̃_{k+j} of the delta model under
//! every input in U.
//!
//! The Hessians (5.55)/(5.56) depend on (θ, v) only, and the θ row of A_k is [0, 0, 1]
//! while B_k's is [0, h]; so the θ interval of T̃_{k+j} — all that (5.51) needs — follows
//! the exact recursion c_{j+1} = c_j + drift_θ, d_{j+1} = d_j + h·dω_max. The full sets
//! (5.66) are available from [`reachable_estimates`] (figures, tests), and a test checks the
//! two agree.

use nalgebra::{DMatrix, DVector};

use super::config::{ErrorBoundMode, InputBox, PlannerConfig};
use super::interval::{max_abs_cos, max_abs_sin, max_abs_v_cos, max_abs_v_sin, Interval};
use super::unicycle::{Input, LinearModel, State};
use super::zonotope::Zonotope;

/// Relative and absolute inflation of sound bounds, to absorb floating-point rounding.
const SOUND_INFLATION_REL: f64 = 1e-9;
const SOUND_INFLATION_ABS: f64 = 1e-12;

/// Inputs of Algorithm 1 for one control step.
#[derive(Debug, Clone, Copy)]
pub struct ErrorBoundInput<'a> {
    /// T_k: the current state set in delta coordinates (centre x_k − x*), (5.63)/(5.68).
    pub delta_set: &'a Zonotope,
    /// x*.
    pub x_op: &'a State,
    /// u*.
    pub u_op: &'a Input,
    /// U as bounds on du (5.64; `config.input_bounds` less u* when given).
    pub limits: InputBox,
    pub model: &'a LinearModel,
    /// h (s).
    pub step: f64,
    /// N.
    pub horizon: usize,
    pub mode: ErrorBoundMode,
}

/// The zonotope U of (5.64): (diag(dv_max/2, dω_max), [dv_max/2, 0]) for the thesis's
/// U; for any box of du, its centre and half-widths.
pub fn input_set(limits: InputBox) -> Zonotope {
    let (c, g) = (limits.center(), limits.half_widths());
    Zonotope::axis_box(
        DVector::from_vec(vec![c[0], c[1]]),
        &DVector::from_vec(vec![g[0], g[1]]),
    )
}

/// The Lagrange-remainder box of (5.51)/(5.61) for a θ-deviation interval c ± d
/// (relative to θ*): the half-widths [h l_x, h l_y, 0] of L.
fn remainder_half_widths(input: &ErrorBoundInput<'_>, c: f64, d: f64) -> State {
    let h = input.step;
    let theta_op = input.x_op[2];
    let (v_op, w_op) = (input.u_op[0], input.u_op[1]);
    let InputBox { lo, hi } = input.limits;
    // γ_v of (5.52): |c_v| + |g_v| of the input block of Z (5.67): max |dv| over U
    // (dv_max for the thesis's U).
    let gamma_v = lo[0].abs().max(hi[0].abs());
    let (theta_range, v_range, gamma_theta) = match input.mode {
        ErrorBoundMode::Thesis => {
            // docs/thesis-reading.md R13: γ_θ = d, θ_ζ ∈ θ* + [c − d, c + d], v_ζ ∈ [0, dv_max]
            // (U's dv range).
            let theta = Interval::centered(theta_op + c, d);
            (theta, Interval::new(lo[0], hi[0]), d)
        }
        // `tight` falls back to the sound plan, whose bounds these are.
        ErrorBoundMode::Sound | ErrorBoundMode::Tight => {
            // ζ lies on the segment from z* to z, so hull with θ*; and the remainder must
            // hold along the whole step, during which θ turns by t·ω, ω ∈ ω* + U's dω range.
            let start = Interval::centered(theta_op + c, d).hull(&Interval::point(theta_op));
            let turn = Interval::new(w_op + lo[1], w_op + hi[1]).hull(&Interval::point(0.0));
            let theta = start.add(&Interval::new(h * turn.lo, h * turn.hi));
            let gamma = theta.max_distance_from(theta_op);
            let v = Interval::new(v_op + lo[0], v_op + hi[0]).hull(&Interval::point(v_op));
            (theta, v, gamma)
        }
    };
    // (5.51) with the only non-zero entries of J_1 (5.55) and J_2 (5.56).
    let l_x = 0.5
        * (max_abs_v_cos(&v_range, &theta_range) * gamma_theta * gamma_theta
            + 2.0 * max_abs_sin(&theta_range) * gamma_theta * gamma_v);
    let l_y = 0.5
        * (max_abs_v_sin(&v_range, &theta_range) * gamma_theta * gamma_theta
            + 2.0 * max_abs_cos(&theta_range) * gamma_theta * gamma_v);
    // (5.61): the discrete-time generator is h·l.
    let mut half = State::new(h * l_x, h * l_y, 0.0);
    if input.mode != ErrorBoundMode::Thesis {
        // θ has no remainder (5.61): only the x and y half-widths are inflated.
        for r in half.iter_mut().take(2) {
            *r = *r * (1.0 + SOUND_INFLATION_REL) + SOUND_INFLATION_ABS;
        }
    }
    half
}

/// Algorithm 1: the half-widths of L_{k+j} = (diag(h l_x, h l_y, 0), 0), j = 0..N.
pub fn estimate(input: &ErrorBoundInput<'_>) -> Vec<State> {
    let mut out = Vec::with_capacity(input.horizon + 1);
    let gth = input.delta_set.generators().row(2);
    let mut c = input.delta_set.center()[2];
    let mut d: f64 = gth.iter().map(|g| g.abs()).sum();
    let drift_theta = if input.mode.keeps_drift() {
        input.model.drift[2]
    } else {
        0.0
    };
    // θ row of B_k·U: centre B_θ·c_U, half-width |B_θ|·g_U (for the thesis's U
    // c_U,ω = 0 and g_U = (dv_max/2, dω_max)).
    let b_theta_w = input.model.b[(2, 1)];
    let b_theta_v = input.model.b[(2, 0)];
    let (c_u, g_u) = (input.limits.center(), input.limits.half_widths());
    for j in 0..=input.horizon {
        out.push(remainder_half_widths(input, c, d));
        if j < input.horizon {
            // (5.66) restricted to θ: A's θ row is [0, 0, 1], L has no θ part.
            c += b_theta_v * c_u[0] + b_theta_w * c_u[1] + drift_theta;
            d += b_theta_v.abs() * g_u[0] + b_theta_w.abs() * g_u[1];
        }
    }
    out
}

/// Algorithm 1 for the step from X_k = `state` linearised about x* = `x_op` (`model`), with
/// u*, U, h and N from `config`: [`estimate`] on T_k = X_k − x* (5.63)/(5.68) in `mode`.
pub fn estimate_step(
    config: &PlannerConfig,
    state: &Zonotope,
    x_op: &State,
    model: &LinearModel,
    mode: ErrorBoundMode,
) -> Vec<State> {
    let delta_set = state.translate(&-DVector::from_column_slice(x_op.as_slice()));
    estimate(&ErrorBoundInput {
        delta_set: &delta_set,
        x_op,
        u_op: &config.operating_input,
        limits: config.input_set(),
        model,
        step: config.step,
        horizon: config.horizon,
        mode,
    })
}

/// L_{k+j} as a zonotope (5.61): centre 0, diagonal generators.
pub fn model_error_set(half_widths: &State) -> Zonotope {
    Zonotope::axis_box(
        DVector::zeros(3),
        &DVector::from_column_slice(half_widths.as_slice()),
    )
}

/// The full reachable estimates T̃_{k+j}, j = 0..N (5.65)–(5.66), with the L sets from
/// [`estimate`]. Used for figures (thesis Fig. 6.7) and to check the θ recursion.
pub fn reachable_estimates(input: &ErrorBoundInput<'_>, half_widths: &[State]) -> Vec<Zonotope> {
    let a = DMatrix::from_column_slice(3, 3, input.model.a.as_slice());
    let b = DMatrix::from_column_slice(3, 2, input.model.b.as_slice());
    let bu = input_set(input.limits).linear_map(&b);
    let drift = if input.mode.keeps_drift() {
        DVector::from_column_slice(input.model.drift.as_slice())
    } else {
        DVector::zeros(3)
    };
    let mut sets = Vec::with_capacity(input.horizon + 1);
    let mut t = input.delta_set.clone();
    for j in 0..=input.horizon {
        sets.push(t.clone());
        if j < input.horizon {
            t = t
                .affine_map(&a, &drift)
                .minkowski_sum(&bu)
                .minkowski_sum(&model_error_set(&half_widths[j]));
        }
    }
    sets
}

#[cfg(test)]
mod tests {
    use nalgebra::DMatrix;

    use super::*;
    use crate::core::unicycle::discretize;

    #[test]
    fn estimate_step_is_estimate_on_the_delta_set() {
        let config = PlannerConfig {
            horizon: 6,
            ..PlannerConfig::default()
        };
        let state = Zonotope::new(
            DVector::from_vec(vec![0.1, -0.2, 1.2]),
            DMatrix::from_diagonal_element(3, 3, 0.01),
        )
        .expect("3 x 3 generators");
        let x_op = State::new(0.05, -0.1, 1.0);
        let model = discretize(&x_op, &config.operating_input, config.step);
        let delta_set = Zonotope::new(
            DVector::from_vec(vec![0.1 - 0.05, -0.2 + 0.1, 1.2 - 1.0]),
            DMatrix::from_diagonal_element(3, 3, 0.01),
        )
        .expect("3 x 3 generators");
        for mode in [ErrorBoundMode::Sound, ErrorBoundMode::Thesis] {
            let by_hand = estimate(&ErrorBoundInput {
                delta_set: &delta_set,
                x_op: &x_op,
                u_op: &config.operating_input,
                limits: config.input_set(),
                model: &model,
                step: config.step,
                horizon: config.horizon,
                mode,
            });
            let half_widths = estimate_step(&config, &state, &x_op, &model, mode);
            assert_eq!(half_widths.len(), config.horizon + 1);
            assert_eq!(half_widths, by_hand, "{mode:?}");
        }
    }
}
