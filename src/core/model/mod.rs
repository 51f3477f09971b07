//! The motion models beyond the thesis's unicycle ([`super::unicycle`]), one file a model:
//! its state and input, its exact flow under a zero-order-hold input, and the bounds a
//! planner linearising it needs.

pub mod unicycle_dynamic;
