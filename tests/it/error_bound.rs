//! Integration tests for `zonoplan::core::error_bound`: Algorithm 1 (thesis §5.4.1), the
//! sequential estimation of the Lagrange remainders L_{k+j} (5.48)–(5.61) over the
//! reachable estimates T̃_{k+j} (5.64)–(5.66), in the `thesis` and `sound` readings of
//! docs/thesis-reading.md.

use std::f64::consts::{FRAC_PI_4, PI};
use std::ops::ControlFlow;

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use zonoplan::core::config::{ErrorBoundMode, InputLimits, PlannerConfig, Walls};
use zonoplan::core::conic::SolveOutcome;
use zonoplan::core::error_bound::{
    estimate, input_set, model_error_set, reachable_estimates, ErrorBoundInput,
};
use zonoplan::core::mpc::QpSettings;
use zonoplan::core::session::{
    run_session, AppliedRule, MeasurementUpdate, SessionSpec, SessionStep,
};
use zonoplan::core::unicycle::{discretize, flow, Input, LinearModel, State};
use zonoplan::core::zonotope::Zonotope;

use crate::support::sample::{
    corner, limits_box, random_in_box, uniform_coefficients, vertex_coefficients, Sampler,
};

const MODES: [ErrorBoundMode; 2] = [ErrorBoundMode::Thesis, ErrorBoundMode::Sound];

/// Everything an `ErrorBoundInput` borrows.
#[derive(Debug)]
struct Case {
    delta_set: Zonotope,
    x_op: State,
    u_op: Input,
    limits: InputLimits,
    model: LinearModel,
    step: f64,
}

impl Case {
    fn new(delta_set: Zonotope, x_op: State, u_op: Input, limits: InputLimits, h: f64) -> Self {
        let model = discretize(&x_op, &u_op, h);
        Self {
            delta_set,
            x_op,
            u_op,
            limits,
            model,
            step: h,
        }
    }

    fn input(&self, mode: ErrorBoundMode, horizon: usize) -> ErrorBoundInput<'_> {
        self.input_for(&self.delta_set, mode, horizon)
    }

    fn input_for<'a>(
        &'a self,
        set: &'a Zonotope,
        mode: ErrorBoundMode,
        horizon: usize,
    ) -> ErrorBoundInput<'a> {
        ErrorBoundInput {
            delta_set: set,
            x_op: &self.x_op,
            u_op: &self.u_op,
            limits: self.limits.input_box(),
            model: &self.model,
            step: self.step,
            horizon,
            mode,
        }
    }
}

fn rel_close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-15
}

/// Random data in realistic ranges: a delta set T_k with 1..6 generators (θ spread up to
/// ~0.3 rad), θ* ∈ [−4, 4], v* ∈ [0, 2], ω* as given, dv_max ∈ (0, 1.5], dω_max ∈ (0, 1.2],
/// h ∈ (0.01, 0.5].
fn case_strategy(omega: std::ops::Range<f64>) -> impl Strategy<Value = Case> {
    (
        prop::array::uniform3(-0.3f64..0.3),
        prop::collection::vec(prop::array::uniform3(-0.05f64..0.05), 1..6),
        -4.0f64..4.0,
        0.0f64..2.0,
        omega,
        0.01f64..1.5,
        0.01f64..1.2,
        0.01f64..=0.5,
    )
        .prop_map(|(c, gens, theta, v, w, dv, dw, h)| {
            let g = DMatrix::from_fn(3, gens.len(), |i, j| gens[j][i]);
            let set = Zonotope::new(DVector::from_column_slice(&c), g).unwrap();
            Case::new(
                set,
                State::new(0.3, -0.2, theta),
                Input::new(v, w),
                InputLimits {
                    dv_max: dv,
                    dw_max: dw,
                },
                h,
            )
        })
}

