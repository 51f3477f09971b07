//! Integration tests for `zonoplan::core::unicycle`: the unicycle (4.1)/(5.33), its exact
//! zero-order-hold flow, the linearisation (5.35)–(5.38) and the discretisation
//! (5.39)–(5.47).
//!
//! The exact flow is checked against an adaptive Dormand–Prince 5(4) integration (the
//! thesis used MATLAB's ode45, which is the same method), A_k and B_k against nalgebra's
//! matrix exponential of M h (5.43)–(5.46), and the Jacobians against central finite
//! differences.

use nalgebra::{Matrix3, Matrix3x2, SMatrix, Vector3};
use proptest::prelude::*;
use zonoplan::core::unicycle::{
    augmented_matrix, continuous_jacobians, discretize, dynamics, flow, flow_and_jacobians,
    flow_jacobians, sinc, sinc_derivative, Input, State,
};

// ---------------------------------------------------------------------------------------
// A small adaptive Dormand–Prince 5(4) integrator (local extrapolation, FSAL not used)
// ---------------------------------------------------------------------------------------

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights (the propagated solution).
/// Dormand–Prince is "first same as last": they are the last stage's row of A.
const B5: [f64; 7] = [A[6][0], A[6][1], A[6][2], A[6][3], A[6][4], A[6][5], 0.0];
/// Embedded 4th-order weights (for the error estimate).
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Integrates y' = f(t, y) from t0 to t1 with error control (mixed abs/rel tolerance).
pub fn dopri5<const N: usize>(
    f: impl Fn(f64, &SMatrix<f64, N, 1>) -> SMatrix<f64, N, 1>,
    t0: f64,
    y0: SMatrix<f64, N, 1>,
    t1: f64,
    atol: f64,
    rtol: f64,
) -> SMatrix<f64, N, 1> {
    let span = t1 - t0;
    let mut t = t0;
    let mut y = y0;
    let mut dt = span / 100.0;
    let mut steps = 0;
    while t < t1 {
        steps += 1;
        assert!(steps < 1_000_000, "dopri5: too many steps");
        if t + dt > t1 {
            dt = t1 - t;
        }
        let mut k = [SMatrix::<f64, N, 1>::zeros(); 7];
        for s in 0..7 {
            let mut ys = y;
            for (l, ks) in k.iter().enumerate().take(s) {
                ys += dt * A[s][l] * ks;
            }
            k[s] = f(t + C[s] * dt, &ys);
        }
        let mut y5 = y;
        let mut err = SMatrix::<f64, N, 1>::zeros();
        for s in 0..7 {
            y5 += dt * B5[s] * k[s];
            err += dt * (B5[s] - B4[s]) * k[s];
        }
        // RMS error norm scaled by the tolerance, as in Hairer–Nørsett–Wanner.
        let mut e2 = 0.0;
        for i in 0..N {
            let sc = atol + rtol * y[i].abs().max(y5[i].abs());
            e2 += (err[i] / sc).powi(2);
        }
        let e = (e2 / N as f64).sqrt();
        if e <= 1.0 {
            t += dt;
            y = y5;
        }
        let factor = if e == 0.0 {
            5.0
        } else {
            (0.9 * e.powf(-0.2)).clamp(0.2, 5.0)
        };
        dt *= factor;
        if t >= t1 || (t1 - t) <= 1e-15 * span.abs() {
            break;
        }
    }
    y
}

/// x(h) of the autonomous ODE ẋ = f(x) from x(0) = `x`, by the adaptive integrator at the
/// tolerances every flow test of a model uses (absolute 1e-14, relative 1e-13).
pub fn integrate<const N: usize>(
    f: impl Fn(&SMatrix<f64, N, 1>) -> SMatrix<f64, N, 1>,
    x: &SMatrix<f64, N, 1>,
    h: f64,
) -> SMatrix<f64, N, 1> {
    dopri5(|_, s| f(s), 0.0, *x, h, 1e-14, 1e-13)
}

