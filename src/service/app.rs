//! The application state both transports share, and the one admit-compute-observe path
//! every request takes: admission (or shedding), a compute slot within the budget and its
//! deadline, the metrics. REST and gRPC handlers only convert wire to domain and back
//! around it; whatever they render (JSON, protobuf, SVG) is rendered on the slot too.

use std::future::Future;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::watch;
use tracing::field;

use super::any_plan::ModelPlanReply;
use super::gate::StepGate;
use super::runner::{Admission, Runner, RunnerLimits, Slot};
use super::stream::{self, SessionSink, StreamLimits};
use super::{
    AnySessionRequest, ModelPlanRequest, PlanRequest, PlannerService, ServiceError, StepItem,
};
use crate::api::json::PlanResponseJson;
use crate::api::render;
use crate::core::budget;
use crate::core::planner::PlanStep;
use crate::core::session::{Certificate, SessionOutcome};
use crate::net::ConnLimits;
use crate::telemetry::{Metrics, TRACE_TARGET};

/// What a transport does with a session's steps, on the compute slot.
pub trait SessionConsumer: Send + 'static {
    type Output: Send + 'static;
    /// One step as it is made; `Break` stops the run (a reader gone, a size limit).
    ///
    /// # Errors
    /// Ends the run with this error.
    fn step(&mut self, step: StepItem, slot: &mut Slot) -> Result<ControlFlow<()>, ServiceError>;
    /// The run is over (completed or stopped early: see `outcome.completed`).
    ///
    /// # Errors
    /// The request fails with this error.
    fn finish(
        self,
        req: &AnySessionRequest,
        outcome: SessionOutcome,
        slot: &mut Slot,
    ) -> Result<Self::Output, ServiceError>;
}

/// Which transport a request came by: a metric label from a fixed set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    Http,
    Grpc,
}

impl Transport {
    pub fn label(self) -> &'static str {
        match self {
            Self::Http => "http",
            Self::Grpc => "grpc",
        }
    }
}

/// What every handler of either transport needs.
#[derive(Clone)]
pub struct AppState {
    pub service: PlannerService,
    pub runner: Runner,
    pub metrics: Metrics,
    streams: StreamLimits,
    conn: ConnLimits,
    shutdown: watch::Sender<bool>,
    /// A test's holds (none in service): on session steps, and on any work's start.
    step_gate: Option<Arc<StepGate>>,
    work_gate: Option<Arc<StepGate>>,
}

impl AppState {
    pub fn new(service: PlannerService, limits: RunnerLimits) -> Self {
        let (shutdown, _) = watch::channel(false);
        Self {
            service,
            runner: Runner::new(limits),
            metrics: Metrics::new(),
            streams: StreamLimits {
                write_timeout: ConnLimits::default().write_timeout,
                ..StreamLimits::default()
            },
            conn: ConnLimits::default(),
            shutdown,
            step_gate: None,
            work_gate: None,
        }
    }

    /// Session steps wait at `gate` while it is closed (tests that need work in flight).
    #[must_use]
    pub fn with_step_gate(mut self, gate: Arc<StepGate>) -> Self {
        self.step_gate = Some(gate);
        self
    }

    /// Every admitted computation waits at `gate` before it starts while the gate is
    /// closed, until its deadline (tests of budgets that must not bet on the work's length).
    #[must_use]
    pub fn with_work_gate(mut self, gate: Arc<StepGate>) -> Self {
        self.work_gate = Some(gate);
        self
    }

    /// The connection defences of both listeners; a session stream waits for a reader
    /// that takes no data at most their write timeout before it ends the stream.
    #[must_use]
    pub fn with_conn_limits(mut self, conn: ConnLimits) -> Self {
        self.conn = conn;
        self.streams.write_timeout = conn.write_timeout;
        self
    }

    pub fn conn_limits(&self) -> ConnLimits {
        self.conn
    }

    pub fn stream_limits(&self) -> StreamLimits {
        self.streams
    }