// ---------------------------------------------------------------------------------------
// (a) the θ recursion of `estimate` versus the full reachable sets (5.66)
// ---------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// (5.66) restricted to θ: A_k's θ row is [0, 0, 1], B_k's is [0, h], c_U = [dv/2, 0]
    /// and L has no θ part, so T̃_{k+j} has θ centre c_0 + j·drift_θ and θ radius
    /// d_0 + j·h·dω_max. `estimate` uses that shortcut; the full sets must agree, and L_{k+j}
    /// computed from the full T̃_{k+j} must equal the j-th entry of `estimate`.
    #[test]
    fn theta_recursion_agrees_with_reachable_sets(case in case_strategy(-1.5..1.5)) {
        let horizon = 8;
        for mode in MODES {
            let input = case.input(mode, horizon);
            let hw = estimate(&input);
            prop_assert_eq!(hw.len(), horizon + 1);
            // L_{k+j} exactly as `estimate` returns it (no θ part, (5.61)).
            let sets = reachable_estimates(&input, &hw);
            prop_assert_eq!(sets.len(), horizon + 1);
            let c0 = case.delta_set.center()[2];
            let d0 = case.delta_set.radius()[2];
            let drift_theta = if mode == ErrorBoundMode::Sound { case.u_op[1] * case.step } else { 0.0 };
            for (j, t) in sets.iter().enumerate() {
                let jf = j as f64;
                let c = t.center()[2];
                let d = t.radius()[2];
                prop_assert!((c - (c0 + jf * drift_theta)).abs() <= 1e-12,
                    "{:?} j={}: θ centre {} vs {}", mode, j, c, c0 + jf * drift_theta);
                let d_expected = d0 + jf * case.step * case.limits.dw_max;
                prop_assert!(rel_close(d, d_expected, 1e-12),
                    "{:?} j={}: θ radius {} vs {}", mode, j, d, d_expected);
                // Algorithm 1 on T̃_{k+j} alone (horizon 0) gives L_{k+j}.
                let single = estimate(&case.input_for(t, mode, 0));
                prop_assert_eq!(single.len(), 1);
                for i in 0..3 {
                    prop_assert!(rel_close(single[0][i], hw[j][i], 1e-12),
                        "{:?} j={} i={}: {} from T̃ vs {} from the recursion",
                        mode, j, i, single[0][i], hw[j][i]);
                }
            }
        }
    }
}

#[test]
fn reachable_estimate_is_eq_5_66() {
    // T̃_{k+1} = ([A G_T, B G_U, G_L], A c_T + B c_U + c_L (+ drift in sound mode)).
    let set = Zonotope::new(
        DVector::from_vec(vec![0.01, -0.02, 0.05]),
        DMatrix::from_row_slice(3, 2, &[0.01, 0.002, -0.003, 0.01, 0.004, 0.01]),
    )
    .unwrap();
    let case = Case::new(
        set.clone(),
        State::new(0.0, 0.0, 1.1),
        Input::new(0.05, 0.2),
        InputLimits {
            dv_max: 1.0,
            dw_max: FRAC_PI_4,
        },
        0.1,
    );
    for mode in MODES {
        let input = case.input(mode, 3);
        let hw = estimate(&input);
        let sets = reachable_estimates(&input, &hw);
        assert_eq!(sets[0], set, "T̃_k = T_k");
        let a = DMatrix::from_column_slice(3, 3, case.model.a.as_slice());
        let b = DMatrix::from_column_slice(3, 2, case.model.b.as_slice());
        let u = input_set(case.limits.input_box());
        // (5.64): U = (diag(dv/2, dω), [dv/2, 0]).
        assert_eq!(
            u.generators(),
            &DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, FRAC_PI_4])
        );
        assert_eq!(u.center(), &DVector::from_vec(vec![0.5, 0.0]));
        let l0 = model_error_set(&hw[0]);
        let mut g = DMatrix::zeros(3, 2 + 2 + 3);
        g.columns_mut(0, 2).copy_from(&(&a * set.generators()));
        g.columns_mut(2, 2).copy_from(&(&b * u.generators()));
        g.columns_mut(4, 3).copy_from(l0.generators());
        let mut c = &a * set.center() + &b * u.center() + l0.center();
        if mode == ErrorBoundMode::Sound {
            c += DVector::from_column_slice(case.model.drift.as_slice());
        }
        assert!((sets[1].generators() - &g).amax() < 1e-15, "{mode:?}");
        assert!((sets[1].center() - &c).amax() < 1e-15, "{mode:?}");
        // (5.61): L = (diag(h l_x, h l_y, 0), 0).
        assert_eq!(l0.center(), &DVector::zeros(3));
        assert_eq!(l0.generators()[(0, 0)], hw[0][0]);
        assert_eq!(l0.generators()[(1, 1)], hw[0][1]);
        assert_eq!(l0.generators()[(2, 2)], hw[0][2]);
    }
}

