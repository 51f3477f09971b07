//! `zonoplan loadtest`: a bounded load generator for the plan endpoint of a running server,
//! over REST (`POST /v1/plan`) or gRPC (`Planner/Plan`).
//!
//! - Open loop (`--rate R > 0`): request i is due at i/R s. If `--concurrency` requests are
//!   already in flight when one is due, it is not sent but counted as dropped (client
//!   saturated), so nothing queues and the offered rate stays honest.
//! - Closed loop (`--rate 0`): `--concurrency` workers send back to back (saturation
//!   throughput).
//!
//! Every run stops by itself (`--duration` at most one hour, optionally `--requests`), every
//! request has a timeout, and only loopback targets are accepted unless
//! `--allow-non-loopback`. Latency is measured from sending to the last byte of the reply.

mod client;
mod report;
mod target;

use std::future::Future;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bytes::Bytes;
use tokio::sync::{watch, Semaphore};
use tokio::time::Instant;

use self::client::Sender;
pub use self::client::{code_name, default_plan_request, plan_request_pb, Outcome, RequestBody};
use self::report::ReportHead;
pub use self::report::{Histogram, LatencySummary, Report, Tally};
pub use self::target::{is_loopback, Transport};

/// Longest run (s).
pub const MAX_DURATION_S: f64 = 3600.0;
/// Highest open-loop rate (requests/s).
pub const MAX_RATE: f64 = 1_000_000.0;
/// Most requests in flight / closed-loop workers.
pub const MAX_CONCURRENCY: usize = 10_000;
/// Most gRPC channels.
pub const MAX_CHANNELS: usize = 64;
/// Longest per-request timeout (ms).
pub const MAX_TIMEOUT_MS: u64 = 600_000;
const CONNECT_TIMEOUT: Duration = Duration::from_secs(3);
/// A closed-loop worker's pause after a request that got no reply, so a dead server is not
/// hammered in a busy loop.
const ERROR_BACKOFF: Duration = Duration::from_millis(10);

/// `zonoplan loadtest` flags.
#[derive(Debug, clap::Args)]
pub struct LoadtestArgs {
    /// `http://HOST:PORT` (POST /v1/plan) or `grpc://HOST:PORT` (zonoplan.v1.Planner/Plan).
    #[arg(long)]
    pub target: String,
    /// Requests per second (open loop); 0 = closed loop: --concurrency workers back to back.
    #[arg(long, value_parser = parse_rate)]
    pub rate: f64,
    /// How long to send, in seconds (at most 3600).
    #[arg(long, value_parser = parse_duration)]
    pub duration: f64,
    /// Requests in flight at most (open loop) or workers (closed loop).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=MAX_CONCURRENCY as i64))]
    pub concurrency: u32,
    /// Stop after this many requests are due (sent or dropped), if before --duration.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub requests: Option<u64>,
    /// A plan request (/v1/plan JSON) to send instead of the default scenario state; REST sends
    /// it as is, gRPC converts it.
    #[arg(long)]
    pub body: Option<PathBuf>,
    /// Per-request timeout (ms); gRPC also sends it as the deadline.
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..=MAX_TIMEOUT_MS))]
    pub timeout_ms: u64,
    /// REST over one multiplexed HTTP/2 connection (prior knowledge) instead of an HTTP/1.1
    /// keep-alive pool.
    #[arg(long)]
    pub http2: bool,
    /// gRPC channels (HTTP/2 connections) to round-robin over (default: min(concurrency, 4)).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_CHANNELS as i64))]
    pub channels: Option<u32>,
    /// Also write the report as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Allow a target that does not resolve to loopback (127.0.0.0/8, ::1).
    #[arg(long)]
    pub allow_non_loopback: bool,
}

fn parse_rate(s: &str) -> Result<f64, String> {
    let r: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if r.is_finite() && (0.0..=MAX_RATE).contains(&r) {
        Ok(r)
    } else {
        Err(format!("must be between 0 and {MAX_RATE} requests/s"))
    }
}

fn parse_duration(s: &str) -> Result<f64, String> {
    let d: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if d.is_finite() && d > 0.0 && d <= MAX_DURATION_S {
        Ok(d)
    } else {
        Err(format!(
            "must be more than 0 and at most {MAX_DURATION_S} s"
        ))
    }
}

/// One run's parameters (the library form of the flags).
#[derive(Debug, Clone)]
pub struct Config {
    pub target: String,
    /// Requests per second; 0 = closed loop.
    pub rate: f64,
    pub duration: Duration,
    pub concurrency: usize,
    pub requests: Option<u64>,
    /// `None`: the default scenario state.
    pub body: Option<RequestBody>,
    pub timeout: Duration,
    pub http2: bool,
    /// `None`: min(concurrency, 4).
    pub channels: Option<usize>,
    pub allow_non_loopback: bool,
}

