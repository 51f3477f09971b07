//! The REST transport (axum): wire JSON ↔ domain, nothing else. Every error body is
//! problem+json; every request gets a span and metrics keyed by its matched route.

mod console;
pub mod problem;
mod propagate;
mod sessions;
mod verify;

use std::future::Future;
use std::time::Instant;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, MatchedPath, Path, Request, State};
use axum::handler::Handler;
use axum::http::Method;
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{on, MethodFilter, MethodRouter};
use axum::{Json, Router};
use tokio::net::TcpListener;
use tower_http::catch_panic::CatchPanicLayer;
use tracing::Instrument;

use self::problem::Problem;
use crate::api::json::PlanRequestJson;
use crate::api::parse::from_json_slice;
use crate::api::render;
use crate::api::FieldViolation;
use crate::net::ConnLimits;
use crate::service::app::Transport;
use crate::service::models;
use crate::service::request::{InvalidRequest, PlanRequest};
use crate::service::validate::limits;
use crate::service::AppState;
use crate::service::ServiceError;
use crate::service::{figures, scenarios};
use crate::telemetry;

/// The contract, served as written.
pub const OPENAPI_YAML: &str = include_str!("../../openapi.yaml");

/// One route: a method on a path and its handler.
struct Route {
    method: Method,
    path: &'static str,
    handler: MethodRouter<AppState>,
}

fn route<H, T>(method: Method, path: &'static str, handler: H) -> Route
where
    H: Handler<T, AppState>,
    T: 'static,
{
    let filter = MethodFilter::try_from(method.clone()).expect("a standard method");
    Route {
        method,
        path,
        handler: on(filter, handler),
    }
}

/// Every route. The router is built from this table and [`route_table`] reads it, so the
/// contract test asks the router what it serves.
fn routes() -> Vec<Route> {
    vec![
        route(Method::POST, "/v1/plan", plan),
        route(Method::POST, "/v1/sessions", sessions::run),
        route(Method::POST, "/v1/propagate", propagate::run),
        route(Method::POST, "/v1/verify", verify::run),
        route(Method::GET, "/v1/scenarios", list_scenarios),
        route(Method::GET, "/v1/scenarios/{name}", get_scenario),
        route(Method::GET, "/healthz", healthz),
        route(Method::GET, "/readyz", readyz),
        route(Method::GET, "/metrics", metrics),
        route(Method::GET, "/openapi.yaml", openapi),
        route(Method::GET, "/", console::index),
        route(Method::GET, "/console/{asset}", console::asset),
    ]
}

/// (method, path) of every route the router serves (axum answers HEAD on GET routes too).
pub fn route_table() -> Vec<(Method, &'static str)> {
    routes().into_iter().map(|r| (r.method, r.path)).collect()
}

/// The REST router (tested in-process and served by [`serve`]).
pub fn router(state: AppState) -> Router {
    let routes = routes()
        .into_iter()
        .fold(Router::new(), |r, route| r.route(route.path, route.handler));
    with_middleware(routes, state)
}

/// The middleware every route gets: problem+json fallbacks (404, 405), the body limit,
/// panics turned into a problem+json 500, and, around all of them, the request ID, the
/// request span and the metrics.
pub fn with_middleware(routes: Router<AppState>, state: AppState) -> Router {
    routes
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(limits::MAX_BODY_BYTES))
        .layer(CatchPanicLayer::custom(|_| {
            tracing::error!("handler panicked");
            Problem::from(&ServiceError::Internal("panic".into())).into_response()
        }))
        .layer(middleware::from_fn_with_state(state.clone(), track))
        .with_state(state)
}

/// Serves the router on a bound listener until `shutdown` resolves, then drains, behind
/// the connection defences of [`crate::net`] (a request body slower than the read timeout
/// is answered 408).
///
/// # Errors
/// If the listener fails.
pub async fn serve(
    state: AppState,
    listener: TcpListener,
    limits: ConnLimits,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let metrics = state.metrics.clone();
    crate::net::serve(
        "http",
        listener,
        router(state),
        limits,
        metrics,
        false,
        shutdown,
    )
    .await?;
    Ok(())
}

/// The method as a metric label: the standard methods, or `other`. Clients choose the
/// method freely, so the raw string would let any client mint new series.
fn method_label(method: &Method) -> &'static str {
    match *method {
        Method::GET => "GET",
        Method::HEAD => "HEAD",
        Method::POST => "POST",
        Method::PUT => "PUT",
        Method::PATCH => "PATCH",
        Method::DELETE => "DELETE",
        Method::OPTIONS => "OPTIONS",
        Method::CONNECT => "CONNECT",
        Method::TRACE => "TRACE",
        _ => "other",
    }
}

