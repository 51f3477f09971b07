//! Helpers shared by the test modules.

pub mod certify;
pub mod cli;
pub mod collide;
pub mod grpc;
pub mod http;
pub mod one_step;
pub mod requests;
pub mod sample;
pub mod server;
pub mod svg;

pub use requests::plan_request;
pub use server::TestServer;
