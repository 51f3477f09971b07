//! RFC 9457 problem details: every error body of the REST API is `application/problem+json`.

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use crate::api::FieldViolation;
use crate::service::ServiceError;

pub const PROBLEM_JSON: &str = "application/problem+json";

/// One offending field, named by JSON pointer (RFC 9457 §3, "errors" extension).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ProblemField {
    pub pointer: String,
    pub detail: String,
}

/// A problem document.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Problem {
    #[serde(rename = "type")]
    pub kind: String,
    pub title: String,
    pub status: u16,
    pub detail: String,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<ProblemField>,
    #[serde(skip)]
    retry_after: Option<u32>,
}

impl Problem {
    pub fn new(status: StatusCode, kind: &str, title: &str, detail: impl Into<String>) -> Self {
        Self {
            kind: format!("urn:zonoplan:problem:{kind}"),
            title: title.into(),
            status: status.as_u16(),
            detail: detail.into(),
            errors: Vec::new(),
            retry_after: None,
        }
    }

    pub fn with_fields(mut self, fields: &[FieldViolation]) -> Self {
        self.errors = fields
            .iter()
            .map(|f| ProblemField {
                pointer: f.field.clone(),
                detail: f.message.clone(),
            })
            .collect();
        self
    }

    pub fn retry_after(mut self, seconds: u32) -> Self {
        self.retry_after = Some(seconds);
        self
    }

    /// A body that is not valid JSON for the endpoint (syntax, types, unknown fields).
    pub fn malformed(v: &FieldViolation) -> Self {
        Self::new(
            StatusCode::BAD_REQUEST,
            "malformed-request",
            "Malformed request body",
            v.message.clone(),
        )
        .with_fields(std::slice::from_ref(v))
    }

    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not-found", "Not found", detail)
    }

    pub fn status(&self) -> StatusCode {
        StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR)
    }
}

impl From<&ServiceError> for Problem {
    /// The HTTP side of the one error table (the gRPC side is in `grpc::status`).
    fn from(e: &ServiceError) -> Self {
        match e {
            ServiceError::InvalidArgument(fields) => Problem::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-request",
                "Invalid request",
                fields
                    .iter()
                    .map(|f| f.to_string())
                    .collect::<Vec<_>>()
                    .join("; "),
            )
            .with_fields(fields),
            ServiceError::NotFound(msg) => Problem::not_found(msg.clone()),
            ServiceError::TooLarge(msg) => Problem::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                "too-large",
                "Content too large",
                msg.clone(),
            ),
            ServiceError::Overloaded { .. } => Problem::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "overloaded",
                "Overloaded",
                e.to_string(),
            )
            .retry_after(1),
            ServiceError::DeadlineExceeded { .. } => Problem::new(
                StatusCode::GATEWAY_TIMEOUT,
                "deadline-exceeded",
                "Compute budget exceeded",
                e.to_string(),
            ),
            ServiceError::StreamStalled { .. } => Problem::new(
                StatusCode::GATEWAY_TIMEOUT,
                "stream-stalled",
                "Stream reader stalled",
                e.to_string(),
            ),
            ServiceError::ShuttingDown => Problem::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "shutting-down",
                "Shutting down",
                e.to_string(),
            )
            .retry_after(1),
            // Internals are logged where they happen, never sent.
            ServiceError::Internal(_) => Problem::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "Internal error",
                "the server could not complete the request",
            ),
        }
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let status = self.status();
        let body = serde_json::to_vec(&self).unwrap_or_default();
        let mut res = (status, body).into_response();
        res.headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(s) = self.retry_after {
            res.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        res
    }
}

impl IntoResponse for ServiceError {
    fn into_response(self) -> Response {
        Problem::from(&self).into_response()
    }
}
