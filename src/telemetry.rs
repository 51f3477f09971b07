//! Tracing (text or JSON logs) and the Prometheus metrics of the service. Names carry their
//! units; labels are low-cardinality (matched route, method, status).

use prometheus::{
    Encoder, Histogram, HistogramOpts, HistogramVec, IntCounter, IntCounterVec, IntGauge,
    IntGaugeVec, Opts, Registry, TextEncoder,
};

use crate::core::config::QpSolverKind;
use crate::core::planner::QpCounts;
use tracing_subscriber::EnvFilter;

/// Log output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    Text,
    Json,
}

/// Installs the global subscriber (RUST_LOG filters; default `info`). A second call is a
/// no-op, so tests may start several servers.
pub fn init_tracing(format: LogFormat) {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    // Colour codes only on a terminal, never in files or log collectors.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(ansi)
        .with_writer(std::io::stderr);
    let _ = match format {
        LogFormat::Text => builder.try_init(),
        LogFormat::Json => builder
            .json()
            .flatten_event(true)
            .with_current_span(true)
            .try_init(),
    };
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
    pub qp_fallbacks: IntCounter,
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
        let qp_fallbacks = counter(
            "zonoplan_qp_fallbacks_total",
            "Active-set or Riccati QP solves that failed numerically and were solved by Clarabel instead.",
            &[],
        )
        .with_label_values(&[] as &[&str]);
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
        self.qp_fallbacks.inc_by(counts.fallbacks);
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

    #[test]
    fn qp_counts_land_in_their_counters() {
        let m = Metrics::new();
        let text = m.encode();
        // Present at 0 before any plan, so a dashboard sees 0 rather than nothing.
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"clarabel\"} 0"));
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"active_set\"} 0"));
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"riccati\"} 0"));
        assert!(text.contains("zonoplan_qp_fallbacks_total 0"));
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
        m.observe_qp_counts(&QpCounts {
            clarabel: 2,
            active_set: 5,
            riccati: 3,
            fallbacks: 1,
            polish_refused: 0,
        });
        let text = m.encode();
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"clarabel\"} 2"));
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"active_set\"} 5"));
        assert!(text.contains("zonoplan_qp_solves_total{solver=\"riccati\"} 3"));
        assert!(text.contains("zonoplan_qp_fallbacks_total 1"));
    }
}
