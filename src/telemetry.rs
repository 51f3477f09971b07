//! Tracing (text or JSON logs, and OpenTelemetry traces over OTLP) and the Prometheus metrics
//! of the service. Names carry their units; labels are low-cardinality (matched route,
//! method, status).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock};
use std::time::Duration;

use opentelemetry::propagation::{Extractor, TextMapPropagator};
use opentelemetry::trace::TracerProvider as _;
use opentelemetry_sdk::error::OTelSdkResult;
use opentelemetry_sdk::propagation::TraceContextPropagator;
use opentelemetry_sdk::trace::{
    BatchConfigBuilder, BatchSpanProcessor, SdkTracerProvider, SpanData, SpanExporter,
    SpanProcessor,
};
use prometheus::{
    Encoder, Histogram, HistogramOpts, HistogramVec, IntCounter, IntCounterVec, IntGauge,
    IntGaugeVec, Opts, Registry, TextEncoder,
};
use tracing_opentelemetry::OpenTelemetrySpanExt;
use tracing_subscriber::filter::{LevelFilter, Targets};
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::{EnvFilter, Layer};

use crate::core::config::QpSolverKind;
use crate::core::planner::QpCounts;

/// Log output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    Text,
    Json,
}

/// The target of the spans and events that only traces carry (admission, queue, compute,
/// reply): the log filter turns it off, so the logs read as before and, with no exporter,
/// these callsites are disabled (one cached check each).
pub const TRACE_TARGET: &str = "zonoplan::otel";

/// The target of request spans that are logged but never traced: health probes (REST and
/// gRPC) and scrapes, which come every few seconds and would bury the traces that matter.
pub const UNTRACED_TARGET: &str = "zonoplan::probe";

/// The log filter: `RUST_LOG` (default `info`), never the trace-only target.
fn log_filter() -> EnvFilter {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    filter.add_directive(
        format!("{TRACE_TARGET}=off")
            .parse()
            .expect("a valid directive"),
    )
}

/// Installs the global subscriber for logs only (RUST_LOG filters; default `info`). A second
/// call is a no-op, so tests may start several servers.
pub fn init_tracing(format: LogFormat) {
    let _ = install(format, None);
}

/// The logs (as [`init_tracing`]) and, when the environment asks for it
/// ([`OtlpSettings::from_env`]), OpenTelemetry traces exported over OTLP/gRPC. Must run
/// inside a tokio runtime (the exporter's channel lives on it); call
/// [`Tracing::shutdown`] before the runtime stops.
///
/// # Errors
/// A malformed `OTEL_*` setting (an endpoint that cannot be used, a bad queue size): the
/// service refuses to start rather than run untraced unnoticed.
pub fn init_tracing_from_env(format: LogFormat) -> Result<Tracing, String> {
    let Some(settings) = OtlpSettings::from_env()? else {
        init_tracing(format);
        return Ok(Tracing { provider: None });
    };
    let provider = settings.provider()?;
    // Only the service's own spans and events: the exporter's HTTP/2 stack (tonic, hyper,
    // h2) must not trace itself into the queue it drains.
    // No busy/idle times (two clock reads on every poll of a request's future), thread or
    // source-location attributes: the spans carry what the service records, nothing per poll.
    let otel = tracing_opentelemetry::layer()
        .with_tracer(provider.tracer("zonoplan"))
        .with_tracked_inactivity(false)
        .with_threads(false)
        .with_location(false)
        .with_filter(
            Targets::new()
                .with_target("zonoplan", LevelFilter::INFO)
                .with_target(UNTRACED_TARGET, LevelFilter::OFF),
        );
    if install(format, Some(otel.boxed())) {
        EXPORTING.store(true, Ordering::Relaxed);
        tracing::info!(
            max_queue_size = settings.max_queue_size,
            "exporting traces over OTLP/gRPC"
        );
        Ok(Tracing {
            provider: Some(provider),
        })
    } else {
        // A subscriber was there already (a test): its spans go nowhere new.
        let _ = provider.shutdown_with_timeout(Duration::ZERO);
        Ok(Tracing { provider: None })
    }
}

type BoxedLayer = Box<dyn Layer<tracing_subscriber::Registry> + Send + Sync>;

/// The subscriber: formatted logs behind the log filter, and the trace layer behind its own.
/// `false` when a global subscriber was set already.
fn install(format: LogFormat, traces: Option<BoxedLayer>) -> bool {
    // Colour codes only on a terminal, never in files or log collectors.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let Some(traces) = traces else {
        // Untraced: one global filter, as before tracing existed, so that the untraced
        // service pays nothing for it.
        let builder = tracing_subscriber::fmt()
            .with_env_filter(log_filter())
            .with_ansi(ansi)
            .with_writer(std::io::stderr);
        return match format {
            LogFormat::Text => builder.try_init(),
            LogFormat::Json => builder
                .json()
                .flatten_event(true)
                .with_current_span(true)
                .try_init(),
        }
        .is_ok();
    };
    let logs = tracing_subscriber::fmt::layer()
        .with_ansi(ansi)
        .with_writer(std::io::stderr);
    let logs: BoxedLayer = match format {
        LogFormat::Text => logs.with_filter(log_filter()).boxed(),
        LogFormat::Json => logs
            .json()
            .flatten_event(true)
            .with_current_span(true)
            .with_filter(log_filter())
            .boxed(),
    };
    tracing_subscriber::registry()
        .with(vec![logs, traces])
        .try_init()
        .is_ok()
}

