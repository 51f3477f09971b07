//! Counting outcomes and latencies, and the end-of-run report (text and JSON).

use std::collections::BTreeMap;
use std::fmt::Write;
use std::time::Duration;

use super::client::Outcome;

/// Sub-buckets per power of two: quantiles within 1/64 ≈ 1.6 % of the true value; values
/// below 128 µs are exact. Memory is fixed (≈ 30 kB), however long the run.
const SUB_BITS: u32 = 6;
const SUB: usize = 1 << SUB_BITS;
const LINEAR: u64 = 1 << (SUB_BITS + 1);
const BUCKETS: usize = LINEAR as usize + (64 - SUB_BITS as usize - 1) * SUB;

/// A log-linear latency histogram in microseconds.
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: Vec<u64>,
    count: u64,
    sum: u128,
    min: u64,
    max: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self {
            counts: vec![0; BUCKETS],
            count: 0,
            sum: 0,
            min: u64::MAX,
            max: 0,
        }
    }
}

fn index(v: u64) -> usize {
    if v < LINEAR {
        v as usize
    } else {
        let e = 63 - v.leading_zeros(); // ≥ SUB_BITS + 1
        let sub = (v >> (e - SUB_BITS)) as usize - SUB;
        LINEAR as usize + (e - SUB_BITS - 1) as usize * SUB + sub
    }
}

/// The largest value that falls in bucket `i`.
fn upper(i: usize) -> u64 {
    if i < LINEAR as usize {
        i as u64
    } else {
        let k = i - LINEAR as usize;
        let e = (k / SUB) as u32 + SUB_BITS + 1;
        let shift = e - SUB_BITS;
        let edge = ((SUB + k % SUB + 1) as u128) << shift;
        u64::try_from(edge - 1).unwrap_or(u64::MAX)
    }
}

impl Histogram {
    pub fn record(&mut self, us: u64) {
        let i = index(us).min(BUCKETS - 1);
        self.counts[i] += 1;
        self.count += 1;
        self.sum += u128::from(us);
        self.min = self.min.min(us);
        self.max = self.max.max(us);
    }

    pub fn merge(&mut self, other: &Histogram) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
        self.count += other.count;
        self.sum += other.sum;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max(&self) -> u64 {
        self.max
    }

    /// The q-quantile (0 < q ≤ 1), as the upper edge of its bucket capped by the maximum;
    /// 0 when empty.
    pub fn quantile(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return upper(i).clamp(self.min, self.max);
            }
        }
        self.max
    }

    pub fn mean(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum as f64 / self.count as f64
        }
    }

    fn summary(&self) -> LatencySummary {
        LatencySummary {
            count: self.count,
            p50_us: self.quantile(0.50),
            p90_us: self.quantile(0.90),
            p99_us: self.quantile(0.99),
            max_us: self.max,
            mean_us: self.mean(),
        }
    }
}

/// Replies by status and failures by kind, each with the first detail seen.
#[derive(Debug, Clone, Default)]
pub struct Outcomes {
    pub statuses: BTreeMap<String, u64>,
    /// The first detail seen of each status other than 200 / OK.
    pub status_samples: BTreeMap<String, String>,
    pub errors: BTreeMap<String, u64>,
    /// The first message seen of each error kind.
    pub error_samples: BTreeMap<String, String>,
}

impl Outcomes {
    fn merge(&mut self, other: Outcomes) {
        for (k, v) in other.statuses {
            *self.statuses.entry(k).or_default() += v;
        }
        for (k, v) in other.status_samples {
            self.status_samples.entry(k).or_insert(v);
        }
        for (k, v) in other.errors {
            *self.errors.entry(k).or_default() += v;
        }
        for (k, v) in other.error_samples {
            self.error_samples.entry(k).or_insert(v);
        }
    }
}

/// Outcomes of the requests sent so far (one per worker, merged at the end).
#[derive(Debug, Clone, Default)]
pub struct Tally {
    pub outcomes: Outcomes,
    /// Every response, whatever its status.
    pub all: Histogram,
    /// 200 / OK responses only.
    pub ok: Histogram,
}

