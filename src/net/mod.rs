//! Connection-level defences for both listeners: a cap on open connections (beyond it a new
//! connection is closed at once and counted, never queued), a timeout for a request head or
//! the HTTP/2 preface, an idle timeout, and a write timeout for a peer that stops reading.
//! Request-level limits (admission, budgets, shedding) only see requests; these bound what
//! a client can hold before or around them.
//!
//! One accept loop serves any axum `Router` (the REST routes, or tonic's gRPC routes) over
//! hyper, with a watchdog per connection that closes it when a timeout passes.

mod body;
mod io;

use std::future::Future;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use axum::body::Body;
use axum::extract::Request;
use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
use hyper_util::server::conn::auto;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, Semaphore};
use tower::ServiceExt;

pub use self::body::{is_body_timeout, BodyTimedOut};
use self::body::{DeadlineBody, TrackedBody};
use self::io::{Activity, WatchedIo};
use crate::telemetry::Metrics;

/// The bounds of one listener.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConnLimits {
    /// Longest time from the first byte of a request head (or the HTTP/2 preface) to its
    /// end; request bodies are bounded by the same time in the REST router.
    pub read_timeout: Duration,
    /// A connection with no request in flight and no bytes moving is closed after this.
    pub idle_timeout: Duration,
    /// A write the peer has not taken for this long closes the connection.
    pub write_timeout: Duration,
    /// Open connections at most; more are closed at once.
    pub max_connections: usize,
    /// HTTP/2: concurrent streams per connection.
    pub max_concurrent_streams: u32,
    /// HTTP/2: largest header list (bytes); HTTP/1 is bounded by hyper's read buffer.
    pub max_header_list_bytes: u32,
    /// HTTP/2 keepalive: a ping after this much silence, and the connection closed when
    /// its answer takes longer than `keepalive_timeout` (a dead peer).
    pub keepalive_interval: Duration,
    pub keepalive_timeout: Duration,
    /// Once the listener closes, how long its connections have to finish; the ones left
    /// are then closed (and counted in the log).
    pub shutdown_timeout: Duration,
}

impl Default for ConnLimits {
    fn default() -> Self {
        Self {
            read_timeout: Duration::from_secs(10),
            idle_timeout: Duration::from_secs(60),
            write_timeout: Duration::from_secs(10),
            max_connections: 2048,
            max_concurrent_streams: 128,
            max_header_list_bytes: 16 << 10,
            keepalive_interval: Duration::from_secs(30),
            keepalive_timeout: Duration::from_secs(10),
            shutdown_timeout: Duration::from_secs(20),
        }
    }
}

// A write timeout closes a connection whose socket write has been blocked that long. Data
// held back before the socket (HTTP/2 flow control: the peer's window is full) closes it
// after half as long again with no byte written, so that a session stream waiting on the
// same reader ends itself first, at the write timeout, and is counted as such.

/// Why the watchdog closed a connection (a metric label from a fixed set).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Closed {
    Read,
    Idle,
    Write,
}

/// Every `reason` label of `zonoplan_connections_closed_total`.
pub const CLOSE_REASONS: [&str; 3] = [
    Closed::Read.label(),
    Closed::Idle.label(),
    Closed::Write.label(),
];

impl Closed {
    const fn label(self) -> &'static str {
        match self {
            Self::Read => "read_timeout",
            Self::Idle => "idle_timeout",
            Self::Write => "write_timeout",
        }
    }
}

fn verdict(activity: &Activity, limits: &ConnLimits) -> Option<Closed> {
    let now = activity.now_ms();
    let over = |elapsed: Option<u64>, limit: Duration| {
        elapsed.is_some_and(|ms| u128::from(ms) > limit.as_millis())
    };
    if over(activity.head_pending_ms(now), limits.read_timeout) {
        Some(Closed::Read)
    } else if over(activity.write_blocked_ms(now), limits.write_timeout)
        || over(activity.unsent_ms(now), limits.write_timeout * 3 / 2)
    {
        Some(Closed::Write)
    } else if over(activity.idle_ms(now), limits.idle_timeout) {
        Some(Closed::Idle)
    } else {
        None
    }
}