/// Set once the OTLP layer is installed: the transports extract `traceparent` only then.
static EXPORTING: AtomicBool = AtomicBool::new(false);

/// Whether spans are exported (an OTLP endpoint is configured and the layer installed).
pub fn exporting() -> bool {
    EXPORTING.load(Ordering::Relaxed)
}

/// Whether `span` is exported: traces are on and the sampler kept its trace. The spans that
/// only traces carry ([`TRACE_TARGET`]) are made only then ([`traced_span`]), so a request
/// the sampler dropped (`OTEL_TRACES_SAMPLER_ARG=0.01`) costs its request span alone.
pub fn sampled(span: &tracing::Span) -> bool {
    use opentelemetry::trace::TraceContextExt;
    exporting() && span.context().span().span_context().is_sampled()
}

/// A span beneath the current one, made by `make` only when the current one is sampled
/// ([`sampled`]); `Span::none()` otherwise, for which entering and recording cost nothing.
pub fn traced_span(make: impl FnOnce() -> tracing::Span) -> tracing::Span {
    if sampled(&tracing::Span::current()) {
        make()
    } else {
        tracing::Span::none()
    }
}

/// Spans that never reached the collector: refused at a full queue, or in a batch whose
/// export failed (collector down, slow past its timeout). One per process, like the
/// exporter; every [`Metrics`] registry carries it, at 0 from the start.
pub static SPANS_DROPPED: LazyLock<IntCounter> = LazyLock::new(|| {
    IntCounter::new(
        "zonoplan_trace_spans_dropped_total",
        "Trace spans dropped: refused at the full export queue, or in a batch the OTLP collector did not take.",
    )
    .expect("valid metric")
});

/// The OTLP settings read from the standard environment. The SDK reads the rest itself:
/// `OTEL_TRACES_SAMPLER(_ARG)`, `OTEL_SERVICE_NAME`, `OTEL_RESOURCE_ATTRIBUTES`,
/// `OTEL_EXPORTER_OTLP_(TRACES_)TIMEOUT/HEADERS/COMPRESSION`, `OTEL_BSP_*`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OtlpSettings {
    /// Spans waiting for export at most (`OTEL_BSP_MAX_QUEUE_SIZE`, default 2048).
    pub max_queue_size: usize,
}

/// The SDK's default queue bound (`OTEL_BSP_MAX_QUEUE_SIZE`).
const DEFAULT_MAX_QUEUE_SIZE: usize = 2048;

impl OtlpSettings {
    /// `Some` when an endpoint is set (`OTEL_EXPORTER_OTLP_TRACES_ENDPOINT` or
    /// `OTEL_EXPORTER_OTLP_ENDPOINT`), unless `OTEL_SDK_DISABLED=true` or
    /// `OTEL_TRACES_EXPORTER` names another exporter than `otlp` (`none`).
    ///
    /// # Errors
    /// A queue size that is not a positive integer.
    pub fn from_env() -> Result<Option<Self>, String> {
        Self::from_vars(|name| std::env::var(name).ok().filter(|v| !v.trim().is_empty()))
    }

    /// [`Self::from_env`] over any source of variables (tests).
    ///
    /// # Errors
    /// As [`Self::from_env`].
    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Option<Self>, String> {
        let endpoint = var("OTEL_EXPORTER_OTLP_TRACES_ENDPOINT")
            .or_else(|| var("OTEL_EXPORTER_OTLP_ENDPOINT"));
        let disabled =
            var("OTEL_SDK_DISABLED").is_some_and(|v| v.trim().eq_ignore_ascii_case("true"));
        let exporter_off =
            var("OTEL_TRACES_EXPORTER").is_some_and(|v| !v.split(',').any(|e| e.trim() == "otlp"));
        if endpoint.is_none() || disabled || exporter_off {
            return Ok(None);
        }
        let max_queue_size = match var("OTEL_BSP_MAX_QUEUE_SIZE") {
            None => DEFAULT_MAX_QUEUE_SIZE,
            Some(v) => v
                .trim()
                .parse::<usize>()
                .ok()
                .filter(|n| *n > 0)
                .ok_or_else(|| format!("OTEL_BSP_MAX_QUEUE_SIZE={v:?}: want a positive integer"))?,
        };
        for protocol in [
            "OTEL_EXPORTER_OTLP_TRACES_PROTOCOL",
            "OTEL_EXPORTER_OTLP_PROTOCOL",
        ] {
            if let Some(p) = var(protocol).filter(|p| p.trim() != "grpc") {
                // Loud but not fatal: platforms inject this variable for every service.
                eprintln!(
                    "zonoplan: {protocol}={p:?} ignored: traces are exported over OTLP/gRPC only"
                );
            }
        }
        Ok(Some(Self { max_queue_size }))
    }

