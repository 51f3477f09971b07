//! The passive-safety report: the thesis's claim (§5.4.3, Chapter 6) that a plan's
//! over-approximated tube keeps the vehicle safe "for a number of time steps, with null or
//! unwanted actuation", measured. The session is run once per failure step k_f = 0..K−1 and
//! failure mode; each run says whether the vehicle stayed clear of the walls and obstacles over
//! the N steps after the failure (the horizon the last plan claimed safety for) and for the
//! rest of the run. Clearances are the session's, in continuous time: the true position's
//! path between two samples (the chord less the arc's bulge, in each moving obstacle's
//! frame) counts, not only the samples ([`super::certificate`]).
//!
//! With passive safety as a constraint (`config.passive_safety`, [`super::fail_safe`]) the
//! window is the failure horizon T (⌈T/h⌉ steps), and each run says what covers its
//! failure ([`Cover`]): the rows of an applied plan, the stop certificate, or nothing (and
//! why). Every covered run must be safe for T; the report counts the ones that are not.
//!
//! Among moving obstacles a plan promises less than passivity: its sets are clear of every
//! obstacle at every predicted time *under the planned inputs*. A vehicle whose actuator fails
//! and stops can still be run into by an obstacle that keeps moving; the report counts those
//! runs (`struck_by_moving_obstacle`) apart from the ones where the vehicle itself drove into
//! something.

use std::ops::ControlFlow;

use super::config::PassiveSafety;
use super::conic::SolveOutcome;
use super::mpc::QpSettings;
use super::session::{
    min_opt, run_session, Certificate, Failure, FailureMetrics, FailureMode, SessionSpec,
};

/// What claims a failure run safe for the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cover {
    /// An applied plan's passive-safety rows: for `stuck`, the plan (or the tail) whose
    /// input the actuator holds; for `zero` and `nominal`, the plan of the failure step
    /// (its X_k rows) or the one whose predicted set contains X_{k_f}.
    Plan,
    /// The stop certificate of the step before (the braking input held, or standing).
    Stop,
    /// Nothing does, and why.
    Uncovered(&'static str),
}

impl Cover {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Plan => "plan",
            Self::Stop => "stop",
            Self::Uncovered(why) => why,
        }
    }

    pub fn is_covered(self) -> bool {
        !matches!(self, Self::Uncovered(_))
    }
}

/// What covers a failure of `mode` at `at_step`, from the certificates and plan outcomes of
/// the steps before it (and the failure step's plan).
fn cover(
    passive: Option<&PassiveSafety>,
    mode: FailureMode,
    at_step: usize,
    certificates: &[Certificate],
    outcomes: &[SolveOutcome],
) -> Cover {
    let Some(passive) = passive else {
        return Cover::Uncovered("none: planned without passive safety");
    };
    if !passive.has(mode) {
        return Cover::Uncovered("none: not among the planned failures");
    }
    let before = at_step
        .checked_sub(1)
        .and_then(|k| certificates.get(k).copied());
    let planned_before = matches!(before, Some(Certificate::Plan | Certificate::PreviousPlan));
    match mode {
        FailureMode::Stuck => match before {
            None => Cover::Uncovered("none: at step 0 the actuator holds u*, which no plan chose"),
            Some(Certificate::Plan | Certificate::PreviousPlan) => Cover::Plan,
            Some(Certificate::Stop) => Cover::Stop,
            Some(_) => Cover::Uncovered("none: the held input was uncertified"),
        },
        FailureMode::Zero | FailureMode::Nominal | FailureMode::Brake => {
            if outcomes.get(at_step) == Some(&SolveOutcome::Optimal) || planned_before {
                Cover::Plan
            } else if mode == FailureMode::Zero && before == Some(Certificate::Stop) {
                Cover::Stop
            } else {
                Cover::Uncovered("none: no feasible plan covers the failure step")
            }
        }
    }
}

/// One failure run.
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveRow {
    pub at_step: usize,
    pub mode: FailureMode,
    /// The true position stayed clear of every wall over k_f+1..k_f+N.
    pub safe_horizon: bool,
    /// Least clearance of the true position over k_f+1..k_f+N (m; None without walls).
    pub min_true_clearance_horizon: Option<f64>,
    /// Least clearance of the sets X_k over the same steps.
    pub min_set_clearance_horizon: Option<f64>,
    /// The true position stayed clear over k_f+1..K.
    pub safe_rest: bool,
    pub min_true_clearance_rest: Option<f64>,
    pub first_crossing_step: Option<usize>,
    /// The first obstacle the vehicle touched after the failure was a moving one.
    pub struck_by_moving_obstacle: bool,
    /// What claims the run safe for the window.
    pub cover: Cover,
}

/// Per failure mode: how many failure steps were safe.
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveSummary {
    pub mode: FailureMode,
    pub runs: usize,
    pub safe_horizon: usize,
    pub safe_rest: usize,
    /// Runs whose first contact after the failure was a moving obstacle running into it.
    pub struck_by_moving_obstacle: usize,
    /// Least true clearance over every run's horizon.
    pub min_true_clearance_horizon: Option<f64>,
    /// Runs a plan or the stop certificate covers, and how many of them were not safe for
    /// the window (0 is the claim of passive safety).
    pub covered: usize,
    pub covered_unsafe: usize,
}

