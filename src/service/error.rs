//! The one domain error of the service; transports map it to HTTP and gRPC statuses.

use super::request::InvalidRequest;
use super::validate::FieldViolation;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServiceError {
    /// Bad input: 400/422 or INVALID_ARGUMENT, with every offending field.
    #[error("invalid request")]
    InvalidArgument(Vec<FieldViolation>),
    /// An unknown named resource (a scenario): 404 or NOT_FOUND.
    #[error("{0}")]
    NotFound(String),
    /// A result that cannot be represented (non-finite output): 500 or INTERNAL,
    /// with no internals leaked.
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<InvalidRequest> for ServiceError {
    fn from(e: InvalidRequest) -> Self {
        Self::InvalidArgument(e.0)
    }
}
