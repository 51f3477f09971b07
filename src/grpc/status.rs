//! The gRPC side of the one error table (the HTTP side is `http::problem`): every
//! `ServiceError` maps to a code; bad input carries `google.rpc.BadRequest` field violations.

use tonic::{Code, Status};
use tonic_types::{ErrorDetails, FieldViolation, StatusExt};

use super::convert::field_path;
use crate::service::ServiceError;

pub fn to_status(e: &ServiceError) -> Status {
    match e {
        ServiceError::InvalidArgument(fields) => {
            let violations: Vec<FieldViolation> = fields
                .iter()
                .map(|f| FieldViolation::new(field_path(&f.field), f.message.clone()))
                .collect();
            let message = fields
                .iter()
                .map(|f| format!("{}: {}", field_path(&f.field), f.message))
                .collect::<Vec<_>>()
                .join("; ");
            Status::with_error_details(
                Code::InvalidArgument,
                message,
                ErrorDetails::with_bad_request(violations),
            )
        }
        ServiceError::NotFound(msg) => Status::not_found(msg.clone()),
        ServiceError::TooLarge(msg) => Status::resource_exhausted(msg.clone()),
        ServiceError::Overloaded { .. } => Status::resource_exhausted(e.to_string()),
        ServiceError::DeadlineExceeded { .. } | ServiceError::StreamStalled { .. } => {
            Status::deadline_exceeded(e.to_string())
        }
        ServiceError::ShuttingDown => Status::unavailable(e.to_string()),
        ServiceError::Internal(_) => Status::internal("the server could not complete the request"),
    }
}