    /// The tracer provider: OTLP/gRPC exporter (endpoint and timeout from the environment),
    /// behind a batch processor with a bounded queue whose drops are counted.
    fn provider(&self) -> Result<SdkTracerProvider, String> {
        let exporter = opentelemetry_otlp::SpanExporter::builder()
            .with_tonic()
            .build()
            // The SDK's message names its cargo features; the operator needs the fix.
            .map_err(|e| {
                format!(
                    "OTLP trace exporter: {e} (zonoplan exports over plaintext OTLP/gRPC only: \
                     point OTEL_EXPORTER_OTLP_ENDPOINT at an http:// collector)"
                )
            })?;
        let queued = Arc::new(AtomicUsize::new(0));
        let exporter = CountingExporter {
            inner: exporter,
            queued: queued.clone(),
        };
        let batch = BatchSpanProcessor::builder(exporter)
            .with_batch_config(
                BatchConfigBuilder::default()
                    .with_max_queue_size(self.max_queue_size)
                    .build(),
            )
            .build();
        let processor = BoundedProcessor {
            inner: batch,
            queued,
            capacity: self.max_queue_size,
        };
        let mut resource = opentelemetry_sdk::Resource::builder().with_attribute(
            opentelemetry::KeyValue::new("service.version", env!("CARGO_PKG_VERSION")),
        );
        let named = std::env::var("OTEL_SERVICE_NAME").is_ok_and(|v| !v.is_empty())
            || std::env::var("OTEL_RESOURCE_ATTRIBUTES").is_ok_and(|v| v.contains("service.name="));
        if !named {
            // The SDK's default is `unknown_service`.
            resource = resource.with_service_name("zonoplan");
        }
        Ok(SdkTracerProvider::builder()
            .with_span_processor(processor)
            .with_resource(resource.build())
            .build())
    }
}

/// The process's tracer provider, flushed at exit.
#[derive(Debug)]
pub struct Tracing {
    provider: Option<SdkTracerProvider>,
}

impl Tracing {
    /// Exports what is queued and stops the exporter, within `timeout` (what is left of the
    /// shutdown timeout): a collector that does not answer costs the spans, not the exit.
    /// Blocking; call it outside the runtime's tasks while the runtime still runs.
    pub fn shutdown(self, timeout: Duration) {
        let Some(provider) = self.provider else {
            return;
        };
        EXPORTING.store(false, Ordering::Relaxed);
        match provider.shutdown_with_timeout(timeout) {
            // The SDK's Ok says the exporter stopped in time, not that every span arrived:
            // the drops are the counter's.
            Ok(()) => tracing::info!(
                spans_dropped = SPANS_DROPPED.get(),
                "trace export stopped, queue flushed"
            ),
            Err(e) => {
                let timeout_ms = timeout.as_millis() as u64;
                tracing::warn!(error = %e, timeout_ms, "traces not flushed");
            }
        }
    }
}

/// The SDK's batch processor behind a queue bound that this side counts: the processor
/// drops spans at a full queue without telling anyone, so spans are admitted here only
/// while fewer than `capacity` are queued or being exported, and the rest are counted in
/// [`SPANS_DROPPED`]. Never blocks: a full queue costs the span, not the request.
#[derive(Debug)]
struct BoundedProcessor<P> {
    inner: P,
    /// Spans handed to `inner` and not yet through an export ([`CountingExporter`]).
    queued: Arc<AtomicUsize>,
    capacity: usize,
}

impl<P: SpanProcessor> SpanProcessor for BoundedProcessor<P> {
    fn on_start(&self, span: &mut opentelemetry_sdk::trace::Span, cx: &opentelemetry::Context) {
        self.inner.on_start(span, cx);
    }

    fn on_end(&self, span: SpanData) {
        if !span.span_context.is_sampled() {
            return;
        }
        if self.queued.fetch_add(1, Ordering::AcqRel) >= self.capacity {
            self.queued.fetch_sub(1, Ordering::AcqRel);
            SPANS_DROPPED.inc();
            return;
        }
        self.inner.on_end(span);
    }

    fn force_flush(&self) -> OTelSdkResult {
        self.inner.force_flush()
    }

    fn shutdown_with_timeout(&self, timeout: Duration) -> OTelSdkResult {
        self.inner.shutdown_with_timeout(timeout)
    }

    fn set_resource(&mut self, resource: &opentelemetry_sdk::Resource) {
        self.inner.set_resource(resource);
    }
}

/// The OTLP exporter, counting the spans of every batch it could not deliver (after the
/// exporter's own retries) and releasing their places in [`BoundedProcessor`]'s queue.
#[derive(Debug)]
struct CountingExporter<E> {
    inner: E,
    queued: Arc<AtomicUsize>,
}

impl<E: SpanExporter> SpanExporter for CountingExporter<E> {
    async fn export(&self, batch: Vec<SpanData>) -> OTelSdkResult {
        let n = batch.len();
        let out = self.inner.export(batch).await;
        self.queued.fetch_sub(n, Ordering::AcqRel);
        if out.is_err() {
            SPANS_DROPPED.inc_by(n as u64);
        }
        out
    }

