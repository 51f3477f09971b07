//! The kinematic single-track (Ackermann) vehicle behind [`Model`] (docs/ackermann.md): state
//! (x, y, θ), input (v, ω) with ω = v tan δ / L. Under a constant (v, δ) ω is constant too,
//! so its flow is the unicycle's (4.1) under (v, ω) (docs/ackermann.md (A2)), and so are its
//! Jacobians, ranges and remainder bounds: they hold for every (v, ω) of a box, and the car's
//! inputs are a subset of them. What the car adds is the steering limit (A4),
//! |ω| ≤ κ|v| with κ = tan δ_max / L, which `core::generic` plans as rows
//! (`Vehicle::curvature`) and every applied input keeps ([`Ackermann::admissible`]).

use nalgebra::{Matrix3, Matrix3x2};

use super::unicycle::Unicycle;
use super::{Boxes, Model};
use crate::core::interval::Interval;
use crate::core::unicycle::{Input, State};

/// `{"kind": "ackermann", ...}` as the curvature limit κ (1/m) it gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ackermann {
    pub curvature: f64,
}

impl Ackermann {
    /// κ = tan δ_max / L (A4).
    pub fn new(wheelbase: f64, max_steering: f64) -> Self {
        Self {
            curvature: max_steering.tan() / wheelbase,
        }
    }

    /// `u` with ω moved into [−κ|v|, κ|v|]: what the car produces of an input its steering
    /// cannot give whole (the steering is physical; a fallback's or a failed actuator's input
    /// is limited by it as the car's own planner does, docs/ackermann.md "Fallbacks and
    /// failures"). Moving ω toward 0 never lengthens a turn.
    pub fn admissible(&self, u: &Input) -> Input {
        let w = self.curvature * u[0].abs();
        Input::new(u[0], u[1].max(-w).min(w))
    }
}

impl Model<3, 2> for Ackermann {
    const KIND: &'static str = "ackermann";

    fn flow_and_jacobians(
        &self,
        x: &State,
        u: &Input,
        h: f64,
    ) -> (State, Matrix3<f64>, Matrix3x2<f64>) {
        Unicycle.flow_and_jacobians(x, u, h)
    }

    fn remainder_bound(&self, boxes: &Boxes<3, 2>, at: (&State, &Input), h: f64) -> [f64; 3] {
        Unicycle.remainder_bound(boxes, at, h)
    }

    fn next_ranges(&self, state: &[Interval; 3], input: &[Interval; 2], h: f64) -> [Interval; 3] {
        Unicycle.next_ranges(state, input, h)
    }

    fn position_acceleration(&self, ranges: &[Interval; 3], input: &[Interval; 2]) -> f64 {
        Unicycle.position_acceleration(ranges, input)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_admissible_input_keeps_the_steering_and_moves_only_omega() {
        // L = 0.25 m, δ_max = 0.55 rad: κ = 2.4522 /m.
        let car = Ackermann::new(0.25, 0.55);
        assert!((car.curvature - 0.55_f64.tan() / 0.25).abs() < 1e-15);
        let within = Input::new(0.2, 0.3);
        assert_eq!(car.admissible(&within), within);
        let sharp = car.admissible(&Input::new(0.2, 1.0));
        assert_eq!(sharp[0], 0.2);
        assert!((sharp[1] - 0.2 * car.curvature).abs() < 1e-15);
        // Reverse: the cone of v < 0 is the mirror one.
        let back = car.admissible(&Input::new(-0.1, -0.9));
        assert!((back[1] + 0.1 * car.curvature).abs() < 1e-15);
        // At rest the car cannot turn.
        assert_eq!(car.admissible(&Input::new(0.0, 0.4)), Input::new(0.0, 0.0));
    }
}
