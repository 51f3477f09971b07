//! The numerics: synchronous, allocation-aware, no transport or JSON in sight.
//!
//! | thesis | module |
//! |---|---|
//! | (4.1), (5.33)–(5.47) unicycle, exact flow, linearisation, A, B | [`unicycle`] |
//! | (5.1)–(5.6) zonotopes | [`zonotope`] |
//! | (5.7)–(5.14) constrained zonotopes and CCGs | [`ccg`] |
//! | §5.2 set propagation (5.19)–(5.32), sound model error, ω envelope, funnel | [`propagation`] |
//! | Algorithm 1, (5.48)–(5.67) | [`error_bound`] |
//! | (4.5), (5.68)–(5.71) MPC | [`mpc`] |
//! | (4.5) condensed, Goldfarb–Idnani dual active set (warm-started, allocation-free) | [`qp`] |
//! | (5.72), (5.16) the next-state estimate and the measurement update | [`estimator`] |
//! | Algorithm 2's loop for any vehicle: the reference, the certified fallbacks, the plant, the measurement update | [`closed_loop`] |
//! | Algorithm 2 closed loop of the unicycle, actuation failures, the session metrics | [`session`] |
//! | paths at a speed: the polyline, arc length, the per-step reference (docs/api.md) | [`path`] |
//! | the passive-safety report (failure at every step) | [`passive`] |
//! | passive safety as a constraint: the failures' continuations as QP rows (docs/error-bounds.md) | [`fail_safe`] |
//! | Monte-Carlo check of the failures' continuations of a plan (`POST /v1/verify` `passive`) | [`continuation`] |
//! | acceleration limits as rows on consecutive inputs (docs/acceleration-limits.md) | [`acceleration`] |
//! | the motion model: unicycle or Ackermann, steering and yaw rate (docs/ackermann.md) | [`motion`] |
//! | further motion models' flows (or validated enclosures), Jacobians and remainder bounds: omnidirectional (docs/omni.md), the dynamic unicycle (docs/unicycle-dynamic.md) | [`model`] |
//! | the MPC, the step and Algorithm 2 for any [`model::Model`]: the omnidirectional base and the dynamic unicycle (docs/motion-models.md) | [`generic`] |
//! | an Ackermann vehicle's steering limit as rows on each input, per direction (docs/ackermann.md) | [`steering`] |
//! | the `tight` mode (docs/error-bounds.md) | [`tight`] |
//! | clearance between the samples: the arc's bulge, the certified stop (docs/obstacles.md) | [`swept`] |
//! | the vehicle's footprint: its support and cover over a heading range (docs/footprint.md) | [`footprint`] |
//! | plane geometry: convex hulls, polygon areas and membership, distances, half-plane intersection, zonogon vertices | [`geometry`] |
//! | (5.1) zonotopes as half-spaces and polygons: exact membership and distance | [`halfspace`] |
//! | Monte-Carlo check of a plan (`POST /v1/verify`), tube (5.65)–(5.66) over U | [`verify`] |
//! | obstacles (half-planes, convex polygons, discs, moving), their separating half-planes and exact clearances | [`world`] |
//! | clearance in continuous time (the arc's bulge), the stop certificate of the fallbacks | [`certificate`] |
//! | the deadline of the work a thread runs (a request's compute budget) | [`budget`] |

pub mod acceleration;
pub mod budget;
pub mod ccg;
pub mod certificate;
pub mod closed_loop;
pub mod config;
pub mod conic;
pub mod continuation;
pub mod error_bound;
pub mod estimator;
pub mod fail_safe;
pub mod footprint;
pub mod generic;
pub mod geometry;
pub mod halfspace;
pub mod interval;
pub mod model;
pub mod motion;
pub mod mpc;
pub mod passive;
pub mod path;
pub mod planner;
pub mod propagation;
pub mod qp;
pub mod session;
pub mod steering;
pub mod swept;
pub mod tight;
pub mod unicycle;
pub mod verify;
pub mod world;
pub mod zonotope;
