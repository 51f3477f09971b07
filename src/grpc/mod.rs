//! The gRPC transport (tonic): `zonoplan.v1.Planner`, `grpc.health.v1.Health` (NOT_SERVING
//! once shutdown begins) and server reflection (v1 and v1alpha, since common tools speak
//! only one of them). Handlers only convert, call the service, convert back.

pub mod convert;
mod status;

use std::future::Future;
use std::ops::ControlFlow;
use std::pin::Pin;
use std::time::{Duration, Instant};

use tokio::net::TcpListener;
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tokio_stream::Stream;
use tonic::transport::server::TcpIncoming;
use tonic::{Request, Response, Status};

use crate::api::render;
use crate::service::request::{PlanRequest, SessionRequest};
use crate::service::validate::limits;
use crate::service::AppState;
use crate::service::ServiceError;
use crate::service::{PropagateRequest, VerifyRequest};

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
        let req = PlanRequest::try_from(wire).map_err(|e| to_status(&e.into()))?;
        let mode = req.config.error_bound;
        let step = self
            .state
            .plan("grpc", req, deadline)
            .await
            .map_err(|e| to_status(&e))?;
        Ok(convert::plan_response(&render::plan(&step, mode)))
    }

    async fn propagate_inner(
        &self,
        request: Request<pb::PropagateRequest>,
    ) -> Result<pb::PropagateResponse, Status> {
        let deadline = client_deadline(request.metadata());
        let wire = convert::propagate_request(request.get_ref())
            .map_err(|v| to_status(&ServiceError::InvalidArgument(vec![v])))?;
        let req = PropagateRequest::try_from(wire).map_err(|e| to_status(&e.into()))?;
        let model = req.core.model;
        let out = self
            .state
            .compute("grpc", deadline, move |service| service.propagate(&req))
            .await
            .map_err(|e| to_status(&e))?;
        Ok(convert::propagate_response(&render::propagation(
            &out, model,
        )))
    }

    async fn verify_inner(
        &self,
        request: Request<pb::VerifyRequest>,
    ) -> Result<pb::VerifyResponse, Status> {
        let deadline = client_deadline(request.metadata());
        let wire = convert::verify_request(request.get_ref())
            .map_err(|v| to_status(&ServiceError::InvalidArgument(vec![v])))?;
        let req = VerifyRequest::try_from(wire).map_err(|e| to_status(&e.into()))?;
        let (step, report) = self
            .state
            .compute("grpc", deadline, move |service| service.verify(&req))
            .await
            .map_err(|e| to_status(&e))?;
        Ok(convert::verify_response(&render::verify(&step, &report)))
    }

    /// Starts the session; its final code is recorded when the stream ends.
    fn session_inner(
        &self,
        request: Request<pb::SessionRequest>,
        started: Instant,
    ) -> Result<SessionStream, Status> {
        let deadline = client_deadline(request.metadata());
        let wire = convert::session_request(request.get_ref());
        let req = SessionRequest::from_json(wire).map_err(|e| to_status(&e.into()))?;
        let state = self.state.clone();
        let admission = state.admit("grpc", deadline).map_err(|e| to_status(&e))?;
        let (tx, rx) = mpsc::channel::<Result<pb::SessionEvent, Status>>(16);
        let this = self.clone();
        tokio::spawn(async move {
            let (deadline, budget_ms) = (admission.deadline, admission.budget.as_millis() as u64);
            let service = state.service;
            let metrics = state.metrics.clone();
            let step_tx = tx.clone();
            let result = state
                .runner
                .compute(&admission, move || {
                    let mode = req.spec.config.error_bound;
                    service.run_session_until(
                        &req,
                        deadline,
                        budget_ms,
                        || step_tx.is_closed(),
                        |step| {
                            metrics.observe_qp(
                                step.plan.qp.iterations,
                                render::status(step.plan.qp.outcome),
                            );
                            metrics.session_steps.with_label_values(&["grpc"]).inc();
                            let msg = convert::session_step(&render::session_step(
                                &step,
                                mode,
                                req.include_plans,
                            ));
                            let event = pb::SessionEvent {
                                event: Some(pb::session_event::Event::Step(msg)),
                            };
                            // A closed channel means the client went away: stop here.
                            match step_tx.blocking_send(Ok(event)) {
                                Ok(()) => ControlFlow::Continue(()),
                                Err(_) => ControlFlow::Break(()),
                            }
                        },
                    )
                })
                .await;
            let last = match result {
                Ok(outcome) if outcome.completed => Some(Ok(pb::SessionEvent {
                    event: Some(pb::session_event::Event::Summary(pb::SessionSummary {
                        final_state: Some(convert::zonotope_out(&render::zonotope(
                            &outcome.final_state,
                        ))),
                        metrics: Some(convert::metrics(&render::metrics(&outcome.metrics))),
                    })),
                })),
                Ok(_) => None,
                Err(e) => Some(Err(to_status(&e))),
            };
            let code = match &last {
                Some(Err(status)) => status.code(),
                // Stopped early: the client went away.
                None => tonic::Code::Cancelled,
                Some(Ok(_)) => tonic::Code::Ok,
            };
            this.record("RunSession", started, code);
            if let Some(last) = last {
                let _ = tx.send(last).await;
            }
            drop(admission);
            state.metrics.in_flight.set(state.runner.in_flight() as i64);
        });
        Ok(Box::pin(ReceiverStream::new(rx)))
    }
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

/// Serves gRPC on a bound listener until `shutdown` resolves; health turns NOT_SERVING as
/// soon as the state's shutdown begins (before the listener closes).
///
/// # Errors
/// If reflection cannot be built or the listener fails.
pub async fn serve(
    state: AppState,
    listener: TcpListener,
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
    let planner = PlannerServer::new(GrpcPlanner { state })
        .max_decoding_message_size(limits::MAX_BODY_BYTES)
        .max_encoding_message_size(MAX_REPLY_BYTES);
    tonic::transport::Server::builder()
        .add_service(health)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .add_service(planner)
        // TCP_NODELAY: without it every unary reply waits ~40 ms for the peer's delayed ACK.
        .serve_with_incoming_shutdown(
            TcpIncoming::from(listener).with_nodelay(Some(true)),
            shutdown,
        )
        .await?;
    Ok(())
}
