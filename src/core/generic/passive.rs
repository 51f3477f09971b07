//! The passive-safety report of any model (`zonoplan verify passive`, `core::passive`): the
//! session run once per failure step k_f and failure mode, each run saying whether the
//! vehicle stayed clear over the window after the failure (N steps, or ⌈T/h⌉ under passive
//! safety as a constraint) and to the end, and what covers it.

use std::ops::ControlFlow;

use super::session::{run_model_session, ModelSessionSpec};
use super::Vehicle;
use crate::core::passive::{report, FailureRun, PassiveReport, ReportSetup};
use crate::core::session::FailureMode;

/// Runs `spec` (its own `failure` ignored) once per failure step and mode.
pub fn model_passive_report<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: &M,
    spec: &ModelSessionSpec<NX, NU>,
    modes: &[FailureMode],
) -> PassiveReport {
    let cfg = &spec.config;
    let passive = cfg.passive.as_ref().map(|p| p.resolved());
    let setup = ReportSetup {
        passive: passive.as_ref(),
        horizon: cfg.horizon,
        step: cfg.step,
        steps: spec.steps(),
    };
    report(setup, modes, |failure| {
        let mut run = spec.clone();
        run.failure = Some(failure);
        let (mut certificates, mut outcomes) = (Vec::new(), Vec::new());
        let outcome = run_model_session(model, &run, |step| {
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
