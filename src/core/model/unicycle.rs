//! The thesis's kinematic unicycle (4.1) behind [`Model`]: state (x, y, θ), input (v, ω).
//! Its flow and Jacobians are `core::unicycle`'s (5.47), its remainder bound `tight`'s
//! (docs/error-bounds.md); this file only maps them onto the interface.

use nalgebra::{Matrix3, Matrix3x2};

use super::{Boxes, Model};
use crate::core::tight::remainder_bound;
use crate::core::unicycle::{flow_and_jacobians, Input, State};

/// `{"kind": "unicycle"}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Unicycle;

impl Model<3, 2> for Unicycle {
    const KIND: &'static str = "unicycle";

    fn flow_and_jacobians(
        &self,
        x: &State,
        u: &Input,
        h: f64,
    ) -> (State, Matrix3<f64>, Matrix3x2<f64>) {
        flow_and_jacobians(x, u, h)
    }

    /// x and y enter affinely and θ(h) = θ + ωh is linear: only the position has a
    /// remainder, over θ ∈ Θ, v ∈ V, ω ∈ Ω.
    fn remainder_bound(&self, boxes: &Boxes<3, 2>, (x, u): (&State, &Input), h: f64) -> [f64; 3] {
        let [v, w] = boxes.input;
        let [lx, ly] = remainder_bound(boxes.state[2], v, w, (x[2], u[0], u[1]), h);
        [lx, ly, 0.0]
    }
}
