//! The JSON wire model (API.md v1) and its rendering from domain results.

pub mod json;
pub mod parse;
pub mod render;
