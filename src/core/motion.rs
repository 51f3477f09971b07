//! The vehicle's motion model, `config.model` (docs/ackermann.md): the thesis's unicycle,
//! or a kinematic single-track (Ackermann) vehicle.
//!
//! The single-track model with wheelbase L and steering angle δ,
//!
//!   ẋ = v cos θ,   ẏ = v sin θ,   θ̇ = v tan δ / L,
//!
//! is the unicycle (4.1) with ω = v tan δ / L. Under a constant (v, δ) over a step ω is
//! constant too, so its exact flow is the unicycle's under (v, v tan δ / L), and every
//! linearisation, remainder bound and swept row of the unicycle holds for it unchanged. The
//! steering limit |δ| ≤ δ_max is the only new thing: |ω| ≤ κ |v|, κ = tan δ_max / L, the
//! least turning radius R_min = 1/κ. For v of one sign that is two linear rows on (v, ω)
//! ([`super::steering`]); the planner plans (v, ω) and reports δ = atan(ω L / v).

use nalgebra::{Matrix2, Matrix3, Matrix3x2};

use super::unicycle::{flow_and_jacobians, Input, State};

/// `config.model`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum MotionModel {
    /// The thesis's kinematic unicycle, inputs (v, ω) (the default).
    #[default]
    Unicycle,
    /// A kinematic single-track vehicle, inputs (v, δ): `wheelbase` L > 0 (m),
    /// `max_steering` δ_max ∈ (0, π/2) (rad).
    Ackermann { wheelbase: f64, max_steering: f64 },
}

impl MotionModel {
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Unicycle => "unicycle",
            Self::Ackermann { .. } => "ackermann",
        }
    }

    /// κ = tan δ_max / L (1/m): |ω| ≤ κ |v|; `None` for a model that turns freely.
    pub fn curvature_limit(&self) -> Option<f64> {
        match *self {
            Self::Unicycle => None,
            Self::Ackermann {
                wheelbase,
                max_steering,
            } => Some(max_steering.tan() / wheelbase),
        }
    }

    /// R_min = L / tan δ_max (m), the least turning radius.
    pub fn min_turning_radius(&self) -> Option<f64> {
        self.curvature_limit().map(|k| 1.0 / k)
    }

    /// δ = atan(ω L / v) for an Ackermann vehicle's input (v, ω), within ±δ_max (a yaw
    /// rate the rows allow up to rounding); at v = 0 (where ω = 0) 0. `None`: no steering.
    pub fn steering(&self, u: &Input) -> Option<f64> {
        match *self {
            Self::Unicycle => None,
            Self::Ackermann {
                wheelbase,
                max_steering,
            } => Some(if u[0] == 0.0 {
                0.0
            } else {
                (u[1] * wheelbase / u[0])
                    .atan()
                    .clamp(-max_steering, max_steering)
            }),
        }
    }

    /// ω = v tan δ / L: the yaw rate of an Ackermann vehicle's (v, δ); δ itself for a
    /// unicycle (whose second input is the yaw rate).
    pub fn yaw_rate(&self, v: f64, second: f64) -> f64 {
        match *self {
            Self::Unicycle => second,
            Self::Ackermann { wheelbase, .. } => v * second.tan() / wheelbase,
        }
    }

    /// The model's own inputs as the unicycle's: (v, ω) for a unicycle, (v, δ) ↦
    /// (v, v tan δ / L) for an Ackermann vehicle.
    pub fn unicycle_input(&self, u: &Input) -> Input {
        Input::new(u[0], self.yaw_rate(u[0], u[1]))
    }

    /// The exact flow over `h` under the model's constant input `u` and its Jacobians in
    /// the model's inputs (docs/ackermann.md, (A2)–(A3)): the unicycle's (4.1), with B
    /// through ∂(v, ω)/∂(v, δ) = [[1, 0], [tan δ / L, v sec² δ / L]] for an Ackermann
    /// vehicle.
    pub fn flow_and_jacobians(
        &self,
        x: &State,
        u: &Input,
        h: f64,
    ) -> (State, Matrix3<f64>, Matrix3x2<f64>) {
        let (next, a, b) = flow_and_jacobians(x, &self.unicycle_input(u), h);
        match *self {
            Self::Unicycle => (next, a, b),
            Self::Ackermann { wheelbase, .. } => {
                let (t, sec2) = (u[1].tan(), 1.0 / u[1].cos().powi(2));
                let chain = Matrix2::new(1.0, 0.0, t / wheelbase, u[0] * sec2 / wheelbase);
                (next, a, b * chain)
            }
        }
    }

    /// `u` with ω moved into [−κ|v|, κ|v|]: the input nearest to `u` the steering allows
    /// at its speed (a fallback's, after the acceleration limits).
    pub fn within_steering(&self, u: &Input) -> Input {
        match self.curvature_limit() {
            None => *u,
            Some(k) => {
                let w = k * u[0].abs();
                Input::new(u[0], u[1].max(-w).min(w))
            }
        }
    }

    /// Whether the steering allows `u` (|ω| ≤ κ|v| + `tol`).
    pub fn allows(&self, u: &Input, tol: f64) -> bool {
        self.curvature_limit()
            .is_none_or(|k| u[1].abs() <= k * u[0].abs() + tol)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CAR: MotionModel = MotionModel::Ackermann {
        wheelbase: 0.25,
        max_steering: 0.5,
    };

    #[test]
    fn the_steering_is_the_inverse_of_the_yaw_rate() {
        let k = CAR.curvature_limit().unwrap();
        assert!((k - 0.5f64.tan() / 0.25).abs() < 1e-15);
        assert!((CAR.min_turning_radius().unwrap() - 0.25 / 0.5f64.tan()).abs() < 1e-15);
        for v in [-0.7, -0.1, 0.05, 0.4, 1.0] {
            for d in [-0.5, -0.2, 0.0, 0.3, 0.5] {
                let w = CAR.yaw_rate(v, d);
                let back = CAR.steering(&Input::new(v, w)).unwrap();
                assert!((back - d).abs() < 1e-12, "v {v} δ {d}: {back}");
                assert!(CAR.allows(&Input::new(v, w), 1e-12));
            }
        }
        assert_eq!(CAR.steering(&Input::new(0.0, 0.0)), Some(0.0));
        assert_eq!(MotionModel::Unicycle.steering(&Input::new(0.3, 0.2)), None);
    }

    #[test]
    fn within_steering_moves_only_a_yaw_rate_the_steering_cannot_give() {
        let k = CAR.curvature_limit().unwrap();
        let u = CAR.within_steering(&Input::new(0.2, 5.0));
        assert_eq!(u, Input::new(0.2, 0.2 * k));
        let u = CAR.within_steering(&Input::new(-0.2, -5.0));
        assert_eq!(u, Input::new(-0.2, -0.2 * k));
        let inside = Input::new(0.3, 0.1);
        assert_eq!(CAR.within_steering(&inside), inside);
        assert!(!CAR.allows(&Input::new(0.0, 0.1), 1e-12));
        let free = Input::new(0.0, 3.0);
        assert_eq!(MotionModel::Unicycle.within_steering(&free), free);
    }
}
