//! Progress on stderr: an indicatif bar with rate and ETA on a terminal, else one plain line
//! at most every few seconds (for logs, e.g. a Kubernetes pod's).

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

const PLAIN_EVERY: Duration = Duration::from_secs(5);

pub struct Progress {
    bar: Option<ProgressBar>,
    total: usize,
    started: Instant,
    last_line: Instant,
}

impl Progress {
    /// `total` runs to do in this process.
    pub fn new(total: usize) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total as u64);
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:30} {pos}/{len} runs  {per_sec}  elapsed {elapsed}  ETA {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar
        });
        let now = Instant::now();
        Self {
            bar,
            total,
            started: now,
            last_line: now,
        }
    }

    pub fn tick(&mut self, done: usize) {
        if let Some(bar) = &self.bar {
            bar.set_position(done as u64);
            return;
        }
        if self.last_line.elapsed() >= PLAIN_EVERY || done == self.total {
            self.last_line = Instant::now();
            let secs = self.started.elapsed().as_secs_f64();
            let rate = done as f64 / secs.max(1e-9);
            let eta = (self.total - done) as f64 / rate.max(1e-9);
            eprintln!(
                "sweep: {done}/{} runs ({:.0} %), {rate:.1} runs/s, ETA {eta:.0} s",
                self.total,
                100.0 * done as f64 / self.total.max(1) as f64
            );
        }
    }

    /// Clears the bar; returns (seconds, runs per second) of this process's runs.
    pub fn finish(&self, done: usize) -> (f64, f64) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        let secs = self.started.elapsed().as_secs_f64();
        (secs, done as f64 / secs.max(1e-9))
    }
}
