//! The price of soundness: e_p of the sound modes against the floor, the same `tight`
//! planner with no linearisation error at all (`PlannerConfig::zero_model_error`, L = 0,
//! not sound and not on the wire). Every preset (the 16 of Chapter 6 and the obstacle
//! ones): the table of RESULTS.md, "The price of soundness". The floor is not a bound on
//! what a sound mode can reach: e_p is a closed-loop minimum, and the floor's own plans
//! can lead elsewhere (in wall-0.19 `tight` comes closer than the floor).

use zonoplan::core::config::ErrorBoundMode;
use zonoplan::core::planner::PlanRule;
use zonoplan::core::session::{SessionMetrics, SessionSpec, SessionStep};
use zonoplan::service::scenarios;

use crate::support::requests::{core_session, scenario_request};

fn metrics(spec: &SessionSpec) -> SessionMetrics {
    core_session(spec).1.metrics
}

/// QPs per step of a session: mean and max; and the steps whose plan guess and check
/// accepted (no trust-region iterate after it was certified).
fn qp_use(steps: &[SessionStep]) -> (f64, u32, usize) {
    let total: u32 = steps.iter().map(|s| s.plan.qp_solves).sum();
    let max = steps.iter().map(|s| s.plan.qp_solves).max().unwrap_or(0);
    let guessed = steps
        .iter()
        .filter(|s| s.plan.rule == PlanRule::Tight && s.plan.trust_region.is_none())
        .count();
    (f64::from(total) / steps.len().max(1) as f64, max, guessed)
}

fn in_mode(spec: &SessionSpec, mode: ErrorBoundMode) -> SessionSpec {
    let mut s = spec.clone();
    s.config.error_bound = mode;
    s
}

#[test]
fn the_gap_to_the_zero_error_floor_in_every_preset() {
    println!(
        "| preset | thesis | sound | tight | L = 0 floor | tight − floor (mm) | tight QPs/step mean, max | guess-accepted steps | tight infeasible steps |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut worst_gap = (0.0f64, "");
    // The unicycle's presets (the motion models' planner has no zero-error floor to compare).
    for s in scenarios::all().iter().filter(|s| !s.is_generic_model()) {
        let spec = scenario_request(&s.name, Some("tight"), None).spec;
        let mut floor_spec = spec.clone();
        floor_spec.config.zero_model_error = true;
        let (floor_steps, floor_outcome) = core_session(&floor_spec);
        let floor = floor_outcome.metrics;
        // The setting took effect: every plan was made with L = 0, and its own (too small)
        // sets stayed off the walls and obstacles as the QP requires.
        for step in &floor_steps {
            assert!(
                step.plan.qp.model_error.iter().all(|l| l.amax() == 0.0),
                "{} k = {}: L ≠ 0",
                s.name,
                step.k
            );
        }
        assert!(floor_outcome.completed, "{}", s.name);
        // At their sample times (the metrics' `violations` measure the swept sets between
        // them, which the floor's plans, held at the samples only, need not clear).
        let world = floor_spec.world();
        for step in &floor_steps {
            let d = world.clearance(step.time, &step.state);
            assert!(
                d.is_none_or(|d| d >= 0.0),
                "{} k = {}: the floor's set at {d:?}",
                s.name,
                step.k
            );
        }
        let (tight_steps, tight_outcome) = core_session(&spec);
        let tight = tight_outcome.metrics;
        let (qp_mean, qp_max, guessed) = qp_use(&tight_steps);
        let sound = metrics(&in_mode(&spec, ErrorBoundMode::Sound));
        let thesis = metrics(&in_mode(&spec, ErrorBoundMode::Thesis));
        let gap = tight.min_position_error - floor.min_position_error;
        println!(
            "| {} | {:.5} | {:.5} | {:.5} | {:.5} | {:.2} | {qp_mean:.2}, {qp_max} | {guessed}/{} | {} |",
            s.name,
            thesis.min_position_error,
            sound.min_position_error,
            tight.min_position_error,
            floor.min_position_error,
            gap * 1e3,
            tight_steps.len(),
            tight.infeasible_steps
        );
        // The floor plans with L = 0 but keeps the swept rows (issue 26); among the obstacle
        // presets its (too small) step-0 sets are left no room at some steps (one in
        // `crossing`, one in `thin-wall`, whose goal is out of reach anyway; the table's
        // `tight` column has its own count). It is a comparison, not a planner; in the
        // thesis presets it has no infeasible step.
        if s.is_thesis() {
            assert_eq!(floor.infeasible_steps, 0, "{}: the floor", s.name);
        }
        if gap > worst_gap.0 && s.is_thesis() {
            worst_gap = (gap, &s.name);
        }
    }
    println!(
        "largest gap tight − floor among the thesis presets: {:.2} mm ({})",
        worst_gap.0 * 1e3,
        worst_gap.1
    );
}