/// The largest |θ error| of the one-step model, x* + A (x − x*) + B du (+ the drift when
/// `with_drift`), against the exact flow, over states of `set` + x* (vertices and random
/// points) and inputs of U (corners and random points).
fn theta_model_error(case: &Case, set: &Zonotope, with_drift: bool) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(0x7e7a_0001);
    let u_box = limits_box(case.limits);
    let sampler = Sampler::new(&set.translate(&DVector::from_column_slice(case.x_op.as_slice())));
    let mut starts = vertex_coefficients(&sampler.columns, &mut rng);
    starts.extend((0..2_000).map(|_| uniform_coefficients(sampler.columns.len(), &mut rng)));
    let mut worst = 0.0f64;
    for (i, xi) in starts.iter().enumerate() {
        let x = sampler.at(xi);
        let du = if i % 2 == 0 {
            corner(&u_box, i / 2 % 4)
        } else {
            random_in_box(&u_box, &mut rng)
        };
        let exact = flow(&x, &(case.u_op + du), case.step);
        let model = case.model.step(&(x - case.x_op), &du, with_drift) + case.x_op;
        worst = worst.max((exact[2] - model[2]).abs());
    }
    worst
}

/// T_k = 0.01-box, x* = (0, 0, 1), u* = (0.05, 0), the default U, h = 0.1.
fn small_box_case() -> Case {
    Case::new(
        Zonotope::axis_box(DVector::zeros(3), &DVector::from_element(3, 0.01)),
        State::new(0.0, 0.0, 1.0),
        Input::new(0.05, 0.0),
        PlannerConfig::default().input_limits,
        0.1,
    )
}

/// (5.61): G_L = diag(h l_1, h l_2, 0). The θ half-width 0 is a valid bound only because θ
/// has no linearisation error (θ̇ = ω is linear): the exact one-step θ equals the model's
/// up to rounding, in both readings, at every horizon index's reachable estimate.
#[test]
fn the_theta_row_has_no_linearisation_error() {
    let case = small_box_case();
    for mode in MODES {
        let input = case.input(mode, 6);
        let hw = estimate(&input);
        for (j, set) in reachable_estimates(&input, &hw).iter().enumerate() {
            let e = theta_model_error(&case, set, mode.keeps_drift());
            // θ ≈ 1 rad: a few ulps.
            assert!(
                e <= 1e-14,
                "{mode:?} j={j}: exact θ differs from the model's by {e:e}"
            );
        }
    }
}

/// Sound mode's rounding inflation of the x and y bounds must not give L a θ part, or
/// `reachable_estimates` (which adds L) and the θ recursion of `estimate` would disagree by
/// j·1e-12 in the θ radius: the full T̃ θ radius equals the recursion's d_0 + j h dω_max.
#[test]
fn sound_theta_radius_grows_by_h_dw_max_only() {
    let case = small_box_case();
    let input = case.input(ErrorBoundMode::Sound, 6);
    let hw = estimate(&input);
    let sets = reachable_estimates(&input, &hw);
    for (j, t) in sets.iter().enumerate() {
        let d = 0.01 + j as f64 * 0.1 * FRAC_PI_4;
        assert!(rel_close(t.radius()[2], d, 1e-14), "j={j}");
    }
}

