//! Domain results to the JSON wire model.

use super::json::{
    MetricsJson, PlanResponseJson, SessionResponseJson, SessionStepJson, SolverJson, TimingJson,
    ZonotopeJson,
};
use crate::core::config::ErrorBoundMode;
use crate::core::conic::SolveOutcome;
use crate::core::planner::PlanStep;
use crate::core::session::{SessionMetrics, SessionStep};
use crate::core::zonotope::Zonotope;

pub fn zonotope(z: &Zonotope) -> ZonotopeJson {
    ZonotopeJson {
        center: z.center().iter().copied().collect(),
        generators: z
            .generators()
            .column_iter()
            .map(|g| g.iter().copied().collect())
            .collect(),
    }
}

pub fn status(outcome: SolveOutcome) -> &'static str {
    match outcome {
        SolveOutcome::Optimal => "optimal",
        SolveOutcome::Infeasible => "infeasible",
        SolveOutcome::SolverFailure => "solver_failure",
    }
}

pub fn plan(step: &PlanStep, mode: ErrorBoundMode) -> PlanResponseJson {
    let qp = &step.qp;
    PlanResponseJson {
        status: status(qp.outcome).into(),
        controls: qp
            .controls
            .as_ref()
            .map(|c| c.iter().map(|u| [u[0], u[1]]).collect()),
        predicted: qp
            .predicted
            .as_ref()
            .map(|p| p.iter().map(zonotope).collect()),
        model_error: qp.model_error.iter().map(zonotope).collect(),
        tightening: qp.tightening.clone(),
        cost: qp.cost,
        solver: SolverJson {
            iterations: step.total_iterations,
            solve_time_us: qp.solve_time_us,
        },
        timing_us: TimingJson {
            error_estimation: step.timing.error_estimation_us,
            solve: step.timing.solve_us,
            total: step.timing.total_us,
        },
        operating_point: [step.x_op[0], step.x_op[1], step.x_op[2]],
        error_bound: mode.as_str().into(),
        rule: step.rule.as_str().into(),
        qp_solves: step.qp_solves,
        trust_region: step.trust_region,
    }
}

pub fn session_step(
    step: &SessionStep,
    mode: ErrorBoundMode,
    include_plan: bool,
) -> SessionStepJson {
    SessionStepJson {
        k: step.k,
        time: step.time,
        state: zonotope(&step.state),
        control: [step.control[0], step.control[1]],
        status: status(step.status).into(),
        applied: step.applied.as_str().into(),
        plan: include_plan.then(|| plan(&step.plan, mode)),
        true_state: step.true_state.map(|x| [x[0], x[1], x[2]]),
        measurement: step.measurement.map(|y| [y[0], y[1], y[2]]),
    }
}

pub fn metrics(m: &SessionMetrics) -> MetricsJson {
    MetricsJson {
        min_position_error: m.min_position_error,
        min_error_step: m.min_error_step,
        steps: m.steps,
        violations: m.violations,
        min_clearance: m.min_clearance,
        infeasible_steps: m.infeasible_steps,
        elapsed_ms: m.elapsed_ms,
        mean_width: m.mean_width,
        estimate_misses: m.estimate_misses,
        estimate_resets: m.estimate_resets,
        failure_first_crossing_step: m.failure.as_ref().map(|f| f.first_crossing_step),
        failure_set_first_crossing_step: m.failure.as_ref().map(|f| f.set_first_crossing_step),
        failure_min_clearance_horizon: m.failure.as_ref().map(|f| f.min_clearance_horizon),
        failure_min_true_clearance_horizon: m
            .failure
            .as_ref()
            .map(|f| f.min_true_clearance_horizon),
    }
}

pub fn session(
    steps: Vec<SessionStepJson>,
    final_state: &Zonotope,
    m: &SessionMetrics,
) -> SessionResponseJson {
    SessionResponseJson {
        steps,
        final_state: zonotope(final_state),
        metrics: metrics(m),
    }
}