    fn shutdown_with_timeout(&self, timeout: Duration) -> OTelSdkResult {
        self.inner.shutdown_with_timeout(timeout)
    }

    fn force_flush(&self) -> OTelSdkResult {
        self.inner.force_flush()
    }

    fn set_resource(&mut self, resource: &opentelemetry_sdk::Resource) {
        self.inner.set_resource(resource);
    }
}

/// Reads W3C trace context from request headers (REST headers, gRPC metadata alike).
struct HeaderExtractor<'a>(&'a http::HeaderMap);

impl Extractor for HeaderExtractor<'_> {
    fn get(&self, key: &str) -> Option<&str> {
        self.0.get(key).and_then(|v| v.to_str().ok())
    }

    fn keys(&self) -> Vec<&str> {
        self.0.keys().map(http::HeaderName::as_str).collect()
    }
}

/// The caller's trace context from `traceparent` and `tracestate`: a valid `traceparent`
/// makes the request's span its child (the state kept as it came); a missing or malformed
/// one yields an empty context, so the request starts a trace of its own.
pub fn remote_context(headers: &http::HeaderMap) -> opentelemetry::Context {
    TraceContextPropagator::new().extract(&HeaderExtractor(headers))
}

/// Makes `span` (a request's, not yet entered) a child of the caller's span, when traces are
/// exported; a no-op otherwise, so requests pay nothing for it.
pub fn adopt_remote_parent(span: &tracing::Span, headers: &http::HeaderMap) {
    if exporting() {
        let _ = span.set_parent(remote_context(headers));
    }
}

/// The REST header and gRPC metadata key of a request's ID.
pub const REQUEST_ID_HEADER: &str = "x-request-id";
/// The longest incoming request ID that is honoured.
pub const MAX_REQUEST_ID_LEN: usize = 128;

/// Whether a caller's request ID is honoured: 1 to 128 visible ASCII characters (0x21 to
/// 0x7E), so it is safe in a header, a log line and a JSON string as it stands.
pub fn is_valid_request_id(id: &[u8]) -> bool {
    (1..=MAX_REQUEST_ID_LEN).contains(&id.len()) && id.iter().all(|b| (0x21..=0x7e).contains(b))
}

/// A fresh request ID: 128 random bits as 32 lowercase hex digits.
pub fn new_request_id() -> String {
    format!("{:032x}", rand::random::<u128>())
}

/// The request's ID: the caller's `x-request-id` when there is exactly one and it is valid
/// ([`is_valid_request_id`]), else a fresh one. A bad ID is replaced, never echoed.
pub fn request_id(headers: &http::HeaderMap) -> http::HeaderValue {
    let mut given = headers.get_all(REQUEST_ID_HEADER).iter();
    match (given.next(), given.next()) {
        (Some(v), None) if is_valid_request_id(v.as_bytes()) => v.clone(),
        _ => http::HeaderValue::try_from(new_request_id()).expect("hex digits are a header value"),
    }
}

/// Request latency buckets (s): 50 µs .. 30 s, dense where plan requests fall.
const LATENCY_BUCKETS: &[f64] = &[
    0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0,
    2.5, 5.0, 10.0, 30.0,
];
/// QP solver iterations per plan step.
const ITERATION_BUCKETS: &[f64] = &[
    2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 30.0, 50.0, 100.0,
];

/// Every metric the service exports.
#[derive(Clone)]
pub struct Metrics {
    registry: Registry,
    pub http_requests: IntCounterVec,
    pub http_duration: HistogramVec,
    pub grpc_requests: IntCounterVec,
    pub grpc_duration: HistogramVec,
    pub plan_compute: Histogram,
    pub solver_iterations: Histogram,
    pub solver_status: IntCounterVec,
    pub qp_solves: IntCounterVec,
    pub qp_fallbacks: IntCounterVec,
    pub shed: IntCounterVec,
    pub deadline_exceeded: IntCounterVec,
    pub in_flight: IntGauge,
    pub session_steps: IntCounterVec,
    pub uncertified_steps: IntCounterVec,
    pub stream_write_timeouts: IntCounterVec,
    pub connections_open: IntGaugeVec,
    pub connections_refused: IntCounterVec,
    pub connections_closed: IntCounterVec,
}

