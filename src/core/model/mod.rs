//! The motion models beyond the thesis's unicycle, one file a model (docs/ one page a
//! model): each gives its exact flow (or a validated enclosure of it), its Jacobians and a
//! sound Lagrange-remainder bound over boxes of its states and inputs. The QP solvers are
//! already generic over the state and input sizes (`core::qp`); the planner above them is
//! still the unicycle's.

pub mod omni;