impl Tally {
    pub fn record(&mut self, outcome: Outcome, latency: Duration) {
        let us = u64::try_from(latency.as_micros()).unwrap_or(u64::MAX);
        match outcome {
            Outcome::Status { name, ok, detail } => {
                let o = &mut self.outcomes;
                if let Some(detail) = detail {
                    o.status_samples.entry(name.clone()).or_insert(detail);
                }
                *o.statuses.entry(name).or_default() += 1;
                self.all.record(us);
                if ok {
                    self.ok.record(us);
                }
            }
            Outcome::Error { kind, detail } => {
                let o = &mut self.outcomes;
                *o.errors.entry(kind.to_string()).or_default() += 1;
                o.error_samples.entry(kind.to_string()).or_insert(detail);
            }
        }
    }

    pub fn merge(&mut self, other: Tally) {
        self.outcomes.merge(other.outcomes);
        self.all.merge(&other.all);
        self.ok.merge(&other.ok);
    }
}

/// Latency quantiles in microseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatencySummary {
    pub count: u64,
    pub p50_us: u64,
    pub p90_us: u64,
    pub p99_us: u64,
    pub max_us: u64,
    pub mean_us: f64,
}

/// What one run did.
#[derive(Debug, Clone)]
pub struct Report {
    pub head: ReportHead,
    pub outcomes: Outcomes,
    pub latency: LatencySummary,
    pub latency_ok: LatencySummary,
}

impl Report {
    pub(super) fn new(head: ReportHead, tally: Tally) -> Self {
        Self {
            head,
            latency: tally.all.summary(),
            latency_ok: tally.ok.summary(),
            outcomes: tally.outcomes,
        }
    }

    /// Replies received (any status).
    pub fn responses(&self) -> u64 {
        self.outcomes.statuses.values().sum()
    }

    /// 200 / OK replies.
    pub fn ok(&self) -> u64 {
        self.latency_ok.count
    }

    pub fn error_count(&self) -> u64 {
        self.outcomes.errors.values().sum()
    }

    fn per_second(&self, n: u64) -> f64 {
        let s = self.head.elapsed.as_secs_f64();
        if s > 0.0 {
            n as f64 / s
        } else {
            0.0
        }
    }

    /// Replies per second over the run.
    pub fn achieved_rps(&self) -> f64 {
        self.per_second(self.responses())
    }

    /// 200 / OK replies per second over the run.
    pub fn ok_rps(&self) -> f64 {
        self.per_second(self.ok())
    }

    fn mode(&self) -> String {
        if self.head.rate > 0.0 {
            format!(
                "open loop at {} req/s, at most {} in flight",
                self.head.rate, self.head.concurrency
            )
        } else {
            format!(
                "closed loop, {} workers back to back",
                self.head.concurrency
            )
        }
    }