// ---------------------------------------------------------------------------------------
// The formulas of (5.51)/(5.52) with the Hessians (5.55)/(5.56), by hand
// ---------------------------------------------------------------------------------------

/// max |cos| and |sin| over [lo, hi] ⊂ (0, π): |cos| falls then rises (largest at an
/// endpoint), sin rises to 1 at π/2 then falls.
fn cos_sin_max_in_upper_half(lo: f64, hi: f64) -> (f64, f64) {
    assert!(0.0 < lo && hi < PI);
    let mc = lo.cos().abs().max(hi.cos().abs());
    let ms = if lo <= PI / 2.0 && PI / 2.0 <= hi {
        1.0
    } else {
        lo.sin().max(hi.sin())
    };
    (mc, ms)
}

#[test]
fn first_steps_of_the_default_scenario_match_hand_computation() {
    // X_0 of Table 6.1: centre [0, 0, 2π/5], G = 0.01 I₃; x* = x_0, u* = [0.05, 0];
    // U: dv ≤ 1, |dω| ≤ π/4; h = 0.1. T_0 = X_0 − x* has centre 0.
    let theta = 0.4 * PI;
    let (h, dv, dw, v_op) = (0.1, 1.0, FRAC_PI_4, 0.05);
    let case = Case::new(
        Zonotope::axis_box(DVector::zeros(3), &DVector::from_element(3, 0.01)),
        State::new(0.0, 0.0, theta),
        Input::new(v_op, 0.0),
        InputLimits {
            dv_max: dv,
            dw_max: dw,
        },
        h,
    );
    let thesis = estimate(&case.input(ErrorBoundMode::Thesis, 4));
    let sound = estimate(&case.input(ErrorBoundMode::Sound, 4));
    for j in 0..=4 {
        let d = 0.01 + j as f64 * h * dw;
        // thesis: γ_θ = d, θ_ζ ∈ θ* ± d, v_ζ ∈ [0, dv], γ_v = dv.
        let (mc, ms) = cos_sin_max_in_upper_half(theta - d, theta + d);
        let lx = 0.5 * (dv * mc * d * d + 2.0 * ms * d * dv);
        let ly = 0.5 * (dv * ms * d * d + 2.0 * mc * d * dv);
        assert!(rel_close(thesis[j][0], h * lx, 1e-12), "thesis j={j} l_x");
        assert!(rel_close(thesis[j][1], h * ly, 1e-12), "thesis j={j} l_y");
        // sound: θ range θ* ± d hulled with θ* and widened by h·[−dω, dω]; γ_θ its
        // largest distance from θ*; v_ζ ∈ [v*, v* + dv].
        let g = d + h * dw;
        let (mc, ms) = cos_sin_max_in_upper_half(theta - g, theta + g);
        let vm = v_op + dv;
        let lx = 0.5 * (vm * mc * g * g + 2.0 * ms * g * dv);
        let ly = 0.5 * (vm * ms * g * g + 2.0 * mc * g * dv);
        // Sound bounds are inflated by 1e-9 relative (plus 1e-12) against rounding.
        assert!(rel_close(sound[j][0], h * lx, 2e-9), "sound j={j} l_x");
        assert!(rel_close(sound[j][1], h * ly, 2e-9), "sound j={j} l_y");
        assert!(sound[j][0] >= h * lx && sound[j][1] >= h * ly);
    }
}

// ---------------------------------------------------------------------------------------
// (b) Tables 6.5 and 6.6: the second step of the q_x = 0.15 run in thesis mode
// ---------------------------------------------------------------------------------------