    /// Admission for one request of `transport`, counted when shed.
    ///
    /// # Errors
    /// `Overloaded`.
    pub fn admit(
        &self,
        transport: Transport,
        client_deadline: Option<Duration>,
    ) -> Result<Admission, ServiceError> {
        let admitted = self.runner.admit(client_deadline);
        // An event on the request's span, when that is exported.
        let traced = crate::telemetry::sampled(&tracing::Span::current());
        match &admitted {
            Ok(admission) if traced => tracing::info!(
                target: TRACE_TARGET,
                outcome = "admitted",
                in_flight = self.runner.in_flight() as i64,
                budget_ms = admission.budget.as_millis() as i64,
                "admission"
            ),
            Ok(_) => {}
            Err(ServiceError::Overloaded { limit }) => {
                self.metrics
                    .shed
                    .with_label_values(&[transport.label()])
                    .inc();
                if !traced {
                    return admitted;
                }
                tracing::info!(
                    target: TRACE_TARGET,
                    outcome = "shed",
                    limit = *limit as i64,
                    "admission"
                );
            }
            Err(_) => {}
        }
        admitted
    }

    /// Runs `work` for an admitted request on a compute slot, under the request's deadline
    /// ([`budget`]): the numerics stop at it, and what remains is `DeadlineExceeded`.
    ///
    /// # Errors
    /// `DeadlineExceeded`, `ShuttingDown`, `Internal`, or the work's own error.
    pub async fn run<T: Send + 'static>(
        &self,
        admission: &Admission,
        work: impl FnOnce(PlannerService, &mut Slot) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ServiceError> {
        self.run_as("compute", admission, work).await
    }

    /// [`Self::run`], its span on the slot named `name` for a tracing backend.
    async fn run_as<T: Send + 'static>(
        &self,
        name: &'static str,
        admission: &Admission,
        work: impl FnOnce(PlannerService, &mut Slot) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ServiceError> {
        let service = self.service;
        let gate = self.work_gate.clone();
        // The request's span (its request ID) goes along to the blocking pool, so the
        // computation's log lines carry it.
        let span = tracing::Span::current();
        self.runner
            .compute(admission, move |slot| {
                let _span = span.enter();
                // The work on its slot, for traces only (the work records what it did).
                let compute = crate::telemetry::traced_span(|| {
                    tracing::info_span!(
                        target: TRACE_TARGET,
                        "compute",
                        otel.name = name,
                        budget_ms = slot.budget_ms() as i64,
                        error_bound = field::Empty,
                        rule = field::Empty,
                        qp_outcome = field::Empty,
                        qp_solves = field::Empty,
                        qp_iterations = field::Empty,
                        steps = field::Empty,
                        uncertified_steps = field::Empty,
                        completed = field::Empty,
                        error = field::Empty,
                        otel.status_code = field::Empty,
                    )
                });
                let _compute = compute.enter();
                let (deadline, budget_ms) = (slot.deadline(), slot.budget_ms());
                if let Some(gate) = gate {
                    gate.pass(|| Instant::now() >= deadline);
                }
                let out = budget::with_deadline(deadline, || work(service, slot));
                let out = match out {
                    // Whatever failed once the deadline had passed failed because of it; the
                    // error names this request's budget.
                    Err(ServiceError::Internal(_) | ServiceError::DeadlineExceeded { .. })
                        if budget::expired_at(deadline) =>
                    {
                        Err(ServiceError::DeadlineExceeded { budget_ms })
                    }
                    other => other,
                };
                if let Err(e) = &out {
                    compute.record("error", field::display(e));
                    compute.record("otel.status_code", "error");
                }
                out
            })
            .await
    }

    /// Admission, then [`Self::run`]: any bounded computation (propagate, verify, and what
    /// the transport renders from it).
    ///
    /// # Errors
    /// `Overloaded`, `ShuttingDown`, `DeadlineExceeded`, or the work's own error.
    pub async fn compute<T: Send + 'static>(
        &self,
        transport: Transport,
        client_deadline: Option<Duration>,
        work: impl FnOnce(PlannerService, &mut Slot) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ServiceError> {
        let admission = self.admit(transport, client_deadline)?;
        let out = self.run(&admission, work).await;
        self.count_deadline(transport, &out);
        out
    }

    /// Counts a request that ran out of its budget or deadline.
    fn count_deadline<T>(&self, transport: Transport, out: &Result<T, ServiceError>) {
        if let Err(ServiceError::DeadlineExceeded { .. }) = out {
            self.metrics
                .deadline_exceeded
                .with_label_values(&[transport.label()])
                .inc();
        }
    }

