//! The gRPC transport (tonic): `zonoplan.v1.Planner`, `grpc.health.v1.Health` (NOT_SERVING
//! once shutdown begins) and server reflection (v1 and v1alpha, since common tools speak
//! only one of them). Handlers only convert, call the service, convert back.

pub mod convert;
mod status;

use std::future::Future;
use std::pin::Pin;
use std::time::{Duration, Instant};

use http_body_util::BodyExt;
use tokio::net::TcpListener;
use tokio_stream::Stream;
use tonic::{Request, Response, Status};
use tracing::Instrument;

use crate::api::{render, FieldViolation};
use crate::core::config::ErrorBoundMode;
use crate::net::ConnLimits;
use crate::service::any_session::{AnySessionRequest, StepItem};
use crate::service::app::Transport;
use crate::service::models;
use crate::service::request::{InvalidRequest, PlanRequest};
use crate::service::runner::Slot;
use crate::service::stream::{SessionEnd, SessionSink};
use crate::service::validate::limits;
use crate::service::AppState;
use crate::service::ServiceError;
use crate::service::{AnyVerifyRequest, PlannerService, PropagateRequest};
use crate::telemetry;

pub use self::status::to_status;

/// Generated from `proto/zonoplan/v1/planner.proto`.
pub mod pb {
    #![allow(clippy::all, clippy::pedantic, missing_docs)]
    tonic::include_proto!("zonoplan.v1");

    /// The encoded descriptor set, for reflection.
    pub const FILE_DESCRIPTOR_SET: &[u8] =
        include_bytes!(concat!(env!("OUT_DIR"), "/zonoplan_descriptor.bin"));
}

use pb::planner_server::{Planner, PlannerServer};

/// Largest encoded reply; sessions stream one message per step, so this bounds one step.
pub const MAX_REPLY_BYTES: usize = 4 << 20;

/// The Planner service over shared state.
#[derive(Clone)]
pub struct GrpcPlanner {
    state: AppState,
}

/// The client's `grpc-timeout`, trimmed so that our DEADLINE_EXCEEDED answer arrives before
/// tonic's own timeout cancels the call.
fn client_deadline(metadata: &tonic::metadata::MetadataMap) -> Option<Duration> {
    let raw = metadata.get("grpc-timeout")?.to_str().ok()?;
    let (digits, unit) = raw.split_at(raw.len().checked_sub(1)?);
    let n: u64 = digits.parse().ok()?;
    let d = match unit {
        "H" => Duration::from_secs(n.saturating_mul(3600)),
        "M" => Duration::from_secs(n.saturating_mul(60)),
        "S" => Duration::from_secs(n),
        "m" => Duration::from_millis(n),
        "u" => Duration::from_micros(n),
        "n" => Duration::from_nanos(n),
        _ => return None,
    };
    Some(d.mul_f64(0.9))
}

/// The canonical name of a status code (`RESOURCE_EXHAUSTED`), as gRPC tools print it.
pub fn code_name(code: tonic::Code) -> &'static str {
    use tonic::Code;
    match code {
        Code::Ok => "OK",
        Code::Cancelled => "CANCELLED",
        Code::Unknown => "UNKNOWN",
        Code::InvalidArgument => "INVALID_ARGUMENT",
        Code::DeadlineExceeded => "DEADLINE_EXCEEDED",
        Code::NotFound => "NOT_FOUND",
        Code::AlreadyExists => "ALREADY_EXISTS",
        Code::PermissionDenied => "PERMISSION_DENIED",
        Code::ResourceExhausted => "RESOURCE_EXHAUSTED",
        Code::FailedPrecondition => "FAILED_PRECONDITION",
        Code::Aborted => "ABORTED",
        Code::OutOfRange => "OUT_OF_RANGE",
        Code::Unimplemented => "UNIMPLEMENTED",
        Code::Internal => "INTERNAL",
        Code::Unavailable => "UNAVAILABLE",
        Code::DataLoss => "DATA_LOSS",
        Code::Unauthenticated => "UNAUTHENTICATED",
    }
}