    /// The human-readable report.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let limit = self
            .head
            .requests_limit
            .map_or(String::new(), |n| format!(" or {n} requests"));
        let _ = writeln!(
            s,
            "zonoplan loadtest: {} ({}), {}, for {} s{limit}, timeout {} ms{}",
            self.head.target,
            self.head.protocol,
            self.mode(),
            self.head.duration.as_secs_f64(),
            self.head.timeout.as_millis(),
            if self.head.interrupted {
                " (interrupted)"
            } else {
                ""
            }
        );
        let _ = writeln!(
            s,
            "  sent        {} in {:.3} s; dropped (client saturated) {}",
            self.head.sent,
            self.head.elapsed.as_secs_f64(),
            self.head.dropped
        );
        let _ = writeln!(
            s,
            "  achieved    {:.1} replies/s, {:.1} OK/s",
            self.achieved_rps(),
            self.ok_rps()
        );
        let statuses = if self.outcomes.statuses.is_empty() {
            "none".into()
        } else {
            join(&self.outcomes.statuses)
        };
        let _ = writeln!(s, "  statuses    {statuses}");
        for (name, sample) in &self.outcomes.status_samples {
            let _ = writeln!(s, "    first {name}: {sample}");
        }
        if self.outcomes.errors.is_empty() {
            let _ = writeln!(s, "  errors      none");
        } else {
            let _ = writeln!(s, "  errors      {}", join(&self.outcomes.errors));
            for (kind, sample) in &self.outcomes.error_samples {
                let _ = writeln!(s, "    first {kind}: {sample}");
            }
        }
        let line = |s: &mut String, label: &str, l: &LatencySummary| {
            if l.count == 0 {
                let _ = writeln!(s, "  {label:<11} - (no replies)");
                return;
            }
            let _ = writeln!(
                s,
                "  {label:<11} p50 {}  p90 {}  p99 {}  max {}  mean {}  (n = {})",
                ms(l.p50_us as f64),
                ms(l.p90_us as f64),
                ms(l.p99_us as f64),
                ms(l.max_us as f64),
                ms(l.mean_us),
                l.count
            );
        };
        if self.latency.count == self.latency_ok.count {
            line(&mut s, "latency", &self.latency);
        } else {
            line(&mut s, "latency all", &self.latency);
            line(&mut s, "latency OK", &self.latency_ok);
        }
        s
    }

    /// The same figures as JSON.
    pub fn json(&self) -> serde_json::Value {
        let lat = |l: &LatencySummary| {
            serde_json::json!({
                "count": l.count, "p50": l.p50_us, "p90": l.p90_us, "p99": l.p99_us,
                "max": l.max_us, "mean": l.mean_us,
            })
        };
        serde_json::json!({
            "target": self.head.target,
            "protocol": self.head.protocol,
            "mode": if self.head.rate > 0.0 { "open" } else { "closed" },
            "rate": self.head.rate,
            "concurrency": self.head.concurrency,
            "duration_s": self.head.duration.as_secs_f64(),
            "requests_limit": self.head.requests_limit,
            "timeout_ms": self.head.timeout.as_millis() as u64,
            "interrupted": self.head.interrupted,
            "issued": self.head.issued,
            "sent": self.head.sent,
            "dropped_client_saturated": self.head.dropped,
            "elapsed_s": self.head.elapsed.as_secs_f64(),
            "responses": self.responses(),
            "ok": self.ok(),
            "achieved_rps": self.achieved_rps(),
            "ok_rps": self.ok_rps(),
            "statuses": self.outcomes.statuses,
            "status_samples": self.outcomes.status_samples,
            "errors": self.outcomes.errors,
            "error_samples": self.outcomes.error_samples,
            "latency_us": lat(&self.latency),
            "latency_ok_us": lat(&self.latency_ok),
        })
    }
}

/// The run's parameters and counters.
#[derive(Debug, Clone)]
pub struct ReportHead {
    pub target: String,
    /// `http/1.1`, `h2c` or `grpc`.
    pub protocol: String,
    /// Requests per second asked for; 0 for a closed loop.
    pub rate: f64,
    pub concurrency: usize,
    pub duration: Duration,
    pub requests_limit: Option<u64>,
    pub timeout: Duration,
    /// Requests that were due (sent + dropped).
    pub issued: u64,
    pub sent: u64,
    /// Due while `concurrency` requests were in flight, so never sent.
    pub dropped: u64,
    /// From the first request to the last reply.
    pub elapsed: Duration,
    /// True if stopped by a signal before the duration or count was reached.
    pub interrupted: bool,
}

fn join(counts: &BTreeMap<String, u64>) -> String {
    counts
        .iter()
        .map(|(k, v)| format!("{k}: {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Microseconds as `812 µs` or `12.34 ms`.
fn ms(us: f64) -> String {
    if us < 1000.0 {
        format!("{us:.0} µs")
    } else {
        format!("{:.2} ms", us / 1000.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_contiguous_and_tight() {
        let mut prev_upper = None;
        for i in 0..BUCKETS {
            let u = upper(i);
            if let Some(p) = prev_upper {
                assert!(u > p, "bucket {i}");
                assert_eq!(index(p + 1), i, "bucket {i}");
            }
            assert_eq!(index(u), i, "bucket {i}");
            prev_upper = Some(u);
            if u == u64::MAX {
                break;
            }
        }
        assert_eq!(index(u64::MAX), BUCKETS - 1);
    }

    #[test]
    fn quantiles_within_two_percent() {
        let mut h = Histogram::default();
        for v in 1..=10_000u64 {
            h.record(v * 10);
        }
        for (q, exact) in [(0.5, 50_000.0), (0.9, 90_000.0), (0.99, 99_000.0)] {
            let got = h.quantile(q) as f64;
            assert!((got - exact).abs() / exact < 0.02, "q {q}: {got}");
        }
        assert_eq!(h.quantile(1.0), 100_000);
        assert_eq!(h.max(), 100_000);
        let mut small = Histogram::default();
        for v in [3, 5, 7, 9] {
            small.record(v);
        }
        assert_eq!(small.quantile(0.5), 5);
        assert_eq!(Histogram::default().quantile(0.5), 0);
    }
}