/// Runs the wall-0.15 scenario of §6.3 (Table 6.1 defaults, q = [0.15, 1e99]) in thesis
/// mode and returns the first two steps.
fn wall_015_first_two_steps() -> (SessionStep, SessionStep) {
    let config = PlannerConfig {
        error_bound: ErrorBoundMode::Thesis,
        ..PlannerConfig::default()
    };
    let g = DMatrix::from_diagonal_element(3, 3, 0.01);
    let spec = SessionSpec {
        initial_state: Zonotope::new(DVector::from_vec(vec![0.0, 0.0, 0.4 * PI]), g.clone())
            .unwrap(),
        reference: [0.15, 2.0],
        walls: Walls::new(None, Some(0.15), None, Some(1e99)),
        obstacles: vec![],
        path: None,
        config,
        duration: 3.0,
        measurement_generators: g,
        update: MeasurementUpdate::Replace,
        measurement_seed: 0,
        failure: None,
    };
    let mut steps = Vec::new();
    let outcome = run_session(&spec, QpSettings::default(), |s| {
        steps.push(s);
        if steps.len() == 2 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    assert!(!outcome.completed, "the callback stopped the run");
    let second = steps.pop().unwrap();
    let first = steps.pop().unwrap();
    (first, second)
}

#[test]
fn table_6_5_model_error_of_the_second_iteration() {
    let (first, step) = wall_015_first_two_steps();
    assert_eq!(step.k, 1);
    // X_1 = M_1 = (0.01 I, φ(x_0, u_0)) (Chapter 6, "replace").
    let x0 = State::new(0.0, 0.0, 0.4 * PI);
    let x1 = flow(&x0, &first.control, 0.1);
    let c = step.state.center();
    assert!((State::new(c[0], c[1], c[2]) - x1).amax() < 1e-15);
    assert_eq!(
        step.state.generators(),
        &DMatrix::from_diagonal_element(3, 3, 0.01)
    );
    // Table 6.5 (generator diagonal of L_{k+j}, j = 0..4).
    let lx = [9.759e-04, 0.00888, 0.0172, 0.0260, 0.0352];
    let ly = [2.480e-04, 0.00321, 0.00794, 0.0144, 0.0225];
    let l = &step.plan.qp.model_error_sets();
    assert_eq!(l.len(), 5);
    for j in 0..5 {
        let g = l[j].generators();
        let (gx, gy, gt) = (g[(0, 0)], g[(1, 1)], g[(2, 2)]);
        assert!(
            (gx - lx[j]).abs() <= 0.01 * lx[j],
            "l_x(k+{j}) = {gx}, Table 6.5: {}",
            lx[j]
        );
        assert!(
            (gy - ly[j]).abs() <= 0.01 * ly[j],
            "l_y(k+{j}) = {gy}, Table 6.5: {}",
            ly[j]
        );
        assert_eq!(gt, 0.0, "l_θ = 0");
    }
    // The same numbers from Algorithm 1 directly on X_1 − x* with x* = x_1.
    let case = Case::new(
        step.state
            .translate(&-DVector::from_column_slice(x1.as_slice())),
        x1,
        Input::new(0.05, 0.0),
        PlannerConfig::default().input_limits,
        0.1,
    );
    let hw = estimate(&case.input(ErrorBoundMode::Thesis, 4));
    for j in 0..5 {
        let g = l[j].generators();
        assert!(rel_close(g[(0, 0)], hw[j][0], 1e-12));
        assert!(rel_close(g[(1, 1)], hw[j][1], 1e-12));
    }
}

#[test]
fn table_6_6_plan_of_the_second_iteration() {
    let (_, step) = wall_015_first_two_steps();
    assert_eq!(step.status, SolveOutcome::Optimal);
    assert_eq!(step.applied, AppliedRule::Plan);
    let controls = step.plan.qp.controls.as_ref().expect("an optimal plan");
    assert_eq!(controls.len(), 4);
    let u_op = Input::new(0.05, 0.0);
    let dv = [1.000, 1.000, 0.627, 0.0];
    let dw = [0.785; 4];
    let round3 = |x: f64| (x * 1000.0).round() / 1000.0;
    for j in 0..4 {
        let du = controls[j] - u_op;
        assert_eq!(
            round3(du[0]),
            dv[j],
            "δv(k+{j}) = {}, Table 6.6: {}",
            du[0],
            dv[j]
        );
        assert_eq!(
            round3(du[1]),
            dw[j],
            "δω(k+{j}) = {}, Table 6.6: {}",
            du[1],
            dw[j]
        );
    }
    assert_eq!(step.control, controls[0]);
}

// ---------------------------------------------------------------------------------------
// (c) sound ≥ thesis and (d) growth with j
// ---------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// With u* = [v*, 0], v* ≥ 0 (how the planner linearises, docs/thesis-reading.md) every
    /// ingredient of the sound reading dominates the thesis reading: its θ range contains
    /// θ* + c ± d, γ_θ ≥ |c| + d ≥ d, max|v| = v* + dv ≥ dv. So the bounds dominate.
    #[test]
    fn sound_bounds_dominate_thesis_bounds(case in case_strategy(-1.5..1.5)) {
        let case = Case::new(
            case.delta_set.clone(),
            case.x_op,
            Input::new(case.u_op[0], 0.0),
            case.limits,
            case.step,
        );
        let thesis = estimate(&case.input(ErrorBoundMode::Thesis, 8));
        let sound = estimate(&case.input(ErrorBoundMode::Sound, 8));
        for j in 0..=8 {
            for i in 0..3 {
                prop_assert!(sound[j][i] >= thesis[j][i],
                    "j={} i={}: sound {} < thesis {}", j, i, sound[j][i], thesis[j][i]);
            }
        }
    }

    /// (5.66): T̃_{k+j} only grows with j, so L_{k+j} does too. In thesis mode for any
    /// u*; in sound mode for |ω*| ≤ dω_max (then the θ ranges are nested).
    #[test]
    fn bounds_grow_with_the_horizon_index(case in case_strategy(-1.5..1.5)) {
        for mode in MODES {
            let case = if mode == ErrorBoundMode::Sound {
                let w = case.u_op[1].clamp(-case.limits.dw_max, case.limits.dw_max);
                Case::new(case.delta_set.clone(), case.x_op, Input::new(case.u_op[0], w),
                    case.limits, case.step)
            } else {
                Case::new(case.delta_set.clone(), case.x_op, case.u_op, case.limits, case.step)
            };
            let hw = estimate(&case.input(mode, 8));
            // Non-strict: with ω* = ±dω_max one end of the θ range stays put and a bound
            // can stay constant, equal up to rounding (hence the 1e-12 relative slack).
            for j in 0..8 {
                for i in 0..2 {
                    prop_assert!(hw[j + 1][i] >= hw[j][i] * (1.0 - 1e-12),
                        "{:?} j={} i={}: {} then {}", mode, j, i, hw[j][i], hw[j + 1][i]);
                }
            }
        }
    }
}

#[test]
fn bounds_grow_strictly_in_the_default_scenario() {
    let case = Case::new(
        Zonotope::axis_box(DVector::zeros(3), &DVector::from_element(3, 0.01)),
        State::new(0.0, 0.0, 0.4 * PI),
        Input::new(0.05, 0.0),
        PlannerConfig::default().input_limits,
        0.1,
    );
    for mode in MODES {
        let hw = estimate(&case.input(mode, 8));
        for j in 0..8 {
            assert!(hw[j + 1][0] > hw[j][0], "{mode:?} l_x j={j}");
            assert!(hw[j + 1][1] > hw[j][1], "{mode:?} l_y j={j}");
        }
    }
}