impl GrpcPlanner {
    fn record(&self, method: &str, started: Instant, code: tonic::Code) {
        if telemetry::exporting() {
            // The `grpc` span of this call (a session's task carries it to the end).
            let span = tracing::Span::current();
            span.record("rpc.grpc.status_code", code as i32);
            if matches!(
                code,
                tonic::Code::Unknown
                    | tonic::Code::DeadlineExceeded
                    | tonic::Code::Unimplemented
                    | tonic::Code::Internal
                    | tonic::Code::Unavailable
                    | tonic::Code::DataLoss
            ) {
                // The server-side error codes of gRPC's semantic conventions.
                span.record("otel.status_code", "error");
            }
        }
        let code = code_name(code);
        self.state
            .metrics
            .grpc_requests
            .with_label_values(&[method, code])
            .inc();
        self.state
            .metrics
            .grpc_duration
            .with_label_values(&[method])
            .observe(started.elapsed().as_secs_f64());
        tracing::info!(
            method,
            code,
            latency_us = started.elapsed().as_micros() as u64,
            "grpc request"
        );
    }

    fn finish<T>(
        &self,
        method: &str,
        started: Instant,
        result: Result<T, Status>,
    ) -> Result<T, Status> {
        let code = result
            .as_ref()
            .map_or_else(|s| s.code(), |_| tonic::Code::Ok);
        self.record(method, started, code);
        result
    }

    async fn plan_inner(
        &self,
        request: Request<pb::PlanRequest>,
    ) -> Result<pb::PlanResponse, Status> {
        let deadline = client_deadline(request.metadata());
        let wire = convert::plan_request(request.get_ref())
            .map_err(|v| to_status(&ServiceError::InvalidArgument(vec![v])))?;
        if let Some(kind) = models::kind_of(wire.config.as_ref()) {
            let req = models::plan_request(kind, &wire).map_err(|e| to_status(&e.into()))?;
            return self
                .state
                .plan_model(Transport::Grpc, req, deadline, |reply| {
                    Ok(convert::plan_response(reply))
                })
                .await
                .map_err(|e| to_status(&e));
        }
        let req = PlanRequest::try_from(wire).map_err(|e| to_status(&e.into()))?;
        let mode = req.config.error_bound;
        self.state
            .plan(Transport::Grpc, req, deadline, move |_, step| {
                Ok(convert::plan_response(&render::plan(step, mode)))
            })
            .await
            .map_err(|e| to_status(&e))
    }

    async fn propagate_inner(
        &self,
        request: Request<pb::PropagateRequest>,
    ) -> Result<pb::PropagateResponse, Status> {
        let req: PropagateRequest = checked(convert::propagate_request(request.get_ref()))?;
        let model = req.core.model;
        self.unary(request.metadata(), move |service, _| {
            let out = service.propagate(&req)?;
            Ok(convert::propagate_response(&render::propagation(
                &out, model,
            )))
        })
        .await
    }

    /// Admits one unary call and runs its work on a compute slot within the client's
    /// deadline (`grpc-timeout`) and the server's budget.
    async fn unary<T: Send + 'static>(
        &self,
        metadata: &tonic::metadata::MetadataMap,
        work: impl FnOnce(PlannerService, &mut Slot) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, Status> {
        self.state
            .compute(Transport::Grpc, client_deadline(metadata), work)
            .await
            .map_err(|e| to_status(&e))
    }

    async fn verify_inner(
        &self,
        request: Request<pb::VerifyRequest>,
    ) -> Result<pb::VerifyResponse, Status> {
        let req: AnyVerifyRequest = checked(convert::verify_request(request.get_ref()))?;
        self.unary(request.metadata(), move |service, _| {
            Ok(convert::verify_response(&service.verify_any(&req)?))
        })
        .await
    }

    /// Starts the session; its final code is recorded when the stream ends.
    fn session_inner(
        &self,
        request: Request<pb::SessionRequest>,
        started: Instant,
    ) -> Result<SessionStream, Status> {
        let deadline = client_deadline(request.metadata());
        let wire = convert::session_request(request.get_ref())
            .map_err(|v| to_status(&ServiceError::InvalidArgument(vec![v])))?;
        let req = AnySessionRequest::from_json(wire).map_err(|e| to_status(&e.into()))?;
        let admission = self
            .state
            .admit(Transport::Grpc, deadline)
            .map_err(|e| to_status(&e))?;
        let sink = SessionEvents {
            planner: self.clone(),
            started,
            mode: req.error_bound(),
            include_plans: req.include_plans(),
        };
        Ok(Box::pin(self.state.session_stream(
            Transport::Grpc,
            req,
            admission,
            sink,
        )))
    }
}

