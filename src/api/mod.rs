//! The JSON wire model (v1, see `openapi.yaml`) and its rendering from domain results.

pub mod json;
pub mod parse;
pub mod render;
pub mod violation;

pub use violation::FieldViolation;