    /// One plan step, then `finish` (the transport's rendering of it), both on the slot,
    /// with the plan metrics.
    ///
    /// # Errors
    /// `Overloaded`, `ShuttingDown`, `DeadlineExceeded`, `Internal`, or `finish`'s error.
    pub async fn plan<T: Send + 'static>(
        &self,
        transport: Transport,
        req: PlanRequest,
        client_deadline: Option<Duration>,
        finish: impl FnOnce(&PlanRequest, &PlanStep) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ServiceError> {
        let metrics = self.metrics.clone();
        let admission = self.admit(transport, client_deadline)?;
        let out = self
            .run_as("plan", &admission, move |service, slot| {
                let step = service.plan_until(&req, slot.deadline(), slot.budget_ms())?;
                metrics.plan_compute.observe(step.timing.total_us * 1e-6);
                metrics.observe_qp(step.total_iterations, render::status(step.qp.outcome));
                metrics.observe_qp_counts(&step.qp_counts);
                trace_plan(req.config.error_bound.as_str(), &step);
                // Rendering is work on the slot too (JSON, protobuf or SVG).
                let _reply = crate::telemetry::traced_span(
                    || tracing::info_span!(target: TRACE_TARGET, "reply"),
                )
                .entered();
                finish(&req, &step)
            })
            .await;
        self.count_deadline(transport, &out);
        out
    }

    /// [`Self::plan`] for a `core::generic` model: the plan rendered, then `finish`, both on
    /// the slot, with the plan metrics.
    ///
    /// # Errors
    /// `Overloaded`, `ShuttingDown`, `DeadlineExceeded`, `Internal`, or `finish`'s error.
    pub async fn plan_model<T: Send + 'static>(
        &self,
        transport: Transport,
        req: ModelPlanRequest,
        client_deadline: Option<Duration>,
        finish: impl FnOnce(&PlanResponseJson) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ServiceError> {
        self.plan_model_then(transport, req, client_deadline, false, move |reply| {
            finish(&reply.json)
        })
        .await
    }

    /// [`Self::plan_model`] answered with the plan's figure (thesis Figs. 6.7–6.8), drawn on
    /// the slot: a figure is work like the plan.
    ///
    /// # Errors
    /// As [`Self::plan_model`].
    pub async fn plan_model_figure(
        &self,
        transport: Transport,
        req: ModelPlanRequest,
        client_deadline: Option<Duration>,
    ) -> Result<String, ServiceError> {
        self.plan_model_then(transport, req, client_deadline, true, |reply| {
            reply
                .svg
                .ok_or_else(|| ServiceError::Internal("the plan figure was not drawn".into()))
        })
        .await
    }

    async fn plan_model_then<T: Send + 'static>(
        &self,
        transport: Transport,
        req: ModelPlanRequest,
        client_deadline: Option<Duration>,
        figure: bool,
        finish: impl FnOnce(ModelPlanReply) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ServiceError> {
        let metrics = self.metrics.clone();
        let admission = self.admit(transport, client_deadline)?;
        let out = self
            .run_as("plan", &admission, move |service, _| {
                let reply = service.plan_model(&req, figure)?;
                let json = &reply.json;
                metrics.plan_compute.observe(json.timing_us.total * 1e-6);
                metrics.observe_qp(json.solver.iterations, &json.status);
                metrics.observe_qp_counts(&reply.counts);
                finish(reply)
            })
            .await;
        self.count_deadline(transport, &out);
        out
    }