/// `RunSession`'s messages: a step each, then the summary or the status that ended it.
struct SessionEvents {
    planner: GrpcPlanner,
    started: Instant,
    mode: ErrorBoundMode,
    include_plans: bool,
}

impl SessionSink for SessionEvents {
    type Item = Result<pb::SessionEvent, Status>;

    fn step(&self, step: &StepItem) -> Result<Self::Item, ServiceError> {
        let msg = convert::session_step(&step.json(self.mode, self.include_plans));
        Ok(Ok(pb::SessionEvent {
            event: Some(pb::session_event::Event::Step(msg)),
        }))
    }

    fn end(&self, end: SessionEnd<'_>) -> Option<Self::Item> {
        let (code, last) = match end {
            SessionEnd::Completed(outcome) => (
                tonic::Code::Ok,
                Some(Ok(pb::SessionEvent {
                    event: Some(pb::session_event::Event::Summary(pb::SessionSummary {
                        final_state: Some(convert::zonotope_out(&render::zonotope(
                            &outcome.final_state,
                        ))),
                        metrics: Some(convert::metrics(&render::metrics(&outcome.metrics))),
                        passive_safety: outcome
                            .metrics
                            .passive_safety
                            .as_ref()
                            .map(|p| convert::passive_echo_out(&render::passive_safety(p))),
                    })),
                })),
            ),
            // Stopped early: the client went away.
            SessionEnd::ReaderGone => (tonic::Code::Cancelled, None),
            SessionEnd::Failed(e) => {
                let status = to_status(e);
                (status.code(), Some(Err(status)))
            }
        };
        self.planner.record("RunSession", self.started, code);
        last
    }
}

/// The domain request from the converted wire message: a field the conversion or the
/// validation rejects is INVALID_ARGUMENT naming it.
fn checked<W, R>(wire: Result<W, FieldViolation>) -> Result<R, Status>
where
    R: TryFrom<W, Error = InvalidRequest>,
{
    let wire = wire.map_err(|v| to_status(&ServiceError::InvalidArgument(vec![v])))?;
    R::try_from(wire).map_err(|e| to_status(&e.into()))
}

type SessionStream = Pin<Box<dyn Stream<Item = Result<pb::SessionEvent, Status>> + Send>>;

#[tonic::async_trait]
impl Planner for GrpcPlanner {
    async fn plan(
        &self,
        request: Request<pb::PlanRequest>,
    ) -> Result<Response<pb::PlanResponse>, Status> {
        let started = Instant::now();
        let result = self.plan_inner(request).await.map(Response::new);
        self.finish("Plan", started, result)
    }

    type RunSessionStream = SessionStream;

    async fn run_session(
        &self,
        request: Request<pb::SessionRequest>,
    ) -> Result<Response<Self::RunSessionStream>, Status> {
        let started = Instant::now();
        match self.session_inner(request, started) {
            Ok(stream) => Ok(Response::new(stream)),
            Err(status) => self.finish("RunSession", started, Err(status)),
        }
    }

    async fn list_scenarios(
        &self,
        _request: Request<pb::ListScenariosRequest>,
    ) -> Result<Response<pb::ListScenariosResponse>, Status> {
        let started = Instant::now();
        let scenarios = crate::service::scenarios::all()
            .iter()
            .map(|s| convert::scenario(&s.name, &s.spec))
            .collect();
        self.finish(
            "ListScenarios",
            started,
            Ok(Response::new(pb::ListScenariosResponse { scenarios })),
        )
    }

    async fn propagate(
        &self,
        request: Request<pb::PropagateRequest>,
    ) -> Result<Response<pb::PropagateResponse>, Status> {
        let started = Instant::now();
        let result = self.propagate_inner(request).await.map(Response::new);
        self.finish("Propagate", started, result)
    }