impl Config {
    /// The default request, a 10 s timeout, HTTP/1.1, loopback only.
    pub fn new(
        target: impl Into<String>,
        rate: f64,
        duration: Duration,
        concurrency: usize,
    ) -> Self {
        Self {
            target: target.into(),
            rate,
            duration,
            concurrency,
            requests: None,
            body: None,
            timeout: Duration::from_secs(10),
            http2: false,
            channels: None,
            allow_non_loopback: false,
        }
    }

    /// # Errors
    /// A parameter out of its range.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.rate.is_finite() && (0.0..=MAX_RATE).contains(&self.rate)) {
            return Err(format!(
                "rate {}: must be between 0 and {MAX_RATE} requests/s",
                self.rate
            ));
        }
        if self.duration.is_zero() || self.duration.as_secs_f64() > MAX_DURATION_S {
            return Err(format!(
                "duration {:?}: must be more than 0 and at most {MAX_DURATION_S} s",
                self.duration
            ));
        }
        if !(1..=MAX_CONCURRENCY).contains(&self.concurrency) {
            return Err(format!(
                "concurrency {}: must be between 1 and {MAX_CONCURRENCY}",
                self.concurrency
            ));
        }
        if self.requests == Some(0) {
            return Err("requests: must be at least 1".into());
        }
        if self.timeout.is_zero() || self.timeout > Duration::from_millis(MAX_TIMEOUT_MS) {
            return Err(format!(
                "timeout {:?}: must be more than 0 and at most {MAX_TIMEOUT_MS} ms",
                self.timeout
            ));
        }
        if let Some(c) = self.channels {
            if !(1..=MAX_CHANNELS).contains(&c) {
                return Err(format!(
                    "channels {c}: must be between 1 and {MAX_CHANNELS}"
                ));
            }
        }
        Ok(())
    }
}