impl Metrics {
    /// # Panics
    /// Never with these static names and buckets (registration only fails on duplicates).
    pub fn new() -> Self {
        let registry = Registry::new();
        let counter = |name: &str, help: &str, labels: &[&str]| {
            let c = IntCounterVec::new(Opts::new(name, help), labels).expect("valid metric");
            registry
                .register(Box::new(c.clone()))
                .expect("unique metric");
            c
        };
        let histogram = |name: &str, help: &str, labels: &[&str], buckets: &[f64]| {
            let h = HistogramVec::new(
                HistogramOpts::new(name, help).buckets(buckets.to_vec()),
                labels,
            )
            .expect("valid metric");
            registry
                .register(Box::new(h.clone()))
                .expect("unique metric");
            h
        };
        let http_requests = counter(
            "zonoplan_http_requests_total",
            "HTTP requests by matched route and status.",
            &["route", "method", "status"],
        );
        let http_duration = histogram(
            "zonoplan_http_request_duration_seconds",
            "HTTP request latency by matched route and method.",
            &["route", "method"],
            LATENCY_BUCKETS,
        );
        let grpc_requests = counter(
            "zonoplan_grpc_requests_total",
            "gRPC requests by method and status code.",
            &["method", "code"],
        );
        let grpc_duration = histogram(
            "zonoplan_grpc_request_duration_seconds",
            "gRPC request latency by method.",
            &["method"],
            LATENCY_BUCKETS,
        );
        let plan_compute = histogram(
            "zonoplan_plan_compute_duration_seconds",
            "Compute time of one plan step (Algorithm 1 + QP).",
            &[],
            LATENCY_BUCKETS,
        )
        .with_label_values(&[] as &[&str]);
        let solver_iterations = histogram(
            "zonoplan_solver_iterations",
            "QP solver iterations (Clarabel interior-point or active-set) per plan step.",
            &[],
            ITERATION_BUCKETS,
        )
        .with_label_values(&[] as &[&str]);
        let solver_status = counter(
            "zonoplan_solver_outcomes_total",
            "QP outcomes.",
            &["status"],
        );
        // `solver` takes only the fixed names of `QpSolverKind::CONCRETE`, never input.
        let qp_solves = counter(
            "zonoplan_qp_solves_total",
            "QPs solved, by the solver that produced the outcome (fallbacks under clarabel).",
            &["solver"],
        );
        for kind in QpSolverKind::CONCRETE {
            qp_solves.with_label_values(&[kind.as_str()]);
        }
        // `solver` is the one that failed (Clarabel then solved): active_set or riccati.
        let qp_fallbacks = counter(
            "zonoplan_qp_fallbacks_total",
            "Active-set or Riccati QP solves that failed numerically and were solved by Clarabel instead, by the solver that failed.",
            &["solver"],
        );
        for kind in [QpSolverKind::ActiveSet, QpSolverKind::Riccati] {
            qp_fallbacks.with_label_values(&[kind.as_str()]);
        }
        let shed = counter(
            "zonoplan_requests_shed_total",
            "Requests refused at the concurrency limit.",
            &["transport"],
        );
        let deadline_exceeded = counter(
            "zonoplan_requests_deadline_exceeded_total",
            "Requests whose compute budget or client deadline ran out (waiting for a slot or computing).",
            &["transport"],
        );
        let session_steps = counter(
            "zonoplan_session_steps_total",
            "Closed-loop steps simulated.",
            &["transport"],
        );
        let uncertified_steps = counter(
            "zonoplan_uncertified_steps_total",
            "Closed-loop steps whose applied input had no certificate (u* applied after an infeasible step, no certified plan tail or stop).",
            &["transport"],
        );
        let stream_write_timeouts = counter(
            "zonoplan_stream_write_timeouts_total",
            "Session streams ended because the reader took no data within the write timeout.",
            &["transport"],
        );
        let connections_refused = counter(
            "zonoplan_connections_refused_total",
            "Connections closed at once because the listener was at its connection cap.",
            &["listener"],
        );
        let connections_closed = counter(
            "zonoplan_connections_closed_total",
            "Connections closed by a timeout (read_timeout, idle_timeout, write_timeout).",
            &["listener", "reason"],
        );
        let connections_open = IntGaugeVec::new(
            Opts::new(
                "zonoplan_connections_open",
                "Open connections per listener.",
            ),
            &["listener"],
        )
        .expect("valid metric");
        registry
            .register(Box::new(connections_open.clone()))
            .expect("unique metric");
        // Present from the start, so a dashboard (and an alert's ratio) sees 0 rather than
        // nothing. The listener and transport names are the same two words.
        for listener in ["http", "grpc"] {
            connections_open.with_label_values(&[listener]).set(0);
            connections_refused.with_label_values(&[listener]);
            // A dashboard alerting on uncertified steps sees 0 rather than nothing.
            uncertified_steps.with_label_values(&[listener]);
            for reason in crate::net::CLOSE_REASONS {
                connections_closed.with_label_values(&[listener, reason]);
            }
            shed.with_label_values(&[listener]);
            deadline_exceeded.with_label_values(&[listener]);
            session_steps.with_label_values(&[listener]);
            stream_write_timeouts.with_label_values(&[listener]);
        }
        let in_flight = IntGauge::new(
            "zonoplan_requests_in_flight",
            "Requests admitted and not yet finished.",
        )
        .expect("valid metric");
        registry
            .register(Box::new(in_flight.clone()))
            .expect("unique metric");
        // The process's exporter drops, the same counter in every registry (a test's servers
        // each have one); at 0 from the start, traced or not.
        registry
            .register(Box::new(SPANS_DROPPED.clone()))
            .expect("unique metric");
        #[cfg(target_os = "linux")]
        {
            let _ = registry.register(Box::new(
                prometheus::process_collector::ProcessCollector::for_self(),
            ));
        }
        Self {
            registry,
            http_requests,
            http_duration,
            grpc_requests,
            grpc_duration,
            plan_compute,
            solver_iterations,
            solver_status,
            qp_solves,
            qp_fallbacks,
            shed,
            deadline_exceeded,
            in_flight,
            session_steps,
            uncertified_steps,
            stream_write_timeouts,
            connections_open,
            connections_refused,
            connections_closed,
        }
    }