    async fn verify(
        &self,
        request: Request<pb::VerifyRequest>,
    ) -> Result<Response<pb::VerifyResponse>, Status> {
        let started = Instant::now();
        let result = self.verify_inner(request).await.map(Response::new);
        self.finish("Verify", started, result)
    }
}

/// The request ID of every call ([`telemetry::request_id`]: the caller's `x-request-id`
/// metadata when valid, else a fresh one): it replaces the caller's value for the handlers,
/// is a field of every log line the call causes (the `grpc` span's, which a session's task
/// inherits), and is echoed in the response metadata and in the trailers.
async fn request_id(
    mut req: axum::extract::Request,
    next: axum::middleware::Next,
) -> axum::response::Response {
    let id = telemetry::request_id(req.headers());
    req.headers_mut()
        .insert(telemetry::REQUEST_ID_HEADER, id.clone());
    let request_id = id.to_str().unwrap_or_default().to_string();
    use tracing::field::Empty;
    // The `otel.*` and `rpc.*` fields are for a tracing backend, recorded only when traces
    // are exported, so the log lines stay as they were.
    macro_rules! call_span {
        ($target:expr) => {
            tracing::info_span!(
                target: $target,
                "grpc",
                %request_id,
                path = %req.uri().path(),
                otel.name = Empty,
                otel.kind = Empty,
                otel.status_code = Empty,
                rpc.system = Empty,
                rpc.grpc.status_code = Empty,
            )
        };
    }
    // Health checks come every few seconds from every kubelet: logged, never traced.
    let probe = req.uri().path().starts_with("/grpc.health.v1.Health/");
    let span = if probe {
        call_span!(telemetry::UNTRACED_TARGET)
    } else {
        call_span!("zonoplan::grpc")
    };
    if !probe && telemetry::exporting() {
        // A child of the caller's span (W3C `traceparent` metadata), before it is entered.
        telemetry::adopt_remote_parent(&span, req.headers());
        // `zonoplan.v1.Planner/Plan`, as gRPC's semantic conventions name a call.
        span.record("otel.name", req.uri().path().trim_start_matches('/'));
        span.record("otel.kind", "server");
        span.record("rpc.system", "grpc");
    }
    let res = next.run(req).instrument(span).await;
    let (mut parts, body) = res.into_parts();
    parts
        .headers
        .insert(telemetry::REQUEST_ID_HEADER, id.clone());
    // A trailers-only reply (an error before any message) has its status in the headers,
    // which now carry the ID; any other has a trailers frame, which gets it too.
    let body = body.map_frame(move |frame| match frame.into_trailers() {
        Ok(mut trailers) => {
            trailers.insert(telemetry::REQUEST_ID_HEADER, id.clone());
            http_body::Frame::trailers(trailers)
        }
        Err(frame) => frame,
    });
    axum::response::Response::from_parts(parts, axum::body::Body::new(body))
}

/// Serves gRPC on a bound listener until `shutdown` resolves; health turns NOT_SERVING as
/// soon as the state's shutdown begins (before the listener closes).
///
/// # Errors
/// If reflection cannot be built or the listener fails.
pub async fn serve(
    state: AppState,
    listener: TcpListener,
    conn: ConnLimits,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let (reporter, health) = tonic_health::server::health_reporter();
    reporter.set_serving::<PlannerServer<GrpcPlanner>>().await;
    {
        let reporter = reporter.clone();
        let signal = state.shutdown_signal();
        tokio::spawn(async move {
            signal.await;
            reporter
                .set_not_serving::<PlannerServer<GrpcPlanner>>()
                .await;
            reporter
                .set_service_status("", tonic_health::ServingStatus::NotServing)
                .await;
        });
    }
    let reflection_v1 = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        .build_v1()?;
    let reflection_v1alpha = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        .build_v1alpha()?;
    let metrics = state.metrics.clone();
    let planner = PlannerServer::new(GrpcPlanner { state })
        .max_decoding_message_size(limits::MAX_BODY_BYTES)
        .max_encoding_message_size(MAX_REPLY_BYTES);
    let routes = tonic::service::Routes::new(health)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .add_service(planner)
        .prepare()
        .into_axum_router()
        .layer(axum::middleware::from_fn(request_id));
    crate::net::serve("grpc", listener, routes, conn, metrics, true, shutdown).await?;
    Ok(())
}
