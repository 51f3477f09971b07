//! A TCP stream that records what the connection's watchdog needs: when bytes last moved,
//! since when a request head has been arriving without completing, and since when a write
//! has been waiting for the peer to read.

use std::io;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Instant;

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};

/// The HTTP/2 client preface (RFC 9113 §3.4).
const H2_PREFACE: &[u8] = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";
const NONE: u64 = u64::MAX;

/// What one connection is doing, shared by its stream, its service and its watchdog.
/// Times are milliseconds since `epoch`.
#[derive(Debug)]
pub struct Activity {
    epoch: Instant,
    last_io: AtomicU64,
    /// Since when bytes of a request head (HTTP/1) or of the HTTP/2 preface have been
    /// arriving with no request started yet.
    head_since: AtomicU64,
    /// Since when a write has been pending on a peer that does not read.
    write_blocked_since: AtomicU64,
    in_flight: AtomicUsize,
    preface_seen: AtomicUsize,
    http2: AtomicBool,
    /// When bytes were last written to the peer.
    last_write: AtomicU64,
    /// Response bodies whose last frame hyper has taken but not asked past: it waits to send
    /// it (HTTP/2 flow control, or a full socket). Since when the first of them has waited.
    waiting_bodies: AtomicUsize,
    waiting_since: AtomicU64,
}

impl Activity {
    pub fn new() -> Arc<Self> {
        Arc::new(Self {
            epoch: Instant::now(),
            last_io: AtomicU64::new(0),
            head_since: AtomicU64::new(NONE),
            write_blocked_since: AtomicU64::new(NONE),
            in_flight: AtomicUsize::new(0),
            preface_seen: AtomicUsize::new(0),
            http2: AtomicBool::new(false),
            last_write: AtomicU64::new(0),
            waiting_bodies: AtomicUsize::new(0),
            waiting_since: AtomicU64::new(NONE),
        })
    }

    /// Whether the connection speaks HTTP/2 (its preface arrived).
    pub fn is_http2(&self) -> bool {
        self.http2.load(Ordering::Relaxed)
    }

    /// A response body handed a frame to hyper, which has not polled it again yet.
    pub fn body_waiting(&self) {
        if self.waiting_bodies.fetch_add(1, Ordering::Relaxed) == 0 {
            mark(&self.waiting_since, self.now_ms());
        }
    }

    /// Hyper polled that body again (or dropped it): its frame went out.
    pub fn body_taken(&self) {
        if self.waiting_bodies.fetch_sub(1, Ordering::Relaxed) == 1 {
            self.waiting_since.store(NONE, Ordering::Relaxed);
        }
    }

    /// How long response data has waited to be sent with no byte written meanwhile: a peer
    /// that stopped reading, seen where the socket is not blocked (HTTP/2 flow control
    /// holds the data back before it reaches the socket).
    pub fn unsent_ms(&self, now: u64) -> Option<u64> {
        let since = self.since(&self.waiting_since, now)?;
        Some(since.min(now.saturating_sub(self.last_write.load(Ordering::Relaxed))))
    }

    pub fn now_ms(&self) -> u64 {
        self.epoch.elapsed().as_millis() as u64
    }

    fn since(&self, stamp: &AtomicU64, now: u64) -> Option<u64> {
        let t = stamp.load(Ordering::Relaxed);
        (t != NONE).then(|| now.saturating_sub(t))
    }

    /// How long a request head (or the HTTP/2 preface) has been arriving unfinished.
    pub fn head_pending_ms(&self, now: u64) -> Option<u64> {
        self.since(&self.head_since, now)
    }

    /// How long a write has waited for the peer to read.
    pub fn write_blocked_ms(&self, now: u64) -> Option<u64> {
        self.since(&self.write_blocked_since, now)
    }

    /// How long the connection has been idle: no request in flight, no head arriving, and
    /// no bytes moving; `None` while it is not idle.
    pub fn idle_ms(&self, now: u64) -> Option<u64> {
        let idle = self.in_flight.load(Ordering::Relaxed) == 0
            && self.head_since.load(Ordering::Relaxed) == NONE;
        idle.then(|| now.saturating_sub(self.last_io.load(Ordering::Relaxed)))
    }

    /// A request has started (its head is complete): held until its response ends.
    pub fn begin_request(self: &Arc<Self>) -> RequestGuard {
        self.in_flight.fetch_add(1, Ordering::Relaxed);
        self.head_since.store(NONE, Ordering::Relaxed);
        RequestGuard(self.clone())
    }

