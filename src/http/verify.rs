//! POST /v1/verify: one plan, checked by Monte-Carlo sampling of the exact unicycle.

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::State;
use axum::response::{IntoResponse, Response};

use super::problem::Problem;
use super::{body_or_problem, parse, Reply};
use crate::api::json::VerifyRequestJson;
use crate::api::render;
use crate::service::app::Transport;
use crate::service::AppState;
use crate::service::{ServiceError, VerifyRequest};

pub(super) async fn run(
    State(state): State<AppState>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, Problem> {
    let bytes = body_or_problem(body)?;
    let wire: VerifyRequestJson = parse(&bytes)?;
    let req = VerifyRequest::try_from(wire).map_err(|e| Problem::from(&ServiceError::from(e)))?;
    let reply = state
        .compute(Transport::Http, None, move |service, _| {
            let (step, report) = service.verify(&req)?;
            Reply::json(&render::verify(&step, &report))
        })
        .await
        .map_err(|e| Problem::from(&e))?;
    Ok(reply.into_response())
}
