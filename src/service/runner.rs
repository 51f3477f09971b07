//! Running solver work off the async runtime, within bounds: an admission limit that sheds
//! excess requests at once (never an unbounded queue), a compute pool sized to the cores,
//! and a per-request deadline.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tracing::Instrument;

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
    /// the default budget, never lengthens it. Shutdown does not refuse work: readiness says
    /// no during the drain pause while requests are served as usual, and once the listeners
    /// close, no new connection or HTTP/2 stream reaches admission.
    ///
    /// # Errors
    /// `Overloaded` at the limit.
    pub fn admit(&self, client_deadline: Option<Duration>) -> Result<Admission, ServiceError> {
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
    /// The work holds the slot through [`Slot`], and can hand it back while it waits on
    /// something other than the CPU (a stream reader), so a stalled client never holds a core.
    ///
    /// # Errors
    /// `DeadlineExceeded` if no slot frees up in time; `Internal` if the work panicked.
    pub async fn compute<T: Send + 'static>(
        &self,
        admission: &Admission,
        work: impl FnOnce(&mut Slot) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, ServiceError> {
        let mut slot = Slot {
            permit: None,
            compute: self.compute.clone(),
            deadline: admission.deadline,
            budget: admission.budget,
        };
        // Waiting for a compute slot, for traces only (a disabled span otherwise).
        let queue = crate::telemetry::traced_span(|| {
            tracing::info_span!(
                target: crate::telemetry::TRACE_TARGET,
                "queue",
                outcome = tracing::field::Empty
            )
        });
        let permit = acquire(&slot.compute, slot.deadline, slot.budget)
            .instrument(queue.clone())
            .await;
        queue.record(
            "outcome",
            match &permit {
                Ok(_) => "slot",
                Err(ServiceError::DeadlineExceeded { .. }) => "deadline_exceeded",
                Err(_) => "shutting_down",
            },
        );
        drop(queue);
        slot.permit = Some(permit?);
        let handle = tokio::task::spawn_blocking(move || work(&mut slot));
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

async fn acquire(
    compute: &Arc<Semaphore>,
    deadline: Instant,
    budget: Duration,
) -> Result<OwnedSemaphorePermit, ServiceError> {
    tokio::time::timeout_at(deadline.into(), compute.clone().acquire_owned())
        .await
        .map_err(|_| ServiceError::DeadlineExceeded {
            budget_ms: budget.as_millis() as u64,
        })?
        .map_err(|_| ServiceError::ShuttingDown)
}

/// A compute slot held by work running on the blocking pool.
#[derive(Debug)]
pub struct Slot {
    permit: Option<OwnedSemaphorePermit>,
    compute: Arc<Semaphore>,
    deadline: Instant,
    budget: Duration,
}

impl Slot {
    /// The request's deadline.
    pub fn deadline(&self) -> Instant {
        self.deadline
    }

    /// The request's budget in milliseconds, for its `DeadlineExceeded` error.
    pub fn budget_ms(&self) -> u64 {
        self.budget.as_millis() as u64
    }

    /// Lets queued work have the slot: when every slot is taken (someone may be waiting),
    /// gives it back and queues for one again behind them (the semaphore is FIFO), so a
    /// long session shares the cores with short requests step by step.
    ///
    /// # Errors
    /// `DeadlineExceeded` if no slot frees up before the deadline.
    pub fn share(&mut self) -> Result<(), ServiceError> {
        if self.compute.available_permits() > 0 {
            return Ok(());
        }
        self.without_slot(std::future::ready(()))
    }

    /// Runs `wait` (async, e.g. a send into a full stream) without the compute slot, then
    /// takes a slot again before the deadline. The wall time spent waiting counts against
    /// the budget like any other.
    ///
    /// # Errors
    /// `DeadlineExceeded` if no slot frees up before the deadline.
    pub fn without_slot<R>(
        &mut self,
        wait: impl std::future::Future<Output = R>,
    ) -> Result<R, ServiceError> {
        self.permit = None;
        let handle = tokio::runtime::Handle::current();
        let out = handle.block_on(wait);
        self.permit = Some(handle.block_on(acquire(&self.compute, self.deadline, self.budget))?);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_slot() -> Runner {
        Runner::new(RunnerLimits {
            max_in_flight: 4,
            compute_threads: 1,
            budget: Duration::from_secs(10),
        })
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn work_that_waits_without_its_slot_lets_other_work_run() {
        let runner = one_slot();
        let (a, b) = (runner.admit(None).unwrap(), runner.admit(None).unwrap());
        let (started_tx, started_rx) = tokio::sync::oneshot::channel();
        let (release_tx, release_rx) = tokio::sync::oneshot::channel::<()>();
        let waiting = {
            let runner = runner.clone();
            tokio::spawn(async move {
                runner
                    .compute(&a, move |slot| {
                        let _ = started_tx.send(());
                        // Blocks until the other work has run on the only slot.
                        slot.without_slot(release_rx)?.ok();
                        Ok(())
                    })
                    .await
            })
        };
        started_rx.await.unwrap();
        let other = runner.compute(&b, |_| Ok(7)).await.unwrap();
        assert_eq!(other, 7);
        release_tx.send(()).unwrap();
        waiting.await.unwrap().unwrap();
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn taking_the_slot_back_is_bounded_by_the_deadline() {
        let runner = Runner::new(RunnerLimits {
            budget: Duration::from_millis(100),
            ..one_slot().limits()
        });
        let (a, b) = (runner.admit(None).unwrap(), runner.admit(None).unwrap());
        let (started_tx, started_rx) = tokio::sync::oneshot::channel();
        let first = {
            let runner = runner.clone();
            tokio::spawn(async move {
                runner
                    .compute(&a, move |slot| {
                        let _ = started_tx.send(());
                        // Gives the slot away long enough for the other work to take it.
                        slot.without_slot(tokio::time::sleep(Duration::from_millis(30)))
                    })
                    .await
            })
        };
        started_rx.await.unwrap();
        // Queued behind the first, it gets the slot when the first gives it back, and
        // holds it past the first's deadline.
        let holder = runner.compute(&b, |_| {
            std::thread::sleep(Duration::from_millis(300));
            Ok(())
        });
        let (out, held) = tokio::join!(first, holder);
        held.unwrap();
        let out = out.unwrap();
        assert!(
            matches!(out, Err(ServiceError::DeadlineExceeded { .. })),
            "{out:?}"
        );
    }
}
