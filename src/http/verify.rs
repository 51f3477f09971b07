//! POST /v1/verify: one plan, checked by Monte-Carlo sampling of the model's exact flow.

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::State;
use axum::response::{IntoResponse, Response};

use super::problem::Problem;
use super::{checked, Reply};
use crate::api::json::VerifyRequestJson;
use crate::service::app::Transport;
use crate::service::AnyVerifyRequest;
use crate::service::AppState;

pub(super) async fn run(
    State(state): State<AppState>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, Problem> {
    let req: AnyVerifyRequest = checked::<VerifyRequestJson, _>(body)?;
    let reply = state
        .compute(Transport::Http, None, move |service, _| {
            Reply::json(&service.verify_any(&req)?)
        })
        .await
        .map_err(|e| Problem::from(&e))?;
    Ok(reply.into_response())
}