/// The `loadtest` command: runs, prints the report, writes `--json`. Ctrl-C stops early
/// (in-flight requests still finish, within their timeout) and still reports.
///
/// # Errors
/// Bad flags, an unreadable body, a refused or unreachable target, an unwritable report.
pub fn run(args: LoadtestArgs) -> Result<(), String> {
    let body = match &args.body {
        Some(path) => {
            let text =
                std::fs::read(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
            let body = RequestBody {
                json: Bytes::from(text),
                source: path.display().to_string(),
            };
            if let Err(e) = body.parsed() {
                if args.target.starts_with("http://") {
                    eprintln!("warning: not a valid plan request, sending it as is: {e}");
                } else {
                    return Err(e);
                }
            }
            Some(body)
        }
        None => None,
    };
    let duration = Duration::try_from_secs_f64(args.duration)
        .map_err(|e| format!("--duration {}: {e}", args.duration))?;
    let cfg = Config {
        target: args.target,
        rate: args.rate,
        duration,
        concurrency: args.concurrency as usize,
        requests: args.requests,
        body,
        timeout: Duration::from_millis(args.timeout_ms),
        http2: args.http2,
        channels: args.channels.map(|c| c as usize),
        allow_non_loopback: args.allow_non_loopback,
    };
    cfg.validate()?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| format!("starting the runtime: {e}"))?;
    let report = runtime.block_on(execute_until(&cfg, async {
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    }))?;
    print!("{}", report.text());
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report.json()).map_err(|e| e.to_string())?;
        std::fs::write(path, text + "\n")
            .map_err(|e| format!("writing {}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Runs one load test to the end of its duration or request count.
///
/// # Errors
/// As [`execute_until`].
pub async fn execute(cfg: &Config) -> Result<Report, String> {
    execute_until(cfg, std::future::pending()).await
}

/// Runs one load test until its duration or count is reached or `stop` resolves, then waits
/// for the requests in flight (each bounded by the timeout) and reports.
///
/// # Errors
/// A parameter out of range, a malformed or non-loopback target (unless allowed), a target
/// that accepts no connection, or (gRPC) a body that is not a plan request. Failures of
/// single requests are counted in the report, not returned.
pub async fn execute_until(
    cfg: &Config,
    stop: impl Future<Output = ()> + Send + 'static,
) -> Result<Report, String> {
    cfg.validate()?;
    let target = target::resolve(&cfg.target, cfg.allow_non_loopback, CONNECT_TIMEOUT).await?;
    let body = cfg.body.clone().unwrap_or_else(RequestBody::default_plan);
    let channels = cfg.channels.unwrap_or(cfg.concurrency.min(4));
    let sender = Sender::new(
        &target,
        &body,
        cfg.concurrency,
        cfg.http2,
        channels,
        CONNECT_TIMEOUT,
    )
    .await?;
    let protocol = match target.transport {
        Transport::Http if cfg.http2 => "h2c".to_string(),
        Transport::Http => "http/1.1".to_string(),
        Transport::Grpc => format!("grpc, {channels} channels"),
    };

    let (stop_tx, stop_rx) = watch::channel(false);
    let stopper = tokio::spawn(async move {
        stop.await;
        let _ = stop_tx.send(true);
    });
    let tally = Arc::new(Mutex::new(Tally::default()));
    let start = Instant::now();
    let counts = if cfg.rate > 0.0 {
        open_loop(cfg, &sender, &tally, start, stop_rx).await
    } else {
        closed_loop(cfg, &sender, &tally, start, stop_rx).await
    };
    let elapsed = start.elapsed();
    stopper.abort();
    let tally = std::mem::take(&mut *lock(&tally));
    Ok(Report::new(
        ReportHead {
            target: target.url,
            protocol,
            rate: cfg.rate,
            concurrency: cfg.concurrency,
            duration: cfg.duration,
            requests_limit: cfg.requests,
            timeout: cfg.timeout,
            issued: counts.issued,
            sent: counts.sent,
            dropped: counts.dropped,
            elapsed,
            interrupted: counts.interrupted,
        },
        tally,
    ))
}

struct Counts {
    issued: u64,
    sent: u64,
    dropped: u64,
    interrupted: bool,
}

fn lock(tally: &Mutex<Tally>) -> std::sync::MutexGuard<'_, Tally> {
    tally
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Resolves once a stop was asked for (never, if the stopper is gone without asking).
async fn stopped(rx: &mut watch::Receiver<bool>) {
    if rx.wait_for(|s| *s).await.is_err() {
        std::future::pending::<()>().await;
    }
}

async fn open_loop(
    cfg: &Config,
    sender: &Sender,
    tally: &Arc<Mutex<Tally>>,
    start: Instant,
    mut stop: watch::Receiver<bool>,
) -> Counts {
    let end = start + cfg.duration;
    let slots = Arc::new(Semaphore::new(cfg.concurrency));
    let mut c = Counts {
        issued: 0,
        sent: 0,
        dropped: 0,
        interrupted: false,
    };
    loop {
        if cfg.requests.is_some_and(|n| c.issued >= n) {
            break;
        }
        let Ok(offset) = Duration::try_from_secs_f64(c.issued as f64 / cfg.rate) else {
            break;
        };
        let due = start + offset;
        if due >= end {
            break;
        }
        if due > Instant::now() {
            tokio::select! {
                () = tokio::time::sleep_until(due) => {}
                () = stopped(&mut stop) => {
                    c.interrupted = true;
                    break;
                }
            }
        } else if *stop.borrow() {
            c.interrupted = true;
            break;
        }
        c.issued += 1;
        match slots.clone().try_acquire_owned() {
            Ok(permit) => {
                c.sent += 1;
                let (sender, tally, timeout) = (sender.clone(), tally.clone(), cfg.timeout);
                tokio::spawn(async move {
                    let sent = Instant::now();
                    let outcome = sender.send(timeout).await;
                    let latency = sent.elapsed();
                    lock(&tally).record(outcome, latency);
                    drop(permit);
                });
            }
            Err(_) => c.dropped += 1,
        }
    }
    // Every request in flight holds a slot until its reply or timeout.
    let all = u32::try_from(cfg.concurrency).unwrap_or(u32::MAX);
    let _ = slots.acquire_many(all).await;
    c
}

async fn closed_loop(
    cfg: &Config,
    sender: &Sender,
    tally: &Arc<Mutex<Tally>>,
    start: Instant,
    stop: watch::Receiver<bool>,
) -> Counts {
    let end = start + cfg.duration;
    let claimed = Arc::new(AtomicU64::new(0));
    let mut workers = Vec::with_capacity(cfg.concurrency);
    for _ in 0..cfg.concurrency {
        let (sender, tally, claimed, stop) =
            (sender.clone(), tally.clone(), claimed.clone(), stop.clone());
        let (timeout, limit) = (cfg.timeout, cfg.requests);
        workers.push(tokio::spawn(async move {
            let mut sent = 0u64;
            while Instant::now() < end && !*stop.borrow() {
                if limit.is_some_and(|n| claimed.fetch_add(1, Ordering::Relaxed) >= n) {
                    break;
                }
                let t0 = Instant::now();
                let outcome = sender.send(timeout).await;
                let latency = t0.elapsed();
                let failed = matches!(outcome, Outcome::Error { .. });
                lock(&tally).record(outcome, latency);
                sent += 1;
                if failed {
                    tokio::time::sleep(ERROR_BACKOFF).await;
                }
            }
            sent
        }));
    }
    let mut sent = 0;
    for w in workers {
        sent += w.await.unwrap_or(0);
    }
    Counts {
        issued: sent,
        sent,
        dropped: 0,
        interrupted: *stop.borrow(),
    }
}
