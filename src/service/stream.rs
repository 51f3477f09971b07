//! Session streams (REST NDJSON, gRPC `RunSession`): one item per step, then a last item,
//! produced on a compute slot and taken by a reader at its own pace.
//!
//! A slow or stalled reader must not hold a core: when the stream is full the producer gives
//! its slot back and waits, at most the write timeout; a reader that has taken nothing for
//! that long gets the stream ended with `StreamStalled` (counted per transport). The last
//! item travels apart from the steps, so it is delivered after them even when the step
//! buffer is full at the end: the stream is never silently shortened.

use std::future::Future;
use std::ops::ControlFlow;
use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use futures_util::Stream;
use tokio::sync::{mpsc, oneshot};
use tracing::Instrument;

use std::sync::Arc;

use super::app::{AppState, SessionConsumer, Transport};
use super::runner::{Admission, Slot};
use super::{AnySessionRequest, ServiceError, StepItem};
use crate::core::session::SessionOutcome;

/// Bounds of a session stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamLimits {
    /// Steps buffered ahead of the reader.
    pub capacity: usize,
    /// Longest wait for the reader to take data before the stream is ended.
    pub write_timeout: Duration,
}

impl Default for StreamLimits {
    fn default() -> Self {
        Self {
            capacity: 16,
            write_timeout: Duration::from_secs(10),
        }
    }
}

/// How a session ended, for the stream's last item.
#[derive(Debug)]
pub enum SessionEnd<'a> {
    Completed(&'a SessionOutcome),
    /// The reader went away; nobody reads a last item.
    ReaderGone,
    Failed(&'a ServiceError),
}

/// A transport's encoding of a session stream.
pub trait SessionSink: Send + Sync + 'static {
    type Item: Send + 'static;
    /// One step as a stream item (runs on the compute slot).
    ///
    /// # Errors
    /// If the step cannot be encoded: the stream then ends with that error.
    fn step(&self, step: &StepItem) -> Result<Self::Item, ServiceError>;
    /// The last item: the summary or the error; `None` to end without one.
    fn end(&self, end: SessionEnd<'_>) -> Option<Self::Item>;
}

/// The reader's side: the steps, then the last item.
pub struct SessionStream<T> {
    steps: mpsc::Receiver<T>,
    last: Option<oneshot::Receiver<T>>,
}

impl<T> Stream for SessionStream<T> {
    type Item = T;

    fn poll_next(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<T>> {
        // The steps end once the producer is gone and they are drained.
        match self.steps.poll_recv(cx) {
            Poll::Ready(Some(item)) => return Poll::Ready(Some(item)),
            Poll::Pending => return Poll::Pending,
            Poll::Ready(None) => {}
        }
        let Some(last) = self.last.as_mut() else {
            return Poll::Ready(None);
        };
        match Pin::new(last).poll(cx) {
            Poll::Ready(item) => {
                self.last = None;
                Poll::Ready(item.ok())
            }
            Poll::Pending => Poll::Pending,
        }
    }
}

/// Sends one item, waiting for room without the compute slot. `Break` when the reader
/// went away.
///
/// # Errors
/// `StreamStalled` when the reader took nothing within the write timeout, or
/// `DeadlineExceeded` when the deadline came first.
fn send<T: Send>(
    tx: &mpsc::Sender<T>,
    item: T,
    slot: &mut Slot,
    write_timeout: Duration,
) -> Result<ControlFlow<()>, ServiceError> {
    let item = match tx.try_send(item) {
        Ok(()) => return Ok(ControlFlow::Continue(())),
        Err(mpsc::error::TrySendError::Closed(_)) => return Ok(ControlFlow::Break(())),
        Err(mpsc::error::TrySendError::Full(item)) => item,
    };
    let stall = Instant::now() + write_timeout;
    let until = stall.min(slot.deadline());
    match slot.without_slot(tokio::time::timeout_at(until.into(), tx.send(item)))? {
        Ok(Ok(())) => Ok(ControlFlow::Continue(())),
        Ok(Err(_)) => Ok(ControlFlow::Break(())),
        Err(_) if until < stall => Err(ServiceError::DeadlineExceeded {
            budget_ms: slot.budget_ms(),
        }),
        Err(_) => Err(ServiceError::StreamStalled {
            timeout_ms: write_timeout.as_millis() as u64,
        }),
    }
}

/// Steps into the stream.
struct Producer<S: SessionSink> {
    sink: Arc<S>,
    tx: mpsc::Sender<S::Item>,
    write_timeout: Duration,
}

impl<S: SessionSink> SessionConsumer for Producer<S> {
    type Output = SessionOutcome;

    fn step(&mut self, step: StepItem, slot: &mut Slot) -> Result<ControlFlow<()>, ServiceError> {
        let item = self.sink.step(&step)?;
        send(&self.tx, item, slot, self.write_timeout)
    }

    fn finish(
        self,
        _: &AnySessionRequest,
        outcome: SessionOutcome,
        _: &mut Slot,
    ) -> Result<SessionOutcome, ServiceError> {
        Ok(outcome)
    }
}

pub(super) fn spawn<S: SessionSink>(
    state: AppState,
    transport: Transport,
    req: AnySessionRequest,
    admission: Admission,
    sink: S,
) -> SessionStream<S::Item> {
    let limits = state.stream_limits();
    let (tx, rx) = mpsc::channel::<S::Item>(limits.capacity.max(1));
    let (last_tx, last_rx) = oneshot::channel();
    tokio::spawn(
        async move {
        let sink = Arc::new(sink);
        let gone = tx.clone();
        let producer = Producer {
            sink: sink.clone(),
            tx,
            write_timeout: limits.write_timeout,
        };
        let result = state
            .session(
                transport,
                req,
                &admission,
                move || gone.is_closed(),
                producer,
            )
            .await;
        drop(admission);
        let last = match &result {
            Ok(outcome) if outcome.completed => sink.end(SessionEnd::Completed(outcome)),
            Ok(_) => sink.end(SessionEnd::ReaderGone),
            Err(e) => {
                match e {
                    ServiceError::StreamStalled { timeout_ms } => {
                        state
                            .metrics
                            .stream_write_timeouts
                            .with_label_values(&[transport.label()])
                            .inc();
                        tracing::warn!(
                            transport = transport.label(),
                            timeout_ms,
                            "session stream ended: the reader took no data within the write timeout"
                        );
                    }
                    ServiceError::Internal(_) => {
                        tracing::error!(error = %e, transport = transport.label(), "session stream failed");
                    }
                    _ => {}
                }
                sink.end(SessionEnd::Failed(e))
            }
        };
        if let Some(item) = last {
            let _ = last_tx.send(item);
        }
    }
    // The request's span (its request ID) follows the session into its task.
    .instrument(tracing::Span::current()));
    SessionStream {
        steps: rx,
        last: Some(last_rx),
    }
}