/// Serves `router` on `listener` until `shutdown` resolves; then closes the listener and
/// drains every connection: HTTP/2 gets GOAWAY and finishes its streams; HTTP/1 answers
/// each request that still comes with `Connection: close` and closes after it, or once idle
/// for [`DRAIN_IDLE`]. Returns when all are closed, or after `limits.shutdown_timeout`,
/// when the ones left are closed (their number logged). `name` labels the metrics (`http`,
/// `grpc`).
///
/// # Errors
/// Never today: accept errors (e.g. out of file descriptors) are logged and retried.
pub async fn serve(
    name: &'static str,
    listener: TcpListener,
    router: Router,
    limits: ConnLimits,
    metrics: Metrics,
    http2_only: bool,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let slots = Arc::new(Semaphore::new(limits.max_connections.max(1)));
    // false: serving; true: draining. Dropped (closed): close now.
    let (stop_tx, stop_rx) = watch::channel(false);
    let builder = Arc::new(builder(&limits, http2_only));
    let open = metrics.connections_open.with_label_values(&[name]);
    let refused = metrics.connections_refused.with_label_values(&[name]);
    tokio::pin!(shutdown);
    loop {
        let (tcp, _peer) = tokio::select! {
            () = &mut shutdown => break,
            accepted = listener.accept() => match accepted {
                Ok(pair) => pair,
                Err(e) => {
                    tracing::warn!(listener = name, error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(10)).await;
                    continue;
                }
            },
        };
        let Ok(slot) = slots.clone().try_acquire_owned() else {
            // At the cap: close at once (the client sees the connection end) and count it.
            refused.inc();
            drop(tcp);
            continue;
        };
        let _ = tcp.set_nodelay(true);
        open.inc();
        let (open, builder, router, metrics, stop) = (
            open.clone(),
            builder.clone(),
            router.clone(),
            metrics.clone(),
            stop_rx.clone(),
        );
        tokio::spawn(async move {
            connection(name, tcp, router, &builder, limits, &metrics, stop).await;
            open.dec();
            drop(slot);
        });
    }
    drop(listener);
    stop_tx.send_replace(true);
    let open_at_close = open.get();
    tracing::info!(
        listener = name,
        connections = open_at_close,
        "listener closed, draining connections"
    );
    // Every connection holds a slot: all back means all closed.
    let all = limits.max_connections.max(1) as u32;
    if tokio::time::timeout(limits.shutdown_timeout, slots.acquire_many(all))
        .await
        .is_err()
    {
        tracing::warn!(
            listener = name,
            connections = open.get(),
            timeout_ms = limits.shutdown_timeout.as_millis() as u64,
            "shutdown timeout: closing the connections left"
        );
        drop(stop_tx);
        let _ = slots.acquire_many(all).await;
    }
    Ok(())
}

/// A draining HTTP/1 connection with no request for this long is closed.
pub const DRAIN_IDLE: Duration = Duration::from_millis(500);

fn builder(limits: &ConnLimits, http2_only: bool) -> auto::Builder<TokioExecutor> {
    let mut b = auto::Builder::new(TokioExecutor::new());
    b.http1().timer(TokioTimer::new()).max_headers(100);
    b.http2()
        .timer(TokioTimer::new())
        .max_concurrent_streams(limits.max_concurrent_streams)
        .max_header_list_size(limits.max_header_list_bytes)
        .keep_alive_interval(limits.keepalive_interval)
        .keep_alive_timeout(limits.keepalive_timeout);
    if http2_only {
        b.http2_only()
    } else {
        b
    }
}

/// The watchdog's period: fine enough to close within a fraction of the shortest timeout.
fn tick(limits: &ConnLimits) -> Duration {
    let shortest = limits
        .read_timeout
        .min(limits.idle_timeout)
        .min(limits.write_timeout);
    (shortest / 8).clamp(Duration::from_millis(10), Duration::from_millis(500))
}

async fn connection(
    name: &'static str,
    tcp: TcpStream,
    router: Router,
    builder: &auto::Builder<TokioExecutor>,
    limits: ConnLimits,
    metrics: &Metrics,
    mut stop: watch::Receiver<bool>,
) {
    let activity = Activity::new();
    let io = TokioIo::new(WatchedIo::new(tcp, activity.clone()));
    let tracked = activity.clone();
    let read_timeout = limits.read_timeout;
    let draining_flag = Arc::new(AtomicBool::new(*stop.borrow()));
    let closing = draining_flag.clone();
    let service = hyper::service::service_fn(move |req: Request<Incoming>| {
        // The request counts as in flight until its response's last frame; its body must
        // arrive within the read timeout of its head.
        let guard = tracked.begin_request();
        let router = router.clone();
        let closing = closing.clone();
        async move {
            let http1 = req.version() < http::Version::HTTP_2;
            let req = req.map(|body| Body::new(DeadlineBody::new(Body::new(body), read_timeout)));
            let mut res = router.oneshot(req).await?;
            // Draining: this HTTP/1 reply is the connection's last (hyper closes after it).
            if http1 && closing.load(Ordering::Relaxed) {
                res.headers_mut().insert(
                    http::header::CONNECTION,
                    http::HeaderValue::from_static("close"),
                );
            }
            Ok::<_, std::convert::Infallible>(res.map(|body| TrackedBody::new(body, guard)))
        }
    });
    // Not `serve_connection_with_upgrades`: it ignores `http2_only`, and nothing here upgrades.
    let conn = builder.serve_connection(io, service);
    tokio::pin!(conn);
    let mut ticker = tokio::time::interval(tick(&limits));
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut draining = *stop.borrow();
    // Whether hyper has been told to finish (GOAWAY, or close an idle HTTP/1 connection).
    let mut finishing = false;
    loop {
        if draining
            && !finishing
            && (activity.is_http2()
                || activity
                    .idle_ms(activity.now_ms())
                    .is_some_and(|ms| u128::from(ms) >= DRAIN_IDLE.as_millis()))
        {
            finishing = true;
            conn.as_mut().graceful_shutdown();
        }
        tokio::select! {
            result = conn.as_mut() => {
                if let Err(e) = result {
                    tracing::debug!(listener = name, error = %e, "connection ended with an error");
                }
                return;
            }
            _ = ticker.tick() => {
                if let Some(reason) = verdict(&activity, &limits) {
                    metrics
                        .connections_closed
                        .with_label_values(&[name, reason.label()])
                        .inc();
                    tracing::debug!(listener = name, reason = reason.label(), "connection closed by timeout");
                    // Dropping the connection closes the socket at once.
                    return;
                }
            }
            changed = stop.changed() => {
                if changed.is_err() {
                    // The shutdown timeout: dropping the connection closes the socket.
                    return;
                }
                draining = true;
                draining_flag.store(true, Ordering::Relaxed);
            }
        }
    }
}
