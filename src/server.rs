//! The running service: shared state for both transports, the listeners, and graceful
//! shutdown (readiness flips first, in-flight requests finish, then exit).

use std::future::Future;
use std::net::SocketAddr;

use std::time::Duration;

use tokio::net::TcpListener;
use tokio::sync::watch;

use crate::core::planner::PlanStep;
use crate::service::request::PlanRequest;
use crate::service::runner::{Admission, Runner, RunnerLimits};
use crate::service::{PlannerService, ServiceError};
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

/// Where to listen.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    pub http: SocketAddr,
    pub grpc: SocketAddr,
    /// Pause between readiness flipping and the listeners closing, so load balancers see
    /// the 503 before connections are refused.
    pub drain_delay: Duration,
}

/// Runs both transports on bound listeners until shutdown has begun and in-flight work has
/// finished. Tests bind 127.0.0.1:0 and pass the listeners in.
///
/// # Errors
/// If a listener fails.
pub async fn run(
    state: AppState,
    http: TcpListener,
    grpc: TcpListener,
    drain_delay: Duration,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let http_addr = http.local_addr()?;
    let grpc_addr = grpc.local_addr()?;
    tracing::info!(%http_addr, %grpc_addr, "zonoplan serving");
    let drained = {
        let signal = state.shutdown_signal();
        async move {
            signal.await;
            tokio::time::sleep(drain_delay).await;
        }
    };
    let (tx, _) = tokio::sync::broadcast::channel::<()>(1);
    let mut rx_http = tx.subscribe();
    let mut rx_grpc = tx.subscribe();
    let http_task = tokio::spawn(crate::http::serve(state.clone(), http, async move {
        let _ = rx_http.recv().await;
    }));
    let grpc_task = tokio::spawn(crate::grpc::serve(state.clone(), grpc, async move {
        let _ = rx_grpc.recv().await;
    }));
    drained.await;
    let _ = tx.send(());
    http_task.await??;
    grpc_task.await??;
    tracing::info!("zonoplan stopped");
    Ok(())
}

/// Waits for SIGTERM or SIGINT, then begins the shutdown of `state`.
pub async fn shutdown_on_signal(state: AppState) {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutdown signal received: readiness off, draining");
    state.begin_shutdown();
}

/// Binds both addresses (port 0 picks a free port).
///
/// # Errors
/// If an address cannot be bound.
pub async fn bind(cfg: &ServeConfig) -> std::io::Result<(TcpListener, TcpListener)> {
    Ok((
        TcpListener::bind(cfg.http).await?,
        TcpListener::bind(cfg.grpc).await?,
    ))
}
