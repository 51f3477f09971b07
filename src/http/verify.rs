//! POST /v1/verify: one plan, checked by Monte-Carlo sampling of the exact unicycle.

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::State;
use axum::response::{IntoResponse, Response};

use super::problem::Problem;
use super::{checked, Reply};
use crate::api::json::VerifyRequestJson;
use crate::api::render;
use crate::service::app::Transport;
use crate::service::AppState;
use crate::service::VerifyRequest;

pub(super) async fn run(
    State(state): State<AppState>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, Problem> {
    let req: VerifyRequest = checked::<VerifyRequestJson, _>(body)?;
    let reply = state
        .compute(Transport::Http, None, move |service, _| {
            let (step, report) = service.verify(&req)?;
            Reply::json(&render::verify(&step, &report))
        })
        .await
        .map_err(|e| Problem::from(&e))?;
    Ok(reply.into_response())
}
