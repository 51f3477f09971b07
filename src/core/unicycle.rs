//! The unicycle (4.1)/(5.33), its exact one-step flow under zero-order-hold input, and its
//! linearisation and discretisation (5.35)–(5.47).
//!
//! State x = [x, y, θ] (m, m, rad); input u = [v, ω] (m/s, rad/s); step h (s).

use nalgebra::{Matrix3, Matrix3x2, SMatrix, Vector2, Vector3};

pub type State = Vector3<f64>;
pub type Input = Vector2<f64>;

/// Eq. (4.1): ẋ = f(x, u) = [v cos θ, v sin θ, ω].
pub fn dynamics(x: &State, u: &Input) -> State {
    Vector3::new(u[0] * x[2].cos(), u[0] * x[2].sin(), u[1])
}

/// sinc(a) = sin(a)/a, by its Taylor series near 0 where the quotient loses digits.
pub fn sinc(a: f64) -> f64 {
    if a.abs() < 1e-3 {
        let a2 = a * a;
        1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0))
    } else {
        a.sin() / a
    }
}

/// d sinc(a) / da = (a cos a − sin a) / a², by its series near 0.
pub fn sinc_derivative(a: f64) -> f64 {
    sinc_and_derivative(a).1
}

/// ([`sinc`], [`sinc_derivative`]) of a, from one sine.
fn sinc_and_derivative(a: f64) -> (f64, f64) {
    if a.abs() < 1e-3 {
        let a2 = a * a;
        (sinc(a), -a / 3.0 * (1.0 - a2 / 10.0 * (1.0 - a2 / 28.0)))
    } else {
        let (s, c) = a.sin_cos();
        (s / a, (a * c - s) / (a * a))
    }
}

/// The exact solution of (4.1) after h seconds of constant input u (ZOH):
/// φ(x, u) = x + (v h S cos ψ, v h S sin ψ, ω h), ψ = θ + ωh/2, S = sinc(ωh/2).
/// For ω ≠ 0 this is the circular arc; S → 1 gives the straight line.
pub fn flow(x: &State, u: &Input, h: f64) -> State {
    let half = 0.5 * u[1] * h;
    let psi = x[2] + half;
    let s = sinc(half);
    Vector3::new(
        x[0] + u[0] * h * s * psi.cos(),
        x[1] + u[0] * h * s * psi.sin(),
        x[2] + u[1] * h,
    )
}

/// Jacobians of the exact flow, ∂φ/∂x (3×3) and ∂φ/∂u (3×2), at (x, u).
pub fn flow_jacobians(x: &State, u: &Input, h: f64) -> (Matrix3<f64>, Matrix3x2<f64>) {
    let (_, a, b) = flow_and_jacobians(x, u, h);
    (a, b)
}

/// φ(x, u) with its Jacobians, from one evaluation of the sines and cosines they share
/// (the same numbers, bit for bit, as [`flow`] and [`flow_jacobians`]).
pub fn flow_and_jacobians(x: &State, u: &Input, h: f64) -> (State, Matrix3<f64>, Matrix3x2<f64>) {
    let (v, w) = (u[0], u[1]);
    let half = 0.5 * w * h;
    let psi = x[2] + half;
    let (s, ds) = sinc_and_derivative(half);
    let (sn, c) = psi.sin_cos();
    let next = Vector3::new(x[0] + v * h * s * c, x[1] + v * h * s * sn, x[2] + w * h);
    let a = Matrix3::new(
        1.0,
        0.0,
        -v * h * s * sn,
        0.0,
        1.0,
        v * h * s * c,
        0.0,
        0.0,
        1.0,
    );
    // ∂/∂ω of v h S(ωh/2) cos(θ + ωh/2) = v h (h/2) (S' cos ψ − S sin ψ).
    let b = Matrix3x2::new(
        h * s * c,
        v * h * 0.5 * h * (ds * c - s * sn),
        h * s * sn,
        v * h * 0.5 * h * (ds * sn + s * c),
        0.0,
        h,
    );
    (next, a, b)
}

/// Eq. (5.38): the continuous-time Jacobians A(x*, u*) = ∂f/∂x and B(x*) = ∂f/∂u.
pub fn continuous_jacobians(x_op: &State, u_op: &Input) -> (Matrix3<f64>, Matrix3x2<f64>) {
    let (s, c) = x_op[2].sin_cos();
    let v = u_op[0];
    let a = Matrix3::new(0.0, 0.0, -v * s, 0.0, 0.0, v * c, 0.0, 0.0, 0.0);
    let b = Matrix3x2::new(c, 0.0, s, 0.0, 0.0, 1.0);
    (a, b)
}

/// The discrete model of §5.3 about the operating point (x*, u*) with step h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearModel {
    /// A_k of (5.47).
    pub a: Matrix3<f64>,
    /// B_k of (5.47).
    pub b: Matrix3x2<f64>,
    /// The ZOH of the constant term f(x*, u*) that (5.37) drops: ∫₀ʰ e^{A s} f* ds
    /// = h f* + h²/2 A f* (A² = 0). With ω* = 0 it is h f(x*, u*).
    pub drift: State,
}

/// Eq. (5.46)/(5.47): the zero-order-hold discretisation of (5.38), in closed form. A(x*,u*)
/// is nilpotent of order 2 and A·B has only the ω column, so the series of e^{Mh} (5.43)
/// stops after the h² term.
pub fn discretize(x_op: &State, u_op: &Input, h: f64) -> LinearModel {
    let (s, c) = x_op[2].sin_cos();
    let v = u_op[0];
    let a = Matrix3::new(1.0, 0.0, -h * v * s, 0.0, 1.0, h * v * c, 0.0, 0.0, 1.0);
    let b = Matrix3x2::new(
        h * c,
        -0.5 * h * h * v * s,
        h * s,
        0.5 * h * h * v * c,
        0.0,
        h,
    );
    let (ac, _) = continuous_jacobians(x_op, u_op);
    let f_op = dynamics(x_op, u_op);
    let drift = h * f_op + 0.5 * h * h * (ac * f_op);
    LinearModel { a, b, drift }
}

/// Eq. (5.43): the 5×5 matrix M = [[A, B], [0, 0]] whose exponential e^{Mh} is (5.46).
pub fn augmented_matrix(x_op: &State, u_op: &Input) -> SMatrix<f64, 5, 5> {
    let (a, b) = continuous_jacobians(x_op, u_op);
    let mut m = SMatrix::<f64, 5, 5>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
    m.fixed_view_mut::<3, 2>(0, 3).copy_from(&b);
    m
}

impl LinearModel {
    /// One step of the delta-coordinate model: dx⁺ = A dx + B du (+ drift if `with_drift`).
    pub fn step(&self, dx: &State, du: &Input, with_drift: bool) -> State {
        let mut next = self.a * dx + self.b * du;
        if with_drift {
            next += self.drift;
        }
        next
    }
}