/// One span per request (request ID, route, method, status, latency) and the request
/// metrics. The request ID ([`telemetry::request_id`]) replaces the caller's header for the
/// handlers, is a field of every log line the request causes (the span's), and is echoed
/// in the `x-request-id` response header and as `request_id` in a problem+json body.
async fn track(State(state): State<AppState>, mut req: Request, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_string(), |m| m.as_str().to_string());
    let method = method_label(req.method());
    let id = telemetry::request_id(req.headers());
    req.headers_mut()
        .insert(telemetry::REQUEST_ID_HEADER, id.clone());
    let request_id = id.to_str().unwrap_or_default().to_string();
    use tracing::field::Empty;
    // The `otel.*` fields name the span for a tracing backend; they are recorded only when
    // traces are exported, so the log lines stay as they were.
    macro_rules! request_span {
        ($target:expr) => {
            tracing::info_span!(
                target: $target,
                "http",
                %request_id,
                %route,
                %method,
                status = Empty,
                latency_us = Empty,
                otel.name = Empty,
                otel.kind = Empty,
                otel.status_code = Empty,
            )
        };
    }
    // Probes and scrapes come every few seconds from every kubelet and Prometheus: their
    // spans are logged as any other but never traced ([`telemetry::UNTRACED_TARGET`]).
    let probe = matches!(route.as_str(), "/healthz" | "/readyz" | "/metrics");
    let span = if probe {
        request_span!(telemetry::UNTRACED_TARGET)
    } else {
        request_span!("zonoplan::http")
    };
    let traced = !probe && telemetry::exporting();
    if traced {
        // A child of the caller's span (W3C `traceparent`), before the span is entered.
        telemetry::adopt_remote_parent(&span, req.headers());
        span.record("otel.name", format!("{method} {route}"));
        span.record("otel.kind", "server");
    }
    let started = Instant::now();
    let res = next.run(req).instrument(span.clone()).await;
    let res = with_request_id(res, id, &request_id).await;
    let elapsed = started.elapsed();
    let status = res.status().as_u16();
    // As i64: the OpenTelemetry layer would turn unsigned values into strings.
    span.record("status", i64::from(status));
    span.record("latency_us", elapsed.as_micros() as i64);
    if traced && res.status().is_server_error() {
        span.record("otel.status_code", "error");
    }
    span.in_scope(|| tracing::info!(status, latency_us = elapsed.as_micros() as u64, "request"));
    state
        .metrics
        .http_requests
        .with_label_values(&[route.as_str(), method, &status.to_string()])
        .inc();
    state
        .metrics
        .http_duration
        .with_label_values(&[route.as_str(), method])
        .observe(elapsed.as_secs_f64());
    res
}

/// Largest problem+json body that gets its `request_id` added (problems are a few hundred
/// bytes; a bigger one is passed on as it is).
const MAX_PROBLEM_BYTES: usize = 1 << 20;

/// The reply with the request ID in its `x-request-id` header and, for a problem+json body,
/// as its `request_id` member.
async fn with_request_id(res: Response, id: HeaderValue, request_id: &str) -> Response {
    let (mut parts, body) = res.into_parts();
    parts.headers.insert(telemetry::REQUEST_ID_HEADER, id);
    let is_problem = parts
        .headers
        .get(header::CONTENT_TYPE)
        .is_some_and(|ct| ct.as_bytes().starts_with(problem::PROBLEM_JSON.as_bytes()));
    if !is_problem {
        return Response::from_parts(parts, body);
    }
    let bytes = match axum::body::to_bytes(body, MAX_PROBLEM_BYTES).await {
        Ok(bytes) => bytes,
        Err(e) => {
            tracing::error!(error = %e, "problem body unreadable");
            parts.headers.remove(header::CONTENT_LENGTH);
            return Response::from_parts(parts, axum::body::Body::empty());
        }
    };
    let body = match serde_json::from_slice::<serde_json::Map<String, serde_json::Value>>(&bytes) {
        Ok(mut problem) => {
            problem.insert("request_id".into(), request_id.into());
            serde_json::to_vec(&problem).map_or(bytes, Bytes::from)
        }
        Err(_) => bytes,
    };
    parts.headers.remove(header::CONTENT_LENGTH);
    Response::from_parts(parts, axum::body::Body::from(body))
}

/// The body, or the problem its rejection deserves (413 over the limit).
pub(crate) fn body_or_problem(body: Result<Bytes, BytesRejection>) -> Result<Bytes, Problem> {
    body.map_err(|r| {
        let status = r.status();
        if std::error::Error::source(&r).is_some_and(crate::net::is_body_timeout) {
            Problem::new(
                StatusCode::REQUEST_TIMEOUT,
                "request-timeout",
                "Request body too slow",
                r.body_text(),
            )
        } else if status == StatusCode::PAYLOAD_TOO_LARGE {
            Problem::new(
                status,
                "too-large",
                "Content too large",
                format!(
                    "the request body is limited to {} bytes",
                    limits::MAX_BODY_BYTES
                ),
            )
        } else {
            Problem::new(
                status,
                "malformed-request",
                "Unreadable request body",
                r.body_text(),
            )
        }
    })
}

pub(crate) fn parse<T: serde::de::DeserializeOwned + serde::Serialize>(
    bytes: &[u8],
) -> Result<T, Problem> {
    from_json_slice(bytes).map_err(|v: FieldViolation| Problem::malformed(&v))
}

