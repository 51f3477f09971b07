//! # zonoplan
//!
//! Passively safe trajectories for a unicycle with an uncertain state. Given the state set
//! X_k (a zonotope), a reference position and walls, zonoplan over-approximates the
//! linearisation error over the MPC horizon by a Lagrange remainder (thesis Algorithm 1),
//! propagates the whole uncertainty set through the linear model (5.70), tightens the wall
//! constraints by its extent (5.71) and solves the MPC (4.5) with Clarabel; the closed loop
//! (Algorithm 2) repeats that against the exact unicycle.
//!
//! Layers, each importing only the one below it:
//! - [`core`]: the numerics (equation by equation; see its module table);
//! - [`service`]: validation, limits, scenarios, the one API the transports call;
//! - transports: [`api`] (the JSON wire model) and the CLI (`cli`).
//!
//! Error-bound modes: `tight` (the default) and `sound`, both valid bounds, and `thesis`
//! (reproduces the thesis's tables; not a valid bound). See `docs/error-bounds.md`.

pub mod api;
pub mod cli;
pub mod core;
pub mod grpc;
pub mod http;
pub mod loadtest;
pub mod net;
pub mod plot;
pub mod server;
pub mod service;
pub mod sweep;
pub mod telemetry;

/// The process allocator of every binary built on the library (the server, the benches, the
/// tests): mimalloc. A stateless plan allocates a few hundred small blocks (predicted sets,
/// per-iterate vectors) and frees them at once; mimalloc's per-thread free lists serve them
/// faster than glibc's malloc, and a long-lived heap keeps that speed (BENCHMARKS.md, "The
/// allocator"). `--no-default-features` keeps the system allocator.
#[cfg(feature = "mimalloc")]
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
