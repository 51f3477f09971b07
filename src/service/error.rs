//! The one domain error of the service. `status_table` in each transport maps every variant
//! to its HTTP status and gRPC code (one table, no wildcard).

use super::request::InvalidRequest;
use crate::api::FieldViolation;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServiceError {
    /// Bad input: 422 (400 for malformed JSON) or INVALID_ARGUMENT, with every offending
    /// field.
    #[error("invalid request")]
    InvalidArgument(Vec<FieldViolation>),
    /// An unknown named resource (a scenario): 404 or NOT_FOUND.
    #[error("{0}")]
    NotFound(String),
    /// A body or a reply over its size limit: 413 or RESOURCE_EXHAUSTED.
    #[error("{0}")]
    TooLarge(String),
    /// The concurrency limit is reached; the request was shed at once: 503 with
    /// Retry-After, or RESOURCE_EXHAUSTED.
    #[error("the server is at its concurrency limit ({limit} requests in flight); retry later")]
    Overloaded { limit: usize },
    /// The compute budget or the client's deadline ran out: 504 or DEADLINE_EXCEEDED.
    #[error("the compute budget of {budget_ms} ms ran out before the work finished")]
    DeadlineExceeded { budget_ms: u64 },
    /// A stream's reader took no data within the write timeout; the stream was ended:
    /// its last line (REST, status 504) or DEADLINE_EXCEEDED (gRPC).
    #[error("the reader took no data for {timeout_ms} ms; the stream was ended")]
    StreamStalled { timeout_ms: u64 },
    /// The server is shutting down: 503 or UNAVAILABLE.
    #[error("the server is shutting down")]
    ShuttingDown,
    /// Something that must not happen (a non-finite output, a panic): 500 or INTERNAL,
    /// with no internals leaked to the client.
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<InvalidRequest> for ServiceError {
    fn from(e: InvalidRequest) -> Self {
        Self::InvalidArgument(e.0)
    }
}