/// The whole report for one session spec (its own `failure` is ignored).
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveReport {
    /// The window watched after each failure (steps): N, or ⌈T/h⌉ with passive safety.
    pub horizon: usize,
    /// The failure horizon T (s) the plans were made to survive (`None`: off).
    pub failure_horizon: Option<f64>,
    pub steps: usize,
    pub rows: Vec<PassiveRow>,
}

/// One failure run as the report reads it: every step's certificate and plan outcome, and
/// the session's failure metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct FailureRun {
    pub certificates: Vec<Certificate>,
    pub outcomes: Vec<SolveOutcome>,
    pub failure: Option<FailureMetrics>,
}

/// What the report needs of a session spec of any model.
#[derive(Debug, Clone, Copy)]
pub struct ReportSetup<'a> {
    /// The passive-safety constraint the plans were made under.
    pub passive: Option<&'a PassiveSafety>,
    /// N and h.
    pub horizon: usize,
    pub step: f64,
    /// K, the session's steps.
    pub steps: usize,
}

/// Runs `run` once per failure step and mode (the session with that failure) and reports
/// them: the unicycle's [`passive_safety`], and any model's (`core::generic::passive`).
pub fn report(
    setup: ReportSetup<'_>,
    modes: &[FailureMode],
    mut run: impl FnMut(Failure) -> FailureRun,
) -> PassiveReport {
    let mut rows = Vec::with_capacity(setup.steps * modes.len());
    for &mode in modes {
        for at_step in 0..setup.steps {
            let trace = run(Failure { at_step, mode });
            let cover = cover(
                setup.passive,
                mode,
                at_step,
                &trace.certificates,
                &trace.outcomes,
            );
            let Some(f) = trace.failure else {
                continue;
            };
            let clear = |d: Option<f64>| d.is_none_or(|d| d >= 0.0);
            rows.push(PassiveRow {
                at_step,
                mode,
                safe_horizon: clear(f.min_true_clearance_horizon),
                min_true_clearance_horizon: f.min_true_clearance_horizon,
                min_set_clearance_horizon: f.min_clearance_horizon,
                safe_rest: clear(f.min_true_clearance_rest),
                min_true_clearance_rest: f.min_true_clearance_rest,
                first_crossing_step: f.first_crossing_step,
                struck_by_moving_obstacle: f.struck_by_moving_obstacle,
                cover,
            });
        }
    }
    PassiveReport {
        horizon: setup.passive.map_or(setup.horizon, |p| p.steps(setup.step)),
        failure_horizon: setup.passive.map(|p| p.horizon),
        steps: setup.steps,
        rows,
    }
}

/// Runs the spec once per failure step and mode.
pub fn passive_safety(
    spec: &SessionSpec,
    settings: QpSettings,
    modes: &[FailureMode],
) -> PassiveReport {
    let cfg = &spec.config;
    let setup = ReportSetup {
        passive: cfg.passive_safety.as_ref(),
        horizon: cfg.horizon,
        step: cfg.step,
        steps: spec.steps(),
    };
    report(setup, modes, |failure| {
        let mut run = spec.clone();
        run.failure = Some(failure);
        let (mut certificates, mut outcomes) = (Vec::new(), Vec::new());
        let outcome = run_session(&run, settings, |step| {
            certificates.push(step.certificate);
            outcomes.push(step.status);
            ControlFlow::Continue(())
        });
        FailureRun {
            certificates,
            outcomes,
            failure: outcome.metrics.failure,
        }
    })
}

impl PassiveReport {
    pub fn summary(&self) -> Vec<PassiveSummary> {
        let mut out: Vec<PassiveSummary> = Vec::new();
        for row in &self.rows {
            let entry = match out.iter_mut().find(|s| s.mode == row.mode) {
                Some(e) => e,
                None => {
                    out.push(PassiveSummary {
                        mode: row.mode,
                        runs: 0,
                        safe_horizon: 0,
                        safe_rest: 0,
                        struck_by_moving_obstacle: 0,
                        min_true_clearance_horizon: None,
                        covered: 0,
                        covered_unsafe: 0,
                    });
                    out.last_mut().expect("just pushed")
                }
            };
            entry.runs += 1;
            entry.safe_horizon += usize::from(row.safe_horizon);
            entry.safe_rest += usize::from(row.safe_rest);
            entry.struck_by_moving_obstacle += usize::from(row.struck_by_moving_obstacle);
            if row.cover.is_covered() {
                entry.covered += 1;
                entry.covered_unsafe += usize::from(!row.safe_horizon);
            }
            entry.min_true_clearance_horizon = min_opt(
                entry.min_true_clearance_horizon,
                row.min_true_clearance_horizon,
            );
        }
        out
    }
}