    /// Records one QP: its iterations and outcome.
    pub fn observe_qp(&self, iterations: u32, status: &str) {
        self.solver_iterations.observe(f64::from(iterations));
        self.solver_status.with_label_values(&[status]).inc();
    }

    /// Records the QPs of one plan step by solver, and the fallbacks among them.
    pub fn observe_qp_counts(&self, counts: &QpCounts) {
        for kind in QpSolverKind::CONCRETE {
            let n = counts.by(kind);
            if n > 0 {
                self.qp_solves.with_label_values(&[kind.as_str()]).inc_by(n);
            }
        }
        let riccati = counts.riccati_fallbacks.min(counts.fallbacks);
        for (kind, n) in [
            (QpSolverKind::ActiveSet, counts.fallbacks - riccati),
            (QpSolverKind::Riccati, riccati),
        ] {
            if n > 0 {
                self.qp_fallbacks
                    .with_label_values(&[kind.as_str()])
                    .inc_by(n);
            }
        }
    }

    /// The Prometheus text exposition format 0.0.4.
    pub fn encode(&self) -> String {
        let mut buf = Vec::new();
        let _ = TextEncoder::new().encode(&self.registry.gather(), &mut buf);
        String::from_utf8(buf).unwrap_or_default()
    }
}

impl Default for Metrics {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn request_ids_are_honoured_only_when_visible_ascii_and_short() {
        let with = |values: &[&[u8]]| {
            let mut h = http::HeaderMap::new();
            for v in values {
                h.append(REQUEST_ID_HEADER, http::HeaderValue::from_bytes(v).unwrap());
            }
            request_id(&h)
        };
        assert_eq!(with(&[b"abc-123_XYZ.~!"]), "abc-123_XYZ.~!");
        let max = "a".repeat(MAX_REQUEST_ID_LEN);
        assert_eq!(with(&[max.as_bytes()]), max.as_str());
        let fresh = |v: http::HeaderValue| {
            let s = v.to_str().unwrap().to_string();
            assert_eq!(s.len(), 32, "{s}");
            assert!(s.bytes().all(|b| b.is_ascii_hexdigit()), "{s}");
            s
        };
        let long = "a".repeat(MAX_REQUEST_ID_LEN + 1);
        for bad in [
            &b""[..],
            b"has space",
            b"tab\there",
            b"caf\xc3\xa9",
            long.as_bytes(),
        ] {
            assert_ne!(fresh(with(&[bad])).as_bytes(), bad);
        }
        // Two IDs: neither is trusted.
        fresh(with(&[b"one", b"two"]));
        fresh(with(&[]));
        assert_ne!(new_request_id(), new_request_id());
    }

    use opentelemetry::trace::{SpanId, TraceContextExt, TraceId};
    use std::sync::Mutex;

    /// Keeps what it is given (the tests' exporter).
    #[derive(Debug, Clone, Default)]
    struct Collect {
        spans: Arc<Mutex<Vec<SpanData>>>,
        fail: bool,
    }

    impl SpanExporter for Collect {
        async fn export(&self, batch: Vec<SpanData>) -> OTelSdkResult {
            if self.fail {
                return Err(opentelemetry_sdk::error::OTelSdkError::InternalFailure(
                    "collector down".into(),
                ));
            }
            self.spans.lock().unwrap().extend(batch);
            Ok(())
        }
    }

    fn headers(pairs: &[(&str, &str)]) -> http::HeaderMap {
        let mut h = http::HeaderMap::new();
        for (k, v) in pairs {
            h.insert(
                http::HeaderName::from_bytes(k.as_bytes()).unwrap(),
                http::HeaderValue::from_str(v).unwrap(),
            );
        }
        h
    }

    const TRACE: &str = "4bf92f3577b34da6a3ce929d0e0e4736";
    const CALLER: &str = "00f067aa0ba902b7";

    #[test]
    fn a_valid_traceparent_is_the_remote_parent_with_its_tracestate() {
        let cx = remote_context(&headers(&[
            ("traceparent", &format!("00-{TRACE}-{CALLER}-01")),
            ("tracestate", "vendor=opaque,other=1"),
        ]));
        let sc = cx.span().span_context().clone();
        assert!(sc.is_valid() && sc.is_remote() && sc.is_sampled());
        assert_eq!(sc.trace_id(), TraceId::from_hex(TRACE).unwrap());
        assert_eq!(sc.span_id(), SpanId::from_hex(CALLER).unwrap());
        assert_eq!(sc.trace_state().header(), "vendor=opaque,other=1");
        // Not sampled by the caller: the flag is kept, for a parent-based sampler.
        let cx = remote_context(&headers(&[(
            "traceparent",
            &format!("00-{TRACE}-{CALLER}-00"),
        )]));
        assert!(cx.span().span_context().is_valid());
        assert!(!cx.span().span_context().is_sampled());
    }