    /// A whole session on the slot: every step to `consumer` as it is made (counted in the
    /// metrics), then its `finish` with the outcome. Between steps the slot is shared with
    /// queued requests ([`Slot::share`]). The run stops within one step when
    /// `cancelled` says so, at the deadline, or when the consumer breaks or fails.
    ///
    /// # Errors
    /// `DeadlineExceeded`, `Internal`, or the consumer's error.
    pub async fn session<C: SessionConsumer>(
        &self,
        transport: Transport,
        req: AnySessionRequest,
        admission: &Admission,
        cancelled: impl Fn() -> bool + Send + 'static,
        mut consumer: C,
    ) -> Result<C::Output, ServiceError> {
        let metrics = self.metrics.clone();
        let gate = self.step_gate.clone();
        let out = self
            .run_as("session", admission, move |service, slot| {
                let (deadline, budget_ms) = (slot.deadline(), slot.budget_ms());
                let mut failed = None;
                // The run's totals, attributes of its one span (not a span per step).
                let (mut steps, mut qp_solves, mut uncertified) = (0i64, 0i64, 0i64);
                let outcome =
                    service.run_session_until(&req, deadline, budget_ms, &cancelled, |step| {
                        if let Some(gate) = &gate {
                            gate.pass(|| cancelled() || Instant::now() >= deadline);
                        }
                        steps += 1;
                        qp_solves += i64::from(step.qp_solves());
                        uncertified += i64::from(step.certificate() == Certificate::None);
                        metrics.observe_qp(step.qp_iterations(), render::status(step.outcome()));
                        metrics.observe_qp_counts(step.qp_counts());
                        metrics
                            .session_steps
                            .with_label_values(&[transport.label()])
                            .inc();
                        if step.certificate() == Certificate::None {
                            metrics
                                .uncertified_steps
                                .with_label_values(&[transport.label()])
                                .inc();
                            tracing::warn!(
                                k = step.k(),
                                time = step.time(),
                                "uncertified step: no plan, certified plan tail or certified stop; u* applied"
                            );
                        }
                        let stepped = consumer.step(step, slot);
                        match stepped.and_then(|flow| slot.share().map(|()| flow)) {
                            Ok(flow) => flow,
                            Err(e) => {
                                failed = Some(e);
                                ControlFlow::Break(())
                            }
                        }
                    });
                let span = tracing::Span::current();
                span.record("error_bound", req.error_bound().as_str());
                span.record("steps", steps);
                span.record("qp_solves", qp_solves);
                span.record("uncertified_steps", uncertified);
                let outcome = outcome?;
                span.record("completed", outcome.completed);
                match failed {
                    Some(e) => Err(e),
                    None => consumer.finish(&req, outcome, slot),
                }
            })
            .await;
        self.count_deadline(transport, &out);
        out
    }

    /// A session streamed to a reader, one item per step from `sink`, then its last item
    /// (the summary or the error that ended the run). Backpressure never holds a compute
    /// slot: a full stream waits without it, at most the write timeout, after which the
    /// stream ends with `StreamStalled` (counted). A reader that leaves stops the run.
    pub fn session_stream<S: SessionSink>(
        &self,
        transport: Transport,
        req: AnySessionRequest,
        admission: Admission,
        sink: S,
    ) -> stream::SessionStream<S::Item> {
        stream::spawn(self.clone(), transport, req, admission, sink)
    }

    /// The metrics in the Prometheus text format, the in-flight gauge read at this moment.
    pub fn metrics_text(&self) -> String {
        self.metrics.in_flight.set(self.runner.in_flight() as i64);
        self.metrics.encode()
    }

    pub fn is_ready(&self) -> bool {
        !self.runner.is_shutting_down()
    }

    /// Flips readiness and tells both servers to drain.
    pub fn begin_shutdown(&self) {
        self.runner.begin_shutdown();
        self.shutdown.send_replace(true);
    }

    /// Resolves once shutdown has begun.
    pub fn shutdown_signal(&self) -> impl Future<Output = ()> + Send + 'static {
        let mut rx = self.shutdown.subscribe();
        async move {
            let _ = rx.wait_for(|down| *down).await;
        }
    }
}

/// What one plan step did, on the current (`compute`) span and as its events: Algorithm 1's
/// error estimation and the QP solves, with their times. The core times them; a span of
/// their own would need the core to know about tracing. Counts go as i64: the OpenTelemetry
/// layer turns unsigned values into strings.
fn trace_plan(error_bound: &'static str, step: &PlanStep) {
    let span = tracing::Span::current();
    if !crate::telemetry::sampled(&span) {
        return;
    }
    span.record("error_bound", error_bound);
    span.record("rule", step.rule.as_str());
    span.record("qp_outcome", render::status(step.qp.outcome));
    span.record("qp_solves", i64::from(step.qp_solves));
    span.record("qp_iterations", i64::from(step.total_iterations));
    tracing::info!(
        target: TRACE_TARGET,
        duration_us = step.timing.error_estimation_us,
        "error_estimation"
    );
    let counts = &step.qp_counts;
    tracing::info!(
        target: TRACE_TARGET,
        duration_us = step.timing.solve_us,
        solves = i64::from(step.qp_solves),
        iterations = i64::from(step.total_iterations),
        clarabel = counts.clarabel as i64,
        active_set = counts.active_set as i64,
        riccati = counts.riccati as i64,
        fallbacks = counts.fallbacks as i64,
        outcome = render::status(step.qp.outcome),
        "qp_solves"
    );
}
