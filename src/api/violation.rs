//! A violation of the wire model: the JSON pointer (RFC 6901) of a bad field and what is
//! wrong with it. Both transports report these (problem+json `errors`, gRPC `BadRequest`).

use std::fmt;

/// One bad field: a JSON pointer and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldViolation {
    pub field: String,
    pub message: String,
}

impl fmt::Display for FieldViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

/// Escapes a key for use in a JSON pointer (RFC 6901).
pub fn pointer_escape(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}
