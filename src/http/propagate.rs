//! POST /v1/propagate: the §5.2 CCG set propagation step.

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use axum::Json;

use super::problem::Problem;
use super::{body_or_problem, parse, svg_response, wants_svg};
use crate::api::json::PropagateRequestJson;
use crate::api::render;
use crate::service::AppState;
use crate::service::{figures, PropagateRequest, ServiceError};

pub(super) async fn run(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, Problem> {
    let bytes = body_or_problem(body)?;
    let wire: PropagateRequestJson = parse(&bytes)?;
    let req =
        PropagateRequest::try_from(wire).map_err(|e| Problem::from(&ServiceError::from(e)))?;
    let model = req.core.model;
    let svg = wants_svg(&headers);
    let (req, out) = state
        .compute("http", None, move |service| {
            let out = service.propagate(&req)?;
            Ok((req, out))
        })
        .await
        .map_err(|e| Problem::from(&e))?;
    if svg {
        let figure = figures::propagation_figure(&req, &out).map_err(|e| Problem::from(&e))?;
        return Ok(svg_response(figure));
    }
    Ok(Json(render::propagation(&out, model)).into_response())
}
