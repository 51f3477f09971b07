//! Bodies of one request on a watched connection: the request body must arrive in whole
//! within the read timeout of its head (a body trickled a byte at a time is cut off, where a
//! per-frame timeout would wait forever), and the response body holds the request's place
//! in the connection's count until its last frame, not until hyper drops it.

use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::Duration;

use axum::body::Body;
use bytes::Bytes;
use http_body::{Body as HttpBody, Frame, SizeHint};

use std::sync::Arc;

use super::io::{Activity, RequestGuard};

/// The error a request body reports when its time is up; the REST layer answers 408.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BodyTimedOut {
    pub timeout: Duration,
}

impl std::fmt::Display for BodyTimedOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the request body did not arrive within {} ms of its head",
            self.timeout.as_millis()
        )
    }
}

impl std::error::Error for BodyTimedOut {}

/// Whether `error` or one of its sources is a [`BodyTimedOut`].
pub fn is_body_timeout(error: &(dyn std::error::Error + 'static)) -> bool {
    let mut next = Some(error);
    while let Some(e) = next {
        if e.is::<BodyTimedOut>() {
            return true;
        }
        next = e.source();
    }
    false
}

/// A request body with a deadline for the whole of it.
pub struct DeadlineBody {
    inner: Body,
    deadline: Pin<Box<tokio::time::Sleep>>,
    timeout: Duration,
}

impl DeadlineBody {
    pub fn new(inner: Body, timeout: Duration) -> Self {
        Self {
            inner,
            deadline: Box::pin(tokio::time::sleep(timeout)),
            timeout,
        }
    }
}

impl HttpBody for DeadlineBody {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, axum::Error>>> {
        if let Poll::Ready(frame) = Pin::new(&mut self.inner).poll_frame(cx) {
            return Poll::Ready(frame);
        }
        match self.deadline.as_mut().poll(cx) {
            Poll::Ready(()) => Poll::Ready(Some(Err(axum::Error::new(BodyTimedOut {
                timeout: self.timeout,
            })))),
            Poll::Pending => Poll::Pending,
        }
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}

use std::future::Future;

/// A response body that ends its request's [`RequestGuard`] with its last frame.
/// It also tells the connection's [`Activity`] while hyper holds a frame of it that it has
/// not sent yet (between handing one out and being polled for the next), so a peer that
/// stops reading is seen on HTTP/2 too, where flow control keeps the socket unblocked.
pub struct TrackedBody {
    inner: Body,
    guard: Option<RequestGuard>,
    activity: Arc<Activity>,
    waiting: bool,
}

impl TrackedBody {
    pub fn new(inner: Body, guard: RequestGuard) -> Self {
        let activity = guard.activity().clone();
        let guard = (!inner.is_end_stream()).then_some(guard);
        Self {
            inner,
            guard,
            activity,
            waiting: false,
        }
    }

    fn taken(&mut self) {
        if std::mem::take(&mut self.waiting) {
            self.activity.body_taken();
        }
    }
}

impl Drop for TrackedBody {
    fn drop(&mut self) {
        self.taken();
    }
}

impl HttpBody for TrackedBody {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, axum::Error>>> {
        self.taken();
        let polled = Pin::new(&mut self.inner).poll_frame(cx);
        let done = match &polled {
            Poll::Ready(None | Some(Err(_))) => true,
            Poll::Ready(Some(Ok(_))) => self.inner.is_end_stream(),
            Poll::Pending => false,
        };
        if done {
            self.guard = None;
        } else if matches!(polled, Poll::Ready(Some(Ok(_)))) {
            self.waiting = true;
            self.activity.body_waiting();
        }
        polled
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}
