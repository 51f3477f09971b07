//! POST /v1/sessions: the whole result as JSON (bounded in size), or streamed as NDJSON
//! (`Accept: application/x-ndjson`): one line per step, then the summary. A client that goes
//! away stops the run within one step.

use std::ops::ControlFlow;

use axum::body::{Body, Bytes};
use axum::extract::rejection::BytesRejection;
use axum::extract::State;
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;

use super::problem::Problem;
use super::{body_or_problem, parse};
use crate::api::json::SessionRequestJson;
use crate::api::render;
use crate::api::FieldViolation;
use crate::service::request::SessionRequest;
use crate::service::runner::Cancel;
use crate::service::AppState;
use crate::service::ServiceError;

pub const NDJSON: &str = "application/x-ndjson";

/// Largest whole-JSON session reply; longer runs must stream.
pub const MAX_SESSION_REPLY_BYTES: usize = 8 << 20;

fn wants_ndjson(headers: &HeaderMap) -> bool {
    headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .any(|v| v.split(',').any(|t| t.trim().starts_with(NDJSON)))
}

pub async fn run(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, Problem> {
    let bytes = body_or_problem(body)?;
    // No body at all is the default scenario; anything else must be a JSON object.
    let wire: SessionRequestJson = if bytes.is_empty() {
        SessionRequestJson::default()
    } else {
        parse(&bytes)?
    };
    let req = SessionRequest::from_json(wire).map_err(|e| Problem::from(&ServiceError::from(e)))?;
    let admission = state.admit("http", None).map_err(|e| Problem::from(&e))?;
    if wants_ndjson(&headers) {
        return Ok(stream(state, req, admission));
    }
    if super::wants_svg(&headers) {
        return figure(state, req, admission).await;
    }
    let cancel = Cancel::default();
    let guard = cancel.guard();
    let service = state.service;
    let (deadline, budget_ms) = (admission.deadline, admission.budget.as_millis() as u64);
    let metrics = state.metrics.clone();
    let result = state
        .runner
        .compute(&admission, move || {
            let mode = req.spec.config.error_bound;
            let mut body = Vec::with_capacity(4096);
            body.extend_from_slice(b"{\"steps\":[");
            let mut too_large = false;
            let mut first = true;
            let outcome = service.run_session_until(&req, deadline, budget_ms, || cancel.is_cancelled(), |step| {
                metrics.observe_qp(step.plan.qp.iterations, render::status(step.plan.qp.outcome));
                metrics.session_steps.with_label_values(&["http"]).inc();
                if !first {
                    body.push(b',');
                }
                first = false;
                let _ = serde_json::to_writer(&mut body, &render::session_step(&step, mode, req.include_plans));
                if body.len() > MAX_SESSION_REPLY_BYTES {
                    too_large = true;
                    return ControlFlow::Break(());
                }
                ControlFlow::Continue(())
            })?;
            if too_large {
                return Err(ServiceError::InvalidArgument(vec![FieldViolation {
                    field: if req.include_plans { "/include_plans".into() } else { "/duration".into() },
                    message: format!(
                        "the reply would exceed {} bytes; stream it with Accept: {NDJSON} (or gRPC RunSession)",
                        MAX_SESSION_REPLY_BYTES
                    ),
                }]));
            }
            body.extend_from_slice(b"],\"final_state\":");
            let _ = serde_json::to_writer(&mut body, &render::zonotope(&outcome.final_state));
            body.extend_from_slice(b",\"metrics\":");
            let _ = serde_json::to_writer(&mut body, &render::metrics(&outcome.metrics));
            body.push(b'}');
            Ok(body)
        })
        .await;
    guard.disarm();
    drop(admission);
    state.metrics.in_flight.set(state.runner.in_flight() as i64);
    let body = result.map_err(|e| Problem::from(&e))?;
    let mut res = (StatusCode::OK, body).into_response();
    res.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    Ok(res)
}

/// Figs. 6.1–6.3 of the whole run as one SVG document (bounded like the JSON reply).
async fn figure(
    state: AppState,
    req: SessionRequest,
    admission: crate::service::runner::Admission,
) -> Result<Response, Problem> {
    let cancel = Cancel::default();
    let guard = cancel.guard();
    let service = state.service;
    let (deadline, budget_ms) = (admission.deadline, admission.budget.as_millis() as u64);
    let result = state
        .runner
        .compute(&admission, move || {
            let mut steps = Vec::new();
            let outcome = service.run_session_until(
                &req,
                deadline,
                budget_ms,
                || cancel.is_cancelled(),
                |step| {
                    steps.push(step);
                    ControlFlow::Continue(())
                },
            )?;
            let svg = crate::service::figures::session_figure(&req, &steps, &outcome)?;
            if svg.len() > MAX_SESSION_REPLY_BYTES {
                return Err(ServiceError::InvalidArgument(vec![FieldViolation {
                    field: "/duration".into(),
                    message: format!(
                        "the figure would exceed {MAX_SESSION_REPLY_BYTES} bytes; draw a shorter run"
                    ),
                }]));
            }
            Ok(svg)
        })
        .await;
    guard.disarm();
    drop(admission);
    state.metrics.in_flight.set(state.runner.in_flight() as i64);
    Ok(super::svg_response(result.map_err(|e| Problem::from(&e))?))
}

/// One JSON line per step, then `{"final_state": …, "metrics": …}`; an error after the
/// stream started becomes a last line `{"error": problem}`.
fn stream(
    state: AppState,
    req: SessionRequest,
    admission: crate::service::runner::Admission,
) -> Response {
    let (tx, rx) = mpsc::channel::<Result<Bytes, std::io::Error>>(16);
    let service = state.service;
    tokio::spawn(async move {
        let (deadline, budget_ms) = (admission.deadline, admission.budget.as_millis() as u64);
        let metrics = state.metrics.clone();
        let step_tx = tx.clone();
        let result = state
            .runner
            .compute(&admission, move || {
                let mode = req.spec.config.error_bound;
                let outcome = service.run_session_until(
                    &req,
                    deadline,
                    budget_ms,
                    || step_tx.is_closed(),
                    |step| {
                        metrics.observe_qp(
                            step.plan.qp.iterations,
                            render::status(step.plan.qp.outcome),
                        );
                        metrics.session_steps.with_label_values(&["http"]).inc();
                        let mut line = serde_json::to_vec(&render::session_step(
                            &step,
                            mode,
                            req.include_plans,
                        ))
                        .unwrap_or_default();
                        line.push(b'\n');
                        // A closed channel means the client went away: stop here.
                        match step_tx.blocking_send(Ok(Bytes::from(line))) {
                            Ok(()) => ControlFlow::Continue(()),
                            Err(_) => ControlFlow::Break(()),
                        }
                    },
                )?;
                let summary = serde_json::json!({
                    "final_state": render::zonotope(&outcome.final_state),
                    "metrics": render::metrics(&outcome.metrics),
                });
                Ok((outcome.completed, summary))
            })
            .await;
        let last = match result {
            Ok((true, summary)) => Some(summary),
            Ok((false, _)) => None,
            Err(e) => Some(serde_json::json!({ "error": Problem::from(&e) })),
        };
        if let Some(v) = last {
            let mut line = serde_json::to_vec(&v).unwrap_or_default();
            line.push(b'\n');
            let _ = tx.send(Ok(Bytes::from(line))).await;
        }
        drop(admission);
        state.metrics.in_flight.set(state.runner.in_flight() as i64);
    });
    let mut res = Body::from_stream(ReceiverStream::new(rx)).into_response();
    res.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(NDJSON));
    res
}