    fn on_read(&self, bytes: &[u8]) {
        let now = self.now_ms();
        self.last_io.store(now, Ordering::Relaxed);
        if bytes.is_empty() {
            return;
        }
        // Tell HTTP/2 from HTTP/1 by the preface: for HTTP/2 only the preface is a "head";
        // afterwards frames (pings, settings) arrive on an idle connection legitimately.
        let seen = self.preface_seen.load(Ordering::Relaxed);
        if seen < H2_PREFACE.len() && !self.http2.load(Ordering::Relaxed) {
            let take = bytes.len().min(H2_PREFACE.len() - seen);
            if bytes[..take] == H2_PREFACE[seen..seen + take] {
                self.preface_seen.store(seen + take, Ordering::Relaxed);
                if seen + take == H2_PREFACE.len() {
                    self.http2.store(true, Ordering::Relaxed);
                    self.head_since.store(NONE, Ordering::Relaxed);
                    return;
                }
                mark(&self.head_since, now);
                return;
            }
            // Not HTTP/2: count no further.
            self.preface_seen.store(usize::MAX / 2, Ordering::Relaxed);
        }
        if !self.http2.load(Ordering::Relaxed) && self.in_flight.load(Ordering::Relaxed) == 0 {
            mark(&self.head_since, now);
        }
    }

    /// A write or flush returned: `None` while pending, else the bytes it wrote. Only
    /// bytes count as activity: hyper flushes whenever its connection is polled.
    fn on_write(&self, written: Option<usize>) {
        let now = self.now_ms();
        match written {
            None => mark(&self.write_blocked_since, now),
            Some(n) => {
                self.write_blocked_since.store(NONE, Ordering::Relaxed);
                if n > 0 {
                    self.last_io.store(now, Ordering::Relaxed);
                    self.last_write.store(now, Ordering::Relaxed);
                }
            }
        }
    }
}

/// Sets a stamp that is not set yet.
fn mark(stamp: &AtomicU64, now: u64) {
    let _ = stamp.compare_exchange(NONE, now, Ordering::Relaxed, Ordering::Relaxed);
}

/// One request in flight on a connection, until dropped.
#[derive(Debug)]
pub struct RequestGuard(Arc<Activity>);

impl RequestGuard {
    pub fn activity(&self) -> &Arc<Activity> {
        &self.0
    }
}

impl Drop for RequestGuard {
    fn drop(&mut self) {
        self.0.in_flight.fetch_sub(1, Ordering::Relaxed);
        self.0.last_io.store(self.0.now_ms(), Ordering::Relaxed);
    }
}

fn written(res: &Poll<io::Result<usize>>) -> Option<usize> {
    match res {
        Poll::Pending => None,
        Poll::Ready(Ok(n)) => Some(*n),
        Poll::Ready(Err(_)) => Some(0),
    }
}

/// A stream that reports to its [`Activity`].
pub struct WatchedIo<T> {
    inner: T,
    activity: Arc<Activity>,
}

impl<T> WatchedIo<T> {
    pub fn new(inner: T, activity: Arc<Activity>) -> Self {
        Self { inner, activity }
    }
}

impl<T: AsyncRead + Unpin> AsyncRead for WatchedIo<T> {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let before = buf.filled().len();
        let res = Pin::new(&mut self.inner).poll_read(cx, buf);
        if let Poll::Ready(Ok(())) = res {
            self.activity.on_read(&buf.filled()[before..]);
        }
        res
    }
}

impl<T: AsyncWrite + Unpin> AsyncWrite for WatchedIo<T> {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let res = Pin::new(&mut self.inner).poll_write(cx, buf);
        self.activity.on_write(written(&res));
        res
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let res = Pin::new(&mut self.inner).poll_write_vectored(cx, bufs);
        self.activity.on_write(written(&res));
        res
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let res = Pin::new(&mut self.inner).poll_flush(cx);
        self.activity
            .on_write(if res.is_pending() { None } else { Some(0) });
        res
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_shutdown(cx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_partial_http1_head_is_pending_until_the_request_starts() {
        let a = Activity::new();
        assert_eq!(a.head_pending_ms(a.now_ms()), None);
        a.on_read(b"POST /v1/plan HTTP/1.1\r\nHost: x\r\n");
        assert!(a.head_pending_ms(a.now_ms()).is_some());
        assert_eq!(a.idle_ms(a.now_ms()), None);
        let guard = a.begin_request();
        assert_eq!(a.head_pending_ms(a.now_ms()), None);
        assert_eq!(a.idle_ms(a.now_ms()), None);
        drop(guard);
        assert!(a.idle_ms(a.now_ms()).is_some());
    }

    #[test]
    fn half_an_http2_preface_is_pending_and_a_whole_one_is_not() {
        let a = Activity::new();
        a.on_read(&H2_PREFACE[..12]);
        assert!(a.head_pending_ms(a.now_ms()).is_some());
        a.on_read(&H2_PREFACE[12..]);
        assert_eq!(a.head_pending_ms(a.now_ms()), None);
        // Frames on an idle HTTP/2 connection are not a head.
        a.on_read(b"\x00\x00\x08\x06\x00\x00\x00\x00\x00ping-data");
        assert_eq!(a.head_pending_ms(a.now_ms()), None);
        assert!(a.idle_ms(a.now_ms()).is_some());
    }

    #[test]
    fn a_pending_write_is_timed_until_it_goes_through() {
        let a = Activity::new();
        a.on_write(None);
        assert!(a.write_blocked_ms(a.now_ms()).is_some());
        a.on_write(Some(10));
        assert_eq!(a.write_blocked_ms(a.now_ms()), None);
    }
}
