//! The SVG figures the transports serve (`Accept: image/svg+xml`) and the CLI writes
//! (`--svg FILE`): one function per request kind, from the request and its result.

use super::{PlanRequest, PropagateRequest, ServiceError, SessionRequest};
use crate::core::planner::PlanStep;
use crate::core::propagation::Propagation;
use crate::core::session::{SessionOutcome, SessionStep};
use crate::core::unicycle::State;
use crate::plot::{
    exact_end_positions, plan_svg, propagation_svg, session_svg, PlanFigureData, PlanFigureOptions,
    PlotError, SessionFigureData, SessionFigureOptions,
};

/// Directions of the initial set's outline and exact samples drawn in a propagation figure.
const OUTLINE_DIRECTIONS: usize = 128;
const FIGURE_SAMPLES: usize = 3000;

fn internal(e: PlotError) -> ServiceError {
    ServiceError::Internal(format!("drawing the figure: {e}"))
}

pub fn plan_figure(req: &PlanRequest, step: &PlanStep) -> Result<String, ServiceError> {
    let data = PlanFigureData {
        state: &req.state,
        plan: step,
        reference: req.reference.goal(),
        walls: req.walls,
        obstacles: &req.obstacles,
        time: req.time,
        step: req.config.step,
        k: None,
    };
    plan_svg(&data, &PlanFigureOptions::default())
        .map(|f| f.svg)
        .map_err(internal)
}

/// Fig. 6.1–6.3 of a run; the vehicle's true states are drawn with `intersect`, and the
/// failure step is marked.
pub fn session_figure(
    req: &SessionRequest,
    steps: &[SessionStep],
    outcome: &SessionOutcome,
) -> Result<String, ServiceError> {
    let truths: Option<Vec<State>> = steps
        .iter()
        .map(|s| s.true_state)
        .chain(std::iter::once(outcome.final_true_state))
        .collect();
    let mut data = SessionFigureData::new(&req.spec, steps, Some(&outcome.final_state));
    data.true_states = truths.as_deref();
    let options = SessionFigureOptions {
        failure_step: req.spec.failure.map(|f| f.at_step),
        ..SessionFigureOptions::default()
    };
    session_svg(&data, &options)
        .map(|f| f.svg)
        .map_err(internal)
}

/// Fig. 5.4: the initial set, the exact end positions of seeded samples, the sets T and the
/// envelope.
pub fn propagation_figure(
    req: &PropagateRequest,
    out: &Propagation,
) -> Result<String, ServiceError> {
    let initial = req
        .core
        .position_set
        .outer_polygon(OUTLINE_DIRECTIONS)
        .map_err(|e| ServiceError::Internal(format!("outlining the position set: {e}")))?;
    let samples = exact_end_positions(&req.core, &initial, FIGURE_SAMPLES, 0);
    propagation_svg(&req.core, out, &initial, &samples)
        .map(|f| f.svg)
        .map_err(internal)
}
