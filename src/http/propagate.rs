//! POST /v1/propagate: the §5.2 CCG set propagation step.

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};

use super::problem::Problem;
use super::{checked, wants_svg, Reply};
use crate::api::json::PropagateRequestJson;
use crate::api::render;
use crate::service::app::Transport;
use crate::service::AppState;
use crate::service::{figures, PropagateRequest};

pub(super) async fn run(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, Problem> {
    let req: PropagateRequest = checked::<PropagateRequestJson, _>(body)?;
    let model = req.core.model;
    let svg = wants_svg(&headers);
    let reply = state
        .compute(Transport::Http, None, move |service, _| {
            let out = service.propagate(&req)?;
            if svg {
                figures::propagation_figure(&req, &out).map(Reply::Svg)
            } else {
                Reply::json(&render::propagation(&out, model))
            }
        })
        .await
        .map_err(|e| Problem::from(&e))?;
    Ok(reply.into_response())
}
