//! POST /v1/sessions: the whole result as JSON (bounded in size), or streamed as NDJSON
//! (`Accept: application/x-ndjson`): one line per step, then the summary. A client that goes
//! away stops the run within one step.

use std::ops::ControlFlow;

use axum::body::{Body, Bytes};
use axum::extract::rejection::BytesRejection;
use axum::extract::State;
use axum::http::{header, HeaderMap, HeaderValue};
use axum::response::{IntoResponse, Response};
use futures_util::StreamExt;

use super::problem::Problem;
use super::{body_or_problem, parse, Reply};
use crate::api::json::SessionRequestJson;
use crate::api::render;
use crate::api::FieldViolation;
use crate::core::config::ErrorBoundMode;
use crate::core::session::{SessionOutcome, SessionStep};
use crate::service::any_session::{AnySessionRequest, ModelStepItem, StepItem};
use crate::service::app::{SessionConsumer, Transport};
use crate::service::runner::{Cancel, Slot};
use crate::service::stream::{SessionEnd, SessionSink};
use crate::service::{figures, AppState, ServiceError};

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
    let req =
        AnySessionRequest::from_json(wire).map_err(|e| Problem::from(&ServiceError::from(e)))?;
    let admission = state
        .admit(Transport::Http, None)
        .map_err(|e| Problem::from(&e))?;
    if wants_ndjson(&headers) {
        let sink = NdjsonLines {
            mode: req.error_bound(),
            include_plans: req.include_plans(),
        };
        let lines = state.session_stream(Transport::Http, req, admission, sink);
        let mut res = Body::from_stream(lines.map(Ok::<_, std::io::Error>)).into_response();
        res.headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(NDJSON));
        return Ok(res);
    }
    // A client that goes away (the handler future dropped) stops the run within one step.
    let cancel = Cancel::default();
    let guard = cancel.guard();
    let stop = move || cancel.is_cancelled();
    let reply = if super::wants_svg(&headers) {
        let figure = Figure::default();
        state
            .session(Transport::Http, req, &admission, stop, figure)
            .await
    } else {
        let body = WholeJson::new(req.error_bound(), req.include_plans());
        state
            .session(Transport::Http, req, &admission, stop, body)
            .await
    };
    guard.disarm();
    drop(admission);
    Ok(reply.map_err(|e| Problem::from(&e))?.into_response())
}

fn too_large_or_invalid(field: &str, message: String) -> ServiceError {
    ServiceError::InvalidArgument(vec![FieldViolation {
        field: field.into(),
        message,
    }])
}

/// The whole run as one JSON document `{"steps": […], "final_state": …, "metrics": …}`,
/// written step by step and bounded in size.
struct WholeJson {
    body: Vec<u8>,
    mode: ErrorBoundMode,
    include_plans: bool,
}

impl WholeJson {
    fn new(mode: ErrorBoundMode, include_plans: bool) -> Self {
        let mut body = Vec::with_capacity(4096);
        body.extend_from_slice(b"{\"steps\":[");
        Self {
            body,
            mode,
            include_plans,
        }
    }
}

impl SessionConsumer for WholeJson {
    type Output = Reply;

    fn step(&mut self, step: StepItem, _: &mut Slot) -> Result<ControlFlow<()>, ServiceError> {
        if self.body.last() != Some(&b'[') {
            self.body.push(b',');
        }
        write_json(&mut self.body, &step.json(self.mode, self.include_plans))?;
        if self.body.len() > MAX_SESSION_REPLY_BYTES {
            let field = if self.include_plans {
                "/include_plans"
            } else {
                "/duration"
            };
            return Err(too_large_or_invalid(
                field,
                format!(
                    "the reply would exceed {MAX_SESSION_REPLY_BYTES} bytes; stream it with Accept: {NDJSON} (or gRPC RunSession)"
                ),
            ));
        }
        Ok(ControlFlow::Continue(()))
    }

    fn finish(
        mut self,
        _: &AnySessionRequest,
        outcome: SessionOutcome,
        _: &mut Slot,
    ) -> Result<Reply, ServiceError> {
        self.body.extend_from_slice(b"],\"final_state\":");
        write_json(&mut self.body, &render::zonotope(&outcome.final_state))?;
        self.body.extend_from_slice(b",\"metrics\":");
        write_json(&mut self.body, &render::metrics(&outcome.metrics))?;
        self.body.extend_from_slice(b",\"passive_safety\":");
        let passive = outcome.metrics.passive_safety.as_ref();
        write_json(&mut self.body, &passive.map(render::passive_safety))?;
        self.body.push(b'}');
        Ok(Reply::Json(self.body))
    }
}

/// Figs. 6.1–6.3 of the whole run as one SVG document (bounded like the JSON reply): the
/// unicycle's steps or a generic model's, whichever the run makes.
#[derive(Default)]
struct Figure {
    steps: Vec<SessionStep>,
    model_steps: Vec<ModelStepItem>,
}

impl SessionConsumer for Figure {
    type Output = Reply;