/// A request body as the validated request `R` of its wire type `W`: the body's own
/// problems (too slow, too large), then malformed JSON (400), then invalid fields (422).
pub(crate) fn checked<W, R>(body: Result<Bytes, BytesRejection>) -> Result<R, Problem>
where
    W: serde::de::DeserializeOwned + serde::Serialize,
    R: TryFrom<W, Error = InvalidRequest>,
{
    let wire: W = parse(&body_or_problem(body)?)?;
    R::try_from(wire).map_err(|e| Problem::from(&ServiceError::from(e)))
}

pub const SVG: &str = "image/svg+xml";

/// Whether the client asked for the figure (`Accept: image/svg+xml`).
pub(crate) fn wants_svg(headers: &HeaderMap) -> bool {
    headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .any(|v| v.split(',').any(|t| t.trim().starts_with(SVG)))
}

pub(crate) fn svg_response(svg: String) -> Response {
    let mut res = (StatusCode::OK, svg).into_response();
    res.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(SVG));
    res
}

async fn plan(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, Problem> {
    let wire: PlanRequestJson = parse(&body_or_problem(body)?)?;
    let svg = wants_svg(&headers);
    if let Some(kind) = models::kind_of(wire.config.as_ref()) {
        let invalid = |e: InvalidRequest| Problem::from(&ServiceError::from(e));
        let req = models::plan_request(kind, &wire).map_err(invalid)?;
        let reply = if svg {
            state
                .plan_model_figure(Transport::Http, req, None)
                .await
                .map(Reply::Svg)
        } else {
            state
                .plan_model(Transport::Http, req, None, Reply::json)
                .await
        };
        return Ok(reply.map_err(|e| Problem::from(&e))?.into_response());
    }
    let req = PlanRequest::try_from(wire).map_err(|e| Problem::from(&ServiceError::from(e)))?;
    let mode = req.config.error_bound;
    // The reply is rendered on the compute slot too: a figure is work like the plan.
    let reply = state
        .plan(Transport::Http, req, None, move |req, step| {
            if svg {
                figures::plan_figure(req, step).map(Reply::Svg)
            } else {
                Reply::json(&render::plan(step, mode))
            }
        })
        .await
        .map_err(|e| Problem::from(&e))?;
    Ok(reply.into_response())
}

/// A reply rendered on the compute slot: JSON bytes or an SVG document.
pub(crate) enum Reply {
    Json(Vec<u8>),
    Svg(String),
}

impl Reply {
    /// # Errors
    /// `Internal` if the value cannot be serialised (logged; never a truncated body).
    pub(crate) fn json(value: &impl serde::Serialize) -> Result<Self, ServiceError> {
        serde_json::to_vec(value).map(Self::Json).map_err(|e| {
            tracing::error!(error = %e, "reply serialisation failed");
            ServiceError::Internal(format!("reply serialisation failed: {e}"))
        })
    }
}

impl IntoResponse for Reply {
    fn into_response(self) -> Response {
        match self {
            Self::Json(body) => {
                let mut res = (StatusCode::OK, body).into_response();
                res.headers_mut().insert(
                    header::CONTENT_TYPE,
                    HeaderValue::from_static("application/json"),
                );
                res
            }
            Self::Svg(svg) => svg_response(svg),
        }
    }
}

fn scenario_json(s: &scenarios::Scenario) -> serde_json::Value {
    let mut obj = serde_json::Map::new();
    obj.insert("name".into(), s.name.clone().into());
    if let Ok(serde_json::Value::Object(rest)) = serde_json::to_value(&s.spec) {
        obj.extend(rest);
    }
    serde_json::Value::Object(obj)
}

async fn list_scenarios() -> Json<serde_json::Value> {
    let all: Vec<_> = scenarios::all().iter().map(scenario_json).collect();
    Json(serde_json::json!({ "scenarios": all }))
}

async fn get_scenario(Path(name): Path<String>) -> Result<Json<serde_json::Value>, Problem> {
    scenarios::get(&name)
        .map(|s| Json(scenario_json(s)))
        .ok_or_else(|| {
            Problem::not_found(format!(
                "unknown scenario {name:?}; known: {}",
                scenarios::names().collect::<Vec<_>>().join(", ")
            ))
        })
}

async fn healthz() -> Json<serde_json::Value> {
    Json(serde_json::json!({ "status": "ok" }))
}

async fn readyz(State(state): State<AppState>) -> Response {
    if state.is_ready() {
        Json(serde_json::json!({ "status": "ready" })).into_response()
    } else {
        Problem::from(&ServiceError::ShuttingDown).into_response()
    }
}

async fn metrics(State(state): State<AppState>) -> Response {
    let mut res = state.metrics_text().into_response();
    res.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
    );
    res
}

async fn openapi() -> Response {
    let mut res = OPENAPI_YAML.into_response();
    res.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/yaml"),
    );
    res
}

async fn not_found(req: Request) -> Problem {
    Problem::not_found(format!(
        "no route for {} {}",
        req.method(),
        req.uri().path()
    ))
}

async fn method_not_allowed(req: Request) -> Problem {
    Problem::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "method-not-allowed",
        "Method not allowed",
        format!("{} is not allowed on {}", req.method(), req.uri().path()),
    )
}
