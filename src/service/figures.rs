//! The SVG figures the transports serve (`Accept: image/svg+xml`) and the CLI writes
//! (`--svg FILE`): one function per request kind, from the request and its result. A
//! `core::generic` model's figures are drawn by the unicycle's code, from its sets and its
//! own inputs (`plot::ModelPlanFigureData`, `plot::ModelSessionFigureData`).

use nalgebra::DVector;

use super::any_session::ModelStepItem;
use super::models::{ModelKind, ModelPlanInput, ModelSession};
use super::{PlanRequest, PropagateRequest, ServiceError, SessionRequest};
use crate::core::generic::planner::ModelStep;
use crate::core::generic::session::ModelSessionSpec;
use crate::core::planner::PlanStep;
use crate::core::propagation::Propagation;
use crate::core::session::{SessionOutcome, SessionStep};
use crate::core::unicycle::State;
use crate::core::zonotope::Zonotope;
use crate::plot::{
    exact_end_positions, model_plan_svg, model_session_svg, propagation_svg, session_svg,
    FigureStep, InputAxis, ModelPlanFigureData, ModelSessionFigureData, PlanFigureData,
    PlanFigureOptions, PlotError, SessionFigureData, SessionFigureOptions,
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
    // The unicycle's body too: `plan_svg` alone draws the point.
    let data = ModelPlanFigureData {
        footprint: &req.config.footprint,
        ..data.model_free()
    };
    model_plan_svg(&data, &PlanFigureOptions::default())
        .map(|f| f.svg)
        .map_err(internal)
}

/// Chart (c)'s inputs of a model: their names as messages give them, their units, and U.
fn model_inputs(kind: ModelKind, lower: &[f64], upper: &[f64]) -> Vec<InputAxis> {
    // (panel, description, unit) in the order of the model's inputs.
    let axes: &[(&str, &str, &str)] = match kind {
        ModelKind::Omni => &[
            ("v_x", "forward speed v_x", "m/s"),
            ("v_y", "lateral speed v_y", "m/s"),
            ("omega", "turn rate ω", "rad/s"),
        ],
        ModelKind::UnicycleDynamic => &[
            ("a", "acceleration a", "m/s²"),
            ("alpha", "angular acceleration α", "rad/s²"),
        ],
    };
    kind.inputs()
        .iter()
        .zip(axes)
        .enumerate()
        .map(|(i, (symbol, (panel, description, unit)))| InputAxis {
            panel,
            symbol,
            description,
            unit,
            limits: [lower[i], upper[i]],
            limit_label: "input bounds",
        })
        .collect()
}

/// Figs. 6.7–6.8 of a model's plan: its tube projected on (x, y), its body at the centres
/// and over the sets.
pub fn model_plan_figure<const NX: usize, const NU: usize>(
    kind: ModelKind,
    req: &ModelPlanInput<NX, NU>,
    step: &ModelStep<NX, NU>,
) -> Result<String, ServiceError> {
    let plan = &step.plan;
    let data = ModelPlanFigureData {
        model: Some(kind.as_str()),
        state: &req.state,
        predicted: plan.predicted.as_deref(),
        model_error: plan
            .model_error
            .iter()
            .map(|l| {
                Zonotope::axis_box(
                    DVector::zeros(NX),
                    &DVector::from_column_slice(l.as_slice()),
                )
            })
            .collect(),
        outcome: plan.outcome,
        rule: step.rule,
        footprint: &req.world.footprint,
        reference: req.reference.goal(),
        walls: req.world.walls,
        obstacles: &req.world.obstacles,
        time: req.time,
        step: req.config.step,
        k: None,
    };
    model_plan_svg(&data, &PlanFigureOptions::default())
        .map(|f| f.svg)
        .map_err(internal)
}

/// Figs. 6.1–6.3 of a model's run, as [`session_figure`] draws the unicycle's: the steps as
/// the run made them; the vehicle's true poses are drawn with `intersect`, and the failure
/// step is marked.
pub fn model_session_figure(
    session: &ModelSession,
    items: &[ModelStepItem],
    outcome: &SessionOutcome,
) -> Result<String, ServiceError> {
    let steps: Vec<FigureStep> = items.iter().map(|m| m.figure.clone()).collect();
    let truths: Option<Vec<State>> = items
        .iter()
        .map(|m| m.true_pose)
        .chain(std::iter::once(outcome.final_true_state))
        .collect();
    let (steps, truths) = (&steps[..], truths.as_deref());
    match session {
        ModelSession::Omni(spec) => spec_figure(ModelKind::Omni, spec, steps, truths, outcome),
        ModelSession::UnicycleDynamic(spec) => {
            spec_figure(ModelKind::UnicycleDynamic, spec, steps, truths, outcome)
        }
    }
}

fn spec_figure<const NX: usize, const NU: usize>(
    kind: ModelKind,
    spec: &ModelSessionSpec<NX, NU>,
    steps: &[FigureStep],
    truths: Option<&[State]>,
    outcome: &SessionOutcome,
) -> Result<String, ServiceError> {
    let cfg = &spec.config;
    let inputs = model_inputs(kind, cfg.lower.as_slice(), cfg.upper.as_slice());
    let data = ModelSessionFigureData {
        model: Some(kind.as_str()),
        steps,
        final_state: Some(&outcome.final_state),
        reference: spec.reference,
        walls: spec.world.walls,
        obstacles: &spec.world.obstacles,
        path: spec.path.as_ref(),
        step: cfg.step,
        horizon: cfg.horizon,
        error_bound: cfg.error_bound,
        footprint: &spec.world.footprint,
        inputs: &inputs,
        true_states: truths,
    };
    let options = SessionFigureOptions {
        failure_step: spec.failure.map(|f| f.at_step),
        ..SessionFigureOptions::default()
    };
    model_session_svg(&data, &options)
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