    fn step(&mut self, step: StepItem, _: &mut Slot) -> Result<ControlFlow<()>, ServiceError> {
        match step {
            StepItem::Unicycle(step) => self.steps.push(step),
            StepItem::Model(step) => self.model_steps.push(step),
        }
        Ok(ControlFlow::Continue(()))
    }

    fn finish(
        self,
        req: &AnySessionRequest,
        outcome: SessionOutcome,
        _: &mut Slot,
    ) -> Result<Reply, ServiceError> {
        let svg = match req {
            AnySessionRequest::Unicycle(req) => {
                figures::session_figure(req, &self.steps, &outcome)?
            }
            AnySessionRequest::Model { session, .. } => {
                figures::model_session_figure(session, &self.model_steps, &outcome)?
            }
        };
        if svg.len() > MAX_SESSION_REPLY_BYTES {
            return Err(too_large_or_invalid(
                "/duration",
                format!(
                    "the figure would exceed {MAX_SESSION_REPLY_BYTES} bytes; draw a shorter run"
                ),
            ));
        }
        Ok(Reply::Svg(svg))
    }
}

/// Serialises one value into `out`.
///
/// # Errors
/// `Internal` (logged) if serde cannot: the reply fails visibly, never with a hole in it.
fn write_json(out: &mut Vec<u8>, value: &impl serde::Serialize) -> Result<(), ServiceError> {
    serde_json::to_writer(out, value).map_err(|e| {
        tracing::error!(error = %e, "session serialisation failed");
        ServiceError::Internal(format!("session serialisation failed: {e}"))
    })
}

/// One JSON line of `value`.
///
/// # Errors
/// As [`write_json`].
pub fn ndjson_line(value: &impl serde::Serialize) -> Result<Bytes, ServiceError> {
    let mut line = Vec::with_capacity(1024);
    write_json(&mut line, value)?;
    line.push(b'\n');
    Ok(Bytes::from(line))
}

/// The last line when even the error cannot be serialised: fixed text, still valid JSON.
const FALLBACK_ERROR_LINE: &str = "{\"error\":{\"type\":\"urn:zonoplan:problem:internal\",\"title\":\"Internal error\",\"status\":500}}\n";

/// NDJSON: one line per step, then `{"final_state": …, "metrics": …}`; an error after the
/// stream started (an unserialisable step included) becomes a last line `{"error": problem}`.
pub struct NdjsonLines {
    pub mode: ErrorBoundMode,
    pub include_plans: bool,
}

impl SessionSink for NdjsonLines {
    type Item = Bytes;

    fn step(&self, step: &StepItem) -> Result<Bytes, ServiceError> {
        ndjson_line(&step.json(self.mode, self.include_plans))
    }

    fn end(&self, end: SessionEnd<'_>) -> Option<Bytes> {
        let line = match end {
            SessionEnd::ReaderGone => return None,
            SessionEnd::Completed(outcome) => ndjson_line(&serde_json::json!({
                "final_state": render::zonotope(&outcome.final_state),
                "metrics": render::metrics(&outcome.metrics),
                "passive_safety": outcome.metrics.passive_safety.as_ref().map(render::passive_safety),
            })),
            SessionEnd::Failed(e) => ndjson_line(&serde_json::json!({ "error": Problem::from(e) })),
        };
        // `ndjson_line` has logged the failure.
        Some(line.unwrap_or_else(|_| Bytes::from_static(FALLBACK_ERROR_LINE.as_bytes())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value serde refuses (a map with non-string keys).
    fn unserialisable() -> std::collections::BTreeMap<(u8, u8), u8> {
        [((1, 2), 3)].into_iter().collect()
    }

    #[test]
    fn a_value_that_cannot_be_serialised_is_an_error_not_an_empty_line() {
        let e = ndjson_line(&unserialisable()).unwrap_err();
        assert!(matches!(e, ServiceError::Internal(_)), "{e:?}");
        let mut body = b"[".to_vec();
        assert!(write_json(&mut body, &unserialisable()).is_err());
    }

    #[test]
    fn a_failed_stream_ends_with_an_error_line() {
        let sink = NdjsonLines {
            mode: ErrorBoundMode::Tight,
            include_plans: false,
        };
        let e = ServiceError::Internal("session serialisation failed".into());
        let line = sink.end(SessionEnd::Failed(&e)).unwrap();
        assert!(line.ends_with(b"\n"));
        let v: serde_json::Value = serde_json::from_slice(&line).unwrap();
        assert_eq!(v["error"]["status"], 500, "{v}");
        let stalled = ServiceError::StreamStalled { timeout_ms: 10 };
        let v: serde_json::Value =
            serde_json::from_slice(&sink.end(SessionEnd::Failed(&stalled)).unwrap()).unwrap();
        assert_eq!(
            v["error"]["type"], "urn:zonoplan:problem:stream-stalled",
            "{v}"
        );
        assert!(sink.end(SessionEnd::ReaderGone).is_none());
        let fallback: serde_json::Value = serde_json::from_str(FALLBACK_ERROR_LINE).unwrap();
        assert_eq!(fallback["error"]["status"], 500);
    }
}
