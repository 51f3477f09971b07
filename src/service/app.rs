//! The application state both transports share, and the one admit-compute-observe path
//! every request takes: admission (or shedding), a compute slot within the budget, the
//! metrics. REST and gRPC handlers only convert wire to domain and back around it.

use std::future::Future;
use std::time::Duration;

use tokio::sync::watch;

use super::runner::{Admission, Runner, RunnerLimits};
use super::{PlanRequest, PlannerService, ServiceError};
use crate::core::planner::PlanStep;
use crate::telemetry::Metrics;

/// What every handler of either transport needs.
#[derive(Clone)]
pub struct AppState {
    pub service: PlannerService,
    pub runner: Runner,
    pub metrics: Metrics,
    shutdown: watch::Sender<bool>,
}

impl AppState {
    pub fn new(service: PlannerService, limits: RunnerLimits) -> Self {
        let (shutdown, _) = watch::channel(false);
        Self {
            service,
            runner: Runner::new(limits),
            metrics: Metrics::new(),
            shutdown,
        }
    }

    /// Admission for one request of `transport`, counted when shed.
    ///
    /// # Errors
    /// `Overloaded` or `ShuttingDown`.
    pub fn admit(
        &self,
        transport: &str,
        client_deadline: Option<Duration>,
    ) -> Result<Admission, ServiceError> {
        let admitted = self.runner.admit(client_deadline);
        if let Err(ServiceError::Overloaded { .. }) = &admitted {
            self.metrics.shed.with_label_values(&[transport]).inc();
        }
        self.metrics.in_flight.set(self.runner.in_flight() as i64);
        admitted
    }

    /// One plan, for either transport: admission (or shedding), the compute pool within the
    /// deadline, and the plan metrics.
    ///
    /// # Errors
    /// `Overloaded`, `ShuttingDown`, `DeadlineExceeded`, `Internal`.
    pub async fn plan(
        &self,
        transport: &str,
        req: PlanRequest,
        client_deadline: Option<Duration>,
    ) -> Result<PlanStep, ServiceError> {
        let admission = self.admit(transport, client_deadline)?;
        let (service, deadline) = (self.service, admission.deadline);
        let budget_ms = admission.budget.as_millis() as u64;
        let step = self
            .runner
            .compute(&admission, move || {
                service.plan_until(&req, deadline, budget_ms)
            })
            .await;
        drop(admission);
        self.metrics.in_flight.set(self.runner.in_flight() as i64);
        let step = step?;
        self.metrics
            .plan_compute
            .observe(step.timing.total_us * 1e-6);
        self.metrics.observe_qp(
            step.total_iterations,
            crate::api::render::status(step.qp.outcome),
        );
        Ok(step)
    }

    /// Any other bounded computation (propagate, verify), for either transport: admission
    /// (or shedding) and the compute pool within the deadline.
    ///
    /// # Errors
    /// `Overloaded`, `ShuttingDown`, `DeadlineExceeded`, or the work's own error.
    pub async fn compute<T: Send + 'static>(
        &self,
        transport: &str,
        client_deadline: Option<Duration>,
        work: impl FnOnce(PlannerService) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ServiceError> {
        let admission = self.admit(transport, client_deadline)?;
        let service = self.service;
        let out = self.runner.compute(&admission, move || work(service)).await;
        drop(admission);
        self.metrics.in_flight.set(self.runner.in_flight() as i64);
        out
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
