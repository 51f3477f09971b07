//! Runs the sessions on a rayon pool of `jobs` threads; the calling thread journals each
//! finished run as it arrives. A stop request (Ctrl-C, SIGTERM) lets no new run start and
//! ends the in-flight ones at their next step; those are discarded, never journaled.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use rayon::prelude::*;

use super::expand::Run;
use super::journal::{Journal, Record};
use super::metrics::{cells, METRIC_COLUMNS};
use super::progress::Progress;
use super::request::build;
use super::spec::Spec;
use crate::service::PlannerService;

/// Runs `todo`, journaling each finished run; returns how many finished.
///
/// # Errors
/// A journal write failing (the runs stop), or the pool not starting.
pub fn execute(
    spec: &Spec,
    todo: &[Run],
    jobs: usize,
    stop: &AtomicBool,
    journal: &mut Journal,
    progress: &mut Progress,
) -> Result<usize, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("sweep-{i}"))
        .build()
        .map_err(|e| format!("starting {jobs} threads: {e}"))?;
    let (tx, rx) = mpsc::channel::<Record>();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            pool.install(|| {
                todo.par_iter().for_each_with(tx, |tx, run| {
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    if let Some(record) = run_one(spec, run, stop) {
                        // The receiver is gone only after a journal error, which stops us.
                        let _ = tx.send(record);
                    }
                });
            });
        });
        let mut done = 0;
        for record in rx {
            if let Err(e) = journal.append(&record) {
                stop.store(true, Ordering::Relaxed);
                return Err(e);
            }
            done += 1;
            progress.tick(done);
        }
        Ok(done)
    })
}

/// One session, or `None` when a stop request cut it short.
fn run_one(spec: &Spec, run: &Run, stop: &AtomicBool) -> Option<Record> {
    let started = Instant::now();
    let result = build(spec, run).map_err(|e| e.message).and_then(|req| {
        PlannerService::default()
            .run_any_session(&req, |_| {
                if stop.load(Ordering::Relaxed) {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .map_err(|e| e.to_string())
    });
    if stop.load(Ordering::Relaxed) {
        return None;
    }
    let (status, metrics) = match result {
        Ok(outcome) if outcome.completed => ("ok".to_string(), cells(&outcome.metrics)),
        Ok(_) => return None,
        // A refusal is the run's result (deterministic, like its metrics): the sweep goes on.
        Err(e) => (
            format!("error: {e}"),
            vec![String::new(); METRIC_COLUMNS.len()],
        ),
    };
    Some(Record {
        index: run.index,
        id: run.id.clone(),
        status,
        metrics,
        elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
    })
}