/// x(h) of (4.1) under constant u, by the adaptive integrator.
fn integrate_unicycle(x: &State, u: &Input, h: f64) -> State {
    integrate(|s| dynamics(s, u), x, h)
}

#[test]
fn integrator_self_check_on_a_harmonic_oscillator() {
    // y'' = −y: y(t) = cos t, y'(t) = −sin t. Confirms the tableau before it is trusted.
    let y = dopri5(
        |_, y: &SMatrix<f64, 2, 1>| SMatrix::<f64, 2, 1>::new(y[1], -y[0]),
        0.0,
        SMatrix::<f64, 2, 1>::new(1.0, 0.0),
        10.0,
        1e-14,
        1e-13,
    );
    assert!((y[0] - 10f64.cos()).abs() < 1e-11, "{}", y[0]);
    assert!((y[1] + 10f64.sin()).abs() < 1e-11, "{}", y[1]);
    // A non-autonomous scalar check: y' = cos t, y(0) = 0 -> sin t.
    let z = dopri5(
        |t, _: &SMatrix<f64, 1, 1>| SMatrix::<f64, 1, 1>::new(t.cos()),
        0.0,
        SMatrix::<f64, 1, 1>::new(0.0),
        3.0,
        1e-14,
        1e-13,
    );
    assert!((z[0] - 3f64.sin()).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------
// (a) exact flow versus adaptive Runge–Kutta (docs/thesis-reading.md, "The plant")
// ---------------------------------------------------------------------------------------

#[test]
fn flow_matches_adaptive_runge_kutta() {
    let states = [
        State::new(0.0, 0.0, 0.4 * std::f64::consts::PI),
        State::new(1.5, -2.0, -3.9),
        State::new(-0.3, 0.7, 2.5),
        State::new(4.0, 3.0, 0.0),
        State::new(0.1, 0.2, std::f64::consts::FRAC_PI_2),
    ];
    let velocities = [0.0, 0.05, 1.05, 2.0, -0.7];
    for h in [0.05, 0.1, 0.2, 0.5] {
        // ω = 0, |ω h| ∈ {1e-9, 1e-6, 1e-4} (the sinc series region and its edge), moderate
        // and large turning rates (|ω h| up to 15 rad).
        let mut omegas = vec![0.0, 0.785, -1.5, 5.0, -12.0, 30.0];
        for wh in [1e-9, 1e-6, 1e-4, 2e-3, 2.0e-3 + 1e-12] {
            omegas.push(wh / h);
            omegas.push(-wh / h);
        }
        for x in &states {
            for &v in &velocities {
                for &w in &omegas {
                    let u = Input::new(v, w);
                    let exact = flow(x, &u, h);
                    let rk = integrate_unicycle(x, &u, h);
                    let err = (exact - rk).amax();
                    assert!(
                        err <= 1e-9,
                        "x={x:?} u={u:?} h={h}: flow {exact:?} vs RK {rk:?} (err {err:e})"
                    );
                }
            }
        }
    }
}

#[test]
fn flow_straight_line_and_semigroup() {
    // ω = 0: a straight line, x + v h [cos θ, sin θ, 0] (4.1) exactly.
    let x = State::new(0.3, -0.2, 1.1);
    let u = Input::new(0.8, 0.0);
    let got = flow(&x, &u, 0.25);
    let want = x + 0.25 * 0.8 * Vector3::new(1.1f64.cos(), 1.1f64.sin(), 0.0);
    assert!((got - want).amax() < 1e-15);
    // Constant input: φ_{h1+h2} = φ_{h2} ∘ φ_{h1}.
    for w in [0.0, 1e-7, 0.3, -2.0, 9.0] {
        let u = Input::new(1.3, w);
        let once = flow(&x, &u, 0.35);
        let twice = flow(&flow(&x, &u, 0.1), &u, 0.25);
        assert!((once - twice).amax() < 1e-14, "ω={w}");
    }
}

// ---------------------------------------------------------------------------------------
// (b) sinc and its derivative across the series threshold |a| = 1e-3
// ---------------------------------------------------------------------------------------

/// sin(a)/a by its full Taylor series (accurate to rounding for |a| ≤ 1).
fn sinc_series(a: f64) -> f64 {
    let a2 = a * a;
    let (mut term, mut sum) = (1.0, 1.0);
    for k in 1..15 {
        term *= -a2 / ((2 * k) as f64 * (2 * k + 1) as f64);
        sum += term;
    }
    sum
}

/// d/da sin(a)/a = Σ_{k≥1} (−1)^k 2k a^{2k−1} / (2k+1)!.
fn sinc_derivative_series(a: f64) -> f64 {
    let a2 = a * a;
    let mut fact_term = 1.0; // (−1)^k a^{2k} / (2k+1)!
    let mut sum = 0.0;
    for k in 1..15 {
        fact_term *= -a2 / ((2 * k) as f64 * (2 * k + 1) as f64);
        sum += 2.0 * k as f64 * fact_term / a;
    }
    sum
}

/// Two values of sinc within 1e-15 and two of its derivative within 1e-12.
#[track_caller]
fn assert_sinc_pair(sinc_values: (f64, f64), derivative_values: (f64, f64), what: &str) {
    let (a, b) = sinc_values;
    assert!((a - b).abs() <= 1e-15, "sinc {what}: {a} vs {b}");
    let (a, b) = derivative_values;
    assert!((a - b).abs() <= 1e-12, "sinc' {what}: {a} vs {b}");
}

#[test]
fn sinc_at_zero_symmetry_and_reference_values() {
    assert_eq!(sinc(0.0), 1.0);
    assert_eq!(sinc_derivative(0.0), 0.0);
    let mut a = 1e-9;
    while a < 1.0 {
        for s in [a, -a] {
            // The quotient (a cos a − sin a)/a² loses ~ε/a² relative digits just above
            // the threshold; 1e-12 absolute covers that with margin.
            assert_sinc_pair(
                (sinc(s), sinc_series(s)),
                (sinc_derivative(s), sinc_derivative_series(s)),
                &format!("at {s} against the series"),
            );
        }
        assert_eq!(sinc(-a), sinc(a));
        assert_eq!(sinc_derivative(-a), -sinc_derivative(a));
        a *= 1.37;
    }
    for a in [1.0, 2.5, -4.0, 10.0, 100.0] {
        assert!((sinc(a) - a.sin() / a).abs() < 1e-16);
        let d = (a * a.cos() - a.sin()) / (a * a);
        assert!((sinc_derivative(a) - d).abs() < 1e-16);
    }
}

#[test]
fn sinc_is_continuous_across_the_series_threshold() {
    let t: f64 = 1e-3;
    for side in [1.0, -1.0] {
        // The last floating-point numbers on either side of |a| = 1e-3.
        let below = side * f64::from_bits(t.to_bits() - 1);
        let at = side * t;
        let above = side * f64::from_bits(t.to_bits() + 1);
        for (x, y) in [(below, at), (at, above), (below, above)] {
            assert_sinc_pair(
                (sinc(x), sinc(y)),
                (sinc_derivative(x), sinc_derivative(y)),
                &format!("jump at {x}/{y}"),
            );
        }
        // Both sides also agree with the reference series.
        for x in [below, at, above] {
            assert!((sinc(x) - sinc_series(x)).abs() <= 1e-15);
            assert!((sinc_derivative(x) - sinc_derivative_series(x)).abs() <= 1e-12);
        }
    }
}

#[test]
fn sinc_derivative_matches_finite_differences() {
    // Including stencils that straddle the threshold (a ≈ ±1e-3).
    let points = [
        -3.0, -1.0, -0.2, -1.2e-3, -1e-3, -0.9e-3, -1e-5, 0.0, 1e-6, 0.99e-3, 1e-3, 1.01e-3, 0.05,
        0.5, 2.0, 7.0,
    ];
    let step = 1e-5;
    for a in points {
        let fd = (sinc(a + step) - sinc(a - step)) / (2.0 * step);
        let d = sinc_derivative(a);
        assert!((fd - d).abs() <= 1e-9, "a={a}: sinc' {d} vs FD {fd}");
    }
}

// ---------------------------------------------------------------------------------------
// (c) the ZOH discretisation (5.43)–(5.47) versus the matrix exponential
// ---------------------------------------------------------------------------------------

#[test]
fn augmented_matrix_is_eq_5_43() {
    let x = State::new(0.4, -0.1, 0.9);
    let u = Input::new(0.3, 0.2);
    let (s, c) = 0.9f64.sin_cos();
    #[rustfmt::skip]
    let expected = SMatrix::<f64, 5, 5>::from_row_slice(&[
        0.0, 0.0, -0.3 * s, c,   0.0,
        0.0, 0.0,  0.3 * c, s,   0.0,
        0.0, 0.0,  0.0,     0.0, 1.0,
        0.0, 0.0,  0.0,     0.0, 0.0,
        0.0, 0.0,  0.0,     0.0, 0.0,
    ]);
    assert_eq!(augmented_matrix(&x, &u), expected);
}

#[test]
fn discretize_matches_hand_computed_eq_5_47() {
    let theta = 0.4 * std::f64::consts::PI;
    let (s, c) = theta.sin_cos();
    let (v, h) = (0.05, 0.1);
    let m = discretize(&State::new(0.0, 0.0, theta), &Input::new(v, 0.0), h);
    #[rustfmt::skip]
    let a = Matrix3::new(
        1.0, 0.0, -h * v * s,
        0.0, 1.0,  h * v * c,
        0.0, 0.0,  1.0,
    );
    #[rustfmt::skip]
    let b = Matrix3x2::new(
        h * c, -0.5 * h * h * v * s,
        h * s,  0.5 * h * h * v * c,
        0.0,    h,
    );
    assert!((m.a - a).amax() < 1e-16);
    assert!((m.b - b).amax() < 1e-16);
    // ω* = 0: the drift is h f(x*, u*).
    assert!((m.drift - h * Vector3::new(v * c, v * s, 0.0)).amax() < 1e-16);
}

/// e^{M6 h} for M6 = [[A_c, B_c, f*], [0, 0, 0]] (6×6): its top block row is
/// [A_k, B_k, ∫₀ʰ e^{A_c s} ds f*], the ZOH of the model with the constant term of (5.37).
fn exp_six(x: &State, u: &Input, h: f64) -> SMatrix<f64, 6, 6> {
    let (ac, bc) = continuous_jacobians(x, u);
    let f = dynamics(x, u);
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&ac);
    m.fixed_view_mut::<3, 2>(0, 3).copy_from(&bc);
    m.fixed_view_mut::<3, 1>(0, 5).copy_from(&f);
    (m * h).exp()
}

/// ∫₀ʰ e^{A_c s} f* ds by 5-point Gauss–Legendre with nalgebra's exponential at each node.
fn drift_by_quadrature(x: &State, u: &Input, h: f64) -> State {
    let (ac, _) = continuous_jacobians(x, u);
    let f = dynamics(x, u);
    let nodes = [
        (0.0, 128.0 / 225.0),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let mut sum = State::zeros();
    for (xi, w) in nodes {
        let s = 0.5 * h * (xi + 1.0);
        sum += w * (ac * s).exp() * f;
    }
    0.5 * h * sum
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The shared-trigonometry evaluation that `tight` linearises with is `flow` to the last
    /// bit, and its Jacobians are those of the formula (checked against finite differences
    /// above): the sinc pair from one sine, on both sides of the series threshold.
    #[test]
    fn flow_and_jacobians_is_flow_bit_for_bit(
        theta in -4.0f64..4.0,
        v in 0.0f64..2.0,
        w in prop_oneof![-1.5f64..1.5, -3e-3f64..3e-3],
        h in 0.01f64..=0.5,
    ) {
        let x = State::new(0.3, -1.2, theta);
        let u = Input::new(v, w);
        let (next, a, b) = flow_and_jacobians(&x, &u, h);
        prop_assert_eq!(next, flow(&x, &u, h));
        let half = 0.5 * w * h;
        let (s, ds) = (sinc(half), sinc_derivative(half));
        let (sn, c) = (x[2] + half).sin_cos();
        prop_assert_eq!(a[(0, 2)], -v * h * s * sn);
        prop_assert_eq!(a[(1, 2)], v * h * s * c);
        prop_assert_eq!(b[(0, 1)], v * h * 0.5 * h * (ds * c - s * sn));
        prop_assert_eq!(b[(1, 1)], v * h * 0.5 * h * (ds * sn + s * c));
        prop_assert_eq!((b[(0, 0)], b[(1, 0)]), (h * s * c, h * s * sn));
    }

    /// (5.46): e^{M h} = [[A_k, B_k], [0, I]] with M of (5.43); A_k, B_k of (5.47).
    #[test]
    fn discretize_matches_matrix_exponential_eq_5_46(
        theta in -4.0f64..4.0,
        v in 0.0f64..2.0,
        w in -1.5f64..1.5,
        px in -5.0f64..5.0,
        py in -5.0f64..5.0,
        h in 0.01f64..=0.5,
    ) {
        let x = State::new(px, py, theta);
        let u = Input::new(v, w);
        let model = discretize(&x, &u, h);
        let e = (augmented_matrix(&x, &u) * h).exp();
        let a = e.fixed_view::<3, 3>(0, 0).into_owned();
        let b = e.fixed_view::<3, 2>(0, 3).into_owned();
        prop_assert!((model.a - a).amax() <= 1e-12, "A {:?} vs exp {:?}", model.a, a);
        prop_assert!((model.b - b).amax() <= 1e-12, "B {:?} vs exp {:?}", model.b, b);
        // The bottom block rows of e^{Mh} are [0, I].
        let bottom = e.fixed_view::<2, 5>(3, 0).into_owned();
        let mut id = SMatrix::<f64, 2, 5>::zeros();
        id[(0, 3)] = 1.0;
        id[(1, 4)] = 1.0;
        prop_assert!((bottom - id).amax() <= 1e-12);
    }

    /// The drift (the ZOH of f(x*, u*), the constant term that (5.37) drops), including
    /// ω* ≠ 0 where it is not just h f*.
    #[test]
    fn drift_is_the_zoh_of_the_constant_term(
        theta in -4.0f64..4.0,
        v in 0.0f64..2.0,
        w in -1.5f64..1.5,
        h in 0.01f64..=0.5,
    ) {
        let x = State::new(0.2, -0.4, theta);
        let u = Input::new(v, w);
        let model = discretize(&x, &u, h);
        let e = exp_six(&x, &u, h);
        let drift6 = e.fixed_view::<3, 1>(0, 5).into_owned();
        prop_assert!((model.drift - drift6).amax() <= 1e-12,
            "drift {:?} vs 6x6 exponential {:?}", model.drift, drift6);
        let quad = drift_by_quadrature(&x, &u, h);
        prop_assert!((model.drift - quad).amax() <= 1e-12,
            "drift {:?} vs quadrature {:?}", model.drift, quad);
        // The same exponential also reproduces A_k and B_k.
        prop_assert!((model.a - e.fixed_view::<3, 3>(0, 0).into_owned()).amax() <= 1e-12);
        prop_assert!((model.b - e.fixed_view::<3, 2>(0, 3).into_owned()).amax() <= 1e-12);
    }

    /// The discrete model with drift is the exact ZOH solution of the affine model
    /// (5.37) (linearisation with the constant term), integrated by DOPRI5.
    #[test]
    fn model_step_is_the_zoh_of_the_affine_linearisation(
        theta in -4.0f64..4.0,
        v in 0.0f64..2.0,
        w in -1.5f64..1.5,
        h in 0.01f64..=0.5,
        dx in prop::array::uniform3(-0.2f64..0.2),
        du in prop::array::uniform2(-1.0f64..1.0),
    ) {
        let x = State::new(0.0, 0.0, theta);
        let u = Input::new(v, w);
        let model = discretize(&x, &u, h);
        let (ac, bc) = continuous_jacobians(&x, &u);
        let f = dynamics(&x, &u);
        let dx = State::from(dx);
        let du = Input::from(du);
        let rhs = |_: f64, z: &Vector3<f64>| ac * z + bc * du + f;
        let rk = dopri5(rhs, 0.0, dx, h, 1e-14, 1e-13);
        prop_assert!((model.step(&dx, &du, true) - rk).amax() <= 1e-10);
        // Without drift: the ZOH of (5.38).
        let rhs0 = |_: f64, z: &Vector3<f64>| ac * z + bc * du;
        let rk0 = dopri5(rhs0, 0.0, dx, h, 1e-14, 1e-13);
        prop_assert!((model.step(&dx, &du, false) - rk0).amax() <= 1e-10);
    }
}

#[test]
fn linear_model_with_drift_is_exact_at_the_operating_point_for_straight_motion() {
    // ω* = 0: x* + drift = φ(x*, u*) exactly (the plant moves on a straight line).
    for theta in [-3.0, -0.5, 0.0, 1.2566, 3.1] {
        let x = State::new(0.5, -1.0, theta);
        let u = Input::new(0.05, 0.0);
        let m = discretize(&x, &u, 0.1);
        let next = x + m.step(&State::zeros(), &Input::zeros(), true);
        assert!((next - flow(&x, &u, 0.1)).amax() < 1e-15);
    }
}

#[test]
fn linear_model_error_is_second_order() {
    // With ω* = 0 (u* = [v*, 0] as the planner uses) the exact plant minus the drift model
    // is the discrete Lagrange remainder, O(‖(dx, du)‖²) (5.48): halving the deviation
    // divides the error by about four, and there is no error at zero deviation.
    let x = State::new(0.0, 0.0, 1.0);
    let u = Input::new(0.05, 0.0);
    let h = 0.2;
    let m = discretize(&x, &u, h);
    let dir_x = State::new(0.01, -0.02, 0.3);
    let dir_u = Input::new(0.5, -0.4);
    let err = |s: f64| {
        let plant = flow(&(x + s * dir_x), &(u + s * dir_u), h);
        let model = x + m.step(&(s * dir_x), &(s * dir_u), true);
        (plant - model).norm()
    };
    assert!(err(0.0) < 1e-16);
    let (e1, e2, e3) = (err(0.1), err(0.05), err(0.025));
    let (r1, r2) = (e1 / e2, e2 / e3);
    assert!((3.5..4.5).contains(&r1), "ratio {r1}");
    assert!((3.5..4.5).contains(&r2), "ratio {r2}");
}

// ---------------------------------------------------------------------------------------
// (d) Jacobians versus central finite differences
// ---------------------------------------------------------------------------------------

const FD_STEP: f64 = 1e-6;

fn close(got: f64, fd: f64) -> bool {
    (got - fd).abs() <= 1e-6 * got.abs().max(fd.abs()) + 1e-8
}

fn fd_jacobians(
    f: impl Fn(&State, &Input) -> State,
    x: &State,
    u: &Input,
) -> (Matrix3<f64>, Matrix3x2<f64>) {
    let mut jx = Matrix3::zeros();
    let mut ju = Matrix3x2::zeros();
    for i in 0..3 {
        let mut e = State::zeros();
        e[i] = FD_STEP;
        let col = (f(&(x + e), u) - f(&(x - e), u)) / (2.0 * FD_STEP);
        jx.set_column(i, &col);
    }
    for i in 0..2 {
        let mut e = Input::zeros();
        e[i] = FD_STEP;
        let col = (f(x, &(u + e)) - f(x, &(u - e))) / (2.0 * FD_STEP);
        ju.set_column(i, &col);
    }
    (jx, ju)
}

fn check_jacobians(
    got: (Matrix3<f64>, Matrix3x2<f64>),
    fd: (Matrix3<f64>, Matrix3x2<f64>),
) -> Result<(), String> {
    for (g, f) in got.0.iter().zip(fd.0.iter()) {
        if !close(*g, *f) {
            return Err(format!("∂/∂x {:?} vs FD {:?}", got.0, fd.0));
        }
    }
    for (g, f) in got.1.iter().zip(fd.1.iter()) {
        if !close(*g, *f) {
            return Err(format!("∂/∂u {:?} vs FD {:?}", got.1, fd.1));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// (5.36)/(5.38): A(x*, u*) = ∂f/∂x, B(x*) = ∂f/∂u.
    #[test]
    fn continuous_jacobians_match_finite_differences(
        px in -5.0f64..5.0,
        py in -5.0f64..5.0,
        theta in -4.0f64..4.0,
        v in 0.0f64..2.0,
        w in -1.5f64..1.5,
    ) {
        let x = State::new(px, py, theta);
        let u = Input::new(v, w);
        let got = continuous_jacobians(&x, &u);
        let fd = fd_jacobians(dynamics, &x, &u);
        prop_assert!(check_jacobians(got, fd).is_ok(), "{:?}", check_jacobians(got, fd));
    }

    /// ∂φ/∂x, ∂φ/∂u of the exact flow.
    #[test]
    fn flow_jacobians_match_finite_differences(
        px in -5.0f64..5.0,
        py in -5.0f64..5.0,
        theta in -4.0f64..4.0,
        v in 0.0f64..2.0,
        w in -1.5f64..1.5,
        h in 0.01f64..=0.5,
    ) {
        let x = State::new(px, py, theta);
        let u = Input::new(v, w);
        let got = flow_jacobians(&x, &u, h);
        let fd = fd_jacobians(|x, u| flow(x, u, h), &x, &u);
        prop_assert!(check_jacobians(got, fd).is_ok(), "{:?}", check_jacobians(got, fd));
    }
}

#[test]
fn flow_jacobians_near_zero_turn_rate() {
    // ω h / 2 at, just below and just above the sinc threshold, and ω = 0.
    let x = State::new(0.3, -0.7, 2.2);
    for h in [0.05, 0.1, 0.5] {
        for half in [0.0, 1e-9, 0.999e-3, 1e-3, 1.001e-3, 5e-3] {
            for sign in [1.0, -1.0] {
                let w = sign * 2.0 * half / h;
                let u = Input::new(1.2, w);
                let got = flow_jacobians(&x, &u, h);
                let fd = fd_jacobians(|x, u| flow(x, u, h), &x, &u);
                assert!(
                    check_jacobians(got, fd).is_ok(),
                    "h={h} ω={w}: {:?}",
                    check_jacobians(got, fd)
                );
            }
        }
    }
}

#[test]
fn flow_jacobians_at_zero_turn_rate_are_the_straight_line_derivatives() {
    // ω = 0: ∂φ/∂ω = v h²/2 [−sin θ, cos θ, 0] exactly (the h²/2 column of (5.46)).
    let (theta, v, h) = (0.7f64, 0.9, 0.3);
    let (_, b) = flow_jacobians(&State::new(0.0, 0.0, theta), &Input::new(v, 0.0), h);
    let expected = Vector3::new(
        -0.5 * v * h * h * theta.sin(),
        0.5 * v * h * h * theta.cos(),
        h,
    );
    assert!((b.column(1) - expected).amax() < 1e-16);
}