    #[test]
    fn a_missing_or_malformed_traceparent_gives_no_parent() {
        for bad in [
            String::new(),
            "garbage".into(),
            format!("00-{TRACE}-{CALLER}"),
            format!("00-{}-{CALLER}-01", "0".repeat(32)),
            format!("00-{TRACE}-{}-01", "0".repeat(16)),
            format!("00-{}-{CALLER}-01", TRACE.to_uppercase()),
            format!("ff-{TRACE}-{CALLER}-01"),
        ] {
            let h = if bad.is_empty() {
                headers(&[("tracestate", "vendor=opaque")])
            } else {
                headers(&[("traceparent", &bad), ("tracestate", "vendor=opaque")])
            };
            let cx = remote_context(&h);
            assert!(!cx.span().span_context().is_valid(), "{bad:?} was accepted");
        }
    }

    /// The request span as the transports make it, under a real SDK pipeline: a child of
    /// the caller with the caller's tracestate, or the root of a new trace.
    #[test]
    fn the_request_span_joins_the_callers_trace_or_starts_one() {
        use tracing_subscriber::layer::SubscriberExt;
        let collect = Collect::default();
        let provider = SdkTracerProvider::builder()
            .with_simple_exporter(collect.clone())
            .build();
        let subscriber = tracing_subscriber::registry()
            .with(tracing_opentelemetry::layer().with_tracer(provider.tracer("test")));
        tracing::subscriber::with_default(subscriber, || {
            for (name, h) in [
                (
                    "joined",
                    headers(&[
                        ("traceparent", &format!("00-{TRACE}-{CALLER}-01")),
                        ("tracestate", "vendor=opaque"),
                    ]),
                ),
                ("malformed", headers(&[("traceparent", "00-xyz-01")])),
            ] {
                let span = tracing::info_span!("http", otel.name = name, request_id = "r-1");
                let _ = span.set_parent(remote_context(&h));
                span.in_scope(|| tracing::info_span!("compute").in_scope(|| {}));
            }
        });
        let spans = collect.spans.lock().unwrap().clone();
        let by = |name: &str| spans.iter().find(|s| s.name == name).unwrap().clone();
        let joined = by("joined");
        assert_eq!(
            joined.span_context.trace_id(),
            TraceId::from_hex(TRACE).unwrap()
        );
        assert_eq!(joined.parent_span_id, SpanId::from_hex(CALLER).unwrap());
        assert_eq!(joined.span_context.trace_state().header(), "vendor=opaque");
        assert!(joined
            .attributes
            .iter()
            .any(|kv| kv.key.as_str() == "request_id" && kv.value.as_str() == "r-1"));
        let fresh = by("malformed");
        assert_ne!(fresh.span_context.trace_id(), TraceId::INVALID);
        assert_ne!(
            fresh.span_context.trace_id(),
            TraceId::from_hex(TRACE).unwrap()
        );
        assert_eq!(fresh.parent_span_id, SpanId::INVALID);
        // The children are beneath their request spans.
        let children: Vec<_> = spans.iter().filter(|s| s.name == "compute").collect();
        assert_eq!(children.len(), 2);
        for c in children {
            assert!(
                [joined.span_context.span_id(), fresh.span_context.span_id()]
                    .contains(&c.parent_span_id)
            );
        }
    }

