//! Running solver work off the async runtime, within bounds: an admission limit that sheds
//! excess requests at once (never an unbounded queue), a compute pool sized to the cores,
//! and a per-request deadline.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use super::error::ServiceError;

/// Bounds on concurrent work.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunnerLimits {
    /// Requests admitted at once (computing or waiting for a core); more are shed.
    pub max_in_flight: usize,
    /// Solver work running at once (default: the number of cores).
    pub compute_threads: usize,
    /// Default compute budget per request when the client sets no deadline.
    pub budget: Duration,
}

impl Default for RunnerLimits {
    fn default() -> Self {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        Self {
            max_in_flight: 64,
            compute_threads: cores,
            budget: Duration::from_secs(30),
        }
    }
}

/// Admission control and the compute pool, shared by both transports.
#[derive(Debug, Clone)]
pub struct Runner {
    limits: RunnerLimits,
    admission: Arc<Semaphore>,
    compute: Arc<Semaphore>,
    shutting_down: Arc<AtomicBool>,
}

/// Held for the life of an admitted request (a stream holds it until it ends).
#[derive(Debug)]
pub struct Admission {
    _permit: OwnedSemaphorePermit,
    pub deadline: Instant,
    pub budget: Duration,
}

/// Set when the client is gone, so a running session stops within one step.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// A guard that cancels when dropped (e.g. with the handler future of a client that
    /// disconnected), unless disarmed.
    pub fn guard(&self) -> CancelOnDrop {
        CancelOnDrop(Some(self.clone()))
    }
}

#[derive(Debug)]
pub struct CancelOnDrop(Option<Cancel>);

impl CancelOnDrop {
    pub fn disarm(mut self) {
        self.0 = None;
    }
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if let Some(c) = self.0.take() {
            c.cancel();
        }
    }
}

impl Runner {
    pub fn new(limits: RunnerLimits) -> Self {
        Self {
            limits,
            admission: Arc::new(Semaphore::new(limits.max_in_flight.max(1))),
            compute: Arc::new(Semaphore::new(limits.compute_threads.max(1))),
            shutting_down: Arc::new(AtomicBool::new(false)),
        }
    }

    pub fn limits(&self) -> RunnerLimits {
        self.limits
    }

    pub fn in_flight(&self) -> usize {
        self.limits.max_in_flight.max(1) - self.admission.available_permits()
    }

    pub fn begin_shutdown(&self) {
        self.shutting_down.store(true, Ordering::SeqCst);
    }

    pub fn is_shutting_down(&self) -> bool {
        self.shutting_down.load(Ordering::SeqCst)
    }

    /// Admits a request or sheds it at once. `client_deadline` (a gRPC timeout) shortens
    /// the default budget, never lengthens it.
    ///
    /// # Errors
    /// `Overloaded` at the limit, `ShuttingDown` after shutdown began.
    pub fn admit(&self, client_deadline: Option<Duration>) -> Result<Admission, ServiceError> {
        if self.is_shutting_down() {
            return Err(ServiceError::ShuttingDown);
        }
        let permit =
            self.admission
                .clone()
                .try_acquire_owned()
                .map_err(|_| ServiceError::Overloaded {
                    limit: self.limits.max_in_flight,
                })?;
        let budget = client_deadline.map_or(self.limits.budget, |d| d.min(self.limits.budget));
        Ok(Admission {
            _permit: permit,
            deadline: Instant::now() + budget,
            budget,
        })
    }

    /// Runs `work` on the blocking pool once a compute slot is free, before the deadline.
    ///
    /// # Errors
    /// `DeadlineExceeded` if no slot frees up in time; `Internal` if the work panicked.
    pub async fn compute<T: Send + 'static>(
        &self,
        admission: &Admission,
        work: impl FnOnce() -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ServiceError> {
        let expired = ServiceError::DeadlineExceeded {
            budget_ms: admission.budget.as_millis() as u64,
        };
        let slot = tokio::time::timeout_at(
            admission.deadline.into(),
            self.compute.clone().acquire_owned(),
        )
        .await
        .map_err(|_| expired.clone())?
        .map_err(|_| ServiceError::ShuttingDown)?;
        let handle = tokio::task::spawn_blocking(move || {
            let _slot = slot;
            work()
        });
        match handle.await {
            Ok(result) => result,
            Err(e) if e.is_panic() => {
                tracing::error!("solver work panicked");
                Err(ServiceError::Internal("the computation failed".into()))
            }
            Err(_) => Err(ServiceError::ShuttingDown),
        }
    }
}
