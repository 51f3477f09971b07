//! The motion models beyond the thesis's unicycle ([`super::unicycle`]), one file a model
//! (docs/ one page a model): its state and input, its exact flow under a zero-order-hold
//! input (or a validated enclosure of it), its Jacobians and a sound Lagrange-remainder
//! bound over boxes of its states and inputs, the bounds a planner linearising it needs.
//! The QP solvers are already generic over the state and input sizes (`core::qp`); the
//! planner above them is still the unicycle's.

pub mod omni;
pub mod unicycle_dynamic;