    #[test]
    fn the_environment_turns_export_on_only_with_an_endpoint() {
        let with = |vars: &[(&str, &str)]| {
            let vars: Vec<(String, String)> = vars
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            OtlpSettings::from_vars(|name| {
                vars.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone())
            })
        };
        assert_eq!(with(&[]), Ok(None));
        assert_eq!(with(&[("OTEL_TRACES_SAMPLER", "always_on")]), Ok(None));
        let on = Ok(Some(OtlpSettings {
            max_queue_size: DEFAULT_MAX_QUEUE_SIZE,
        }));
        assert_eq!(
            with(&[("OTEL_EXPORTER_OTLP_ENDPOINT", "http://c:4317")]),
            on
        );
        assert_eq!(
            with(&[("OTEL_EXPORTER_OTLP_TRACES_ENDPOINT", "http://c:4317")]),
            on
        );
        for off in [
            ("OTEL_SDK_DISABLED", "true"),
            ("OTEL_TRACES_EXPORTER", "none"),
        ] {
            assert_eq!(
                with(&[("OTEL_EXPORTER_OTLP_ENDPOINT", "http://c:4317"), off]),
                Ok(None)
            );
        }
        assert_eq!(
            with(&[
                ("OTEL_EXPORTER_OTLP_ENDPOINT", "http://c:4317"),
                ("OTEL_BSP_MAX_QUEUE_SIZE", "16")
            ]),
            Ok(Some(OtlpSettings { max_queue_size: 16 }))
        );
        for bad in ["0", "-1", "many"] {
            assert!(with(&[
                ("OTEL_EXPORTER_OTLP_ENDPOINT", "http://c:4317"),
                ("OTEL_BSP_MAX_QUEUE_SIZE", bad)
            ])
            .is_err());
        }
    }

    /// A queue that nobody drains (a collector that hangs) and one whose exports fail: both
    /// cost spans, counted, and never block the caller.
    #[test]
    fn spans_over_the_queue_bound_or_in_a_failed_export_are_counted() {
        // Holds every span it is given, as a batch processor waiting on a stuck export.
        #[derive(Debug, Default)]
        struct Stuck(Mutex<Vec<SpanData>>);
        impl SpanProcessor for Stuck {
            fn on_start(&self, _: &mut opentelemetry_sdk::trace::Span, _: &opentelemetry::Context) {
            }
            fn on_end(&self, span: SpanData) {
                self.0.lock().unwrap().push(span);
            }
            fn force_flush(&self) -> OTelSdkResult {
                Ok(())
            }
            fn shutdown_with_timeout(&self, _: Duration) -> OTelSdkResult {
                Ok(())
            }
        }
        let queued = Arc::new(AtomicUsize::new(0));
        let stuck = Arc::new(BoundedProcessor {
            inner: Stuck::default(),
            queued: queued.clone(),
            capacity: 3,
        });
        let provider = SdkTracerProvider::builder()
            .with_span_processor(ArcProcessor(stuck.clone()))
            .build();
        let before = SPANS_DROPPED.get();
        let tracer = provider.tracer("test");
        for _ in 0..5 {
            opentelemetry::trace::Tracer::start(&tracer, "s");
        }
        assert_eq!(stuck.inner.0.lock().unwrap().len(), 3);
        assert_eq!(queued.load(Ordering::SeqCst), 3);
        assert!(SPANS_DROPPED.get() - before >= 2);

        // A failed export releases its places in the queue and counts its spans.
        let failing = CountingExporter {
            inner: Collect {
                fail: true,
                ..Collect::default()
            },
            queued: queued.clone(),
        };
        let batch = stuck.inner.0.lock().unwrap().split_off(0);
        let before = SPANS_DROPPED.get();
        assert!(futures_executor_block_on(failing.export(batch)).is_err());
        assert_eq!(queued.load(Ordering::SeqCst), 0);
        assert!(SPANS_DROPPED.get() - before >= 3);
    }

    /// A processor shared with the test, so it can look inside.
    #[derive(Debug)]
    struct ArcProcessor<P>(Arc<P>);
    impl<P: SpanProcessor> SpanProcessor for ArcProcessor<P> {
        fn on_start(&self, s: &mut opentelemetry_sdk::trace::Span, cx: &opentelemetry::Context) {
            self.0.on_start(s, cx);
        }
        fn on_end(&self, span: SpanData) {
            self.0.on_end(span);
        }
        fn force_flush(&self) -> OTelSdkResult {
            self.0.force_flush()
        }
        fn shutdown_with_timeout(&self, t: Duration) -> OTelSdkResult {
            self.0.shutdown_with_timeout(t)
        }
    }

    fn futures_executor_block_on<F: std::future::Future>(f: F) -> F::Output {
        tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap()
            .block_on(f)
    }

    #[test]
    fn qp_counts_land_in_their_counters() {
        let m = Metrics::new();
        let text = m.encode();
        // Present at 0 before any plan, so a dashboard sees 0 rather than nothing.
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"clarabel\"} 0"));
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"active_set\"} 0"));
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"riccati\"} 0"));
        assert!(text.contains("zonoplan_qp_fallbacks_total{solver=\"active_set\"} 0"));
        assert!(text.contains("zonoplan_qp_fallbacks_total{solver=\"riccati\"} 0"));
        // So are the labelled counters the dashboard and the alerts read.
        for sample in [
            "zonoplan_requests_shed_total{transport=\"grpc\"} 0",
            "zonoplan_requests_deadline_exceeded_total{transport=\"http\"} 0",
            "zonoplan_session_steps_total{transport=\"grpc\"} 0",
            "zonoplan_stream_write_timeouts_total{transport=\"http\"} 0",
            "zonoplan_connections_closed_total{listener=\"grpc\",reason=\"write_timeout\"} 0",
        ] {
            assert!(text.contains(sample), "missing {sample}");
        }
        // Exported from the start, traced or not (its value is the process's, shared with
        // the other tests).
        assert!(text.contains("\nzonoplan_trace_spans_dropped_total "));
        m.observe_qp_counts(&QpCounts {
            clarabel: 2,
            active_set: 5,
            riccati: 3,
            fallbacks: 3,
            riccati_fallbacks: 1,
            polish_refused: 0,
        });
        let text = m.encode();
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"clarabel\"} 2"));
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"active_set\"} 5"));
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"riccati\"} 3"));
        assert!(text.contains("zonoplan_qp_fallbacks_total{solver=\"active_set\"} 2"));
        assert!(text.contains("zonoplan_qp_fallbacks_total{solver=\"riccati\"} 1"));
    }
}
