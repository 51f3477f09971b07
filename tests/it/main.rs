//! The integration tests, one crate (one binary to link, one process to run): a module per
//! area, and `support` with the helpers they share (servers on port 0, HTTP and gRPC
//! clients, request builders, samplers of zonotopes and boxes, containment certificates and
//! the exact-unicycle Monte-Carlo pieces).
//!
//! Run one area with `cargo test --test it MODULE::`.

mod support;

mod acceleration;
mod ackermann;
mod budgets;
mod ccg;
mod cli;
mod closed_loop_options;
mod connections;
mod console;
mod error_bound;
mod fallback;
mod figures_api;
mod footprint;
mod input_bounds;
mod interval;
mod loadtest;
mod model_ackermann;
mod model_figures;
mod model_passive;
mod model_planning;
mod model_unicycle;
mod model_verify;
mod motion_models;
mod omni;
mod openapi;
mod passive_safety;
mod path_speed;
mod plot;
mod price_of_soundness;
mod propagation;
mod qp_solver;
mod qp_solver_api;
mod request_id;
mod serve_binary;
mod server_grpc;
mod server_http;
mod server_sets;
mod soundness;
mod sweep;
mod swept;
mod thesis_fidelity;
mod tight_performance;
mod tight_soundness;
mod unicycle;
mod unicycle_dynamic;
mod verify;
mod world;
mod zonotope;
