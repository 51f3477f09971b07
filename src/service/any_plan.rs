//! One plan step of a `core::generic` model (`POST /v1/plan`, gRPC `Plan`), rendered, and
//! its figure when asked for (drawn from the step itself, which the reply does not keep).

use super::figures;
use super::models::{ModelKind, ModelPlanInput, ModelPlanRequest};
use super::ServiceError;
use crate::api::json::PlanResponseJson;
use crate::api::render;
use crate::core::generic::planner::ModelPlanner;
use crate::core::generic::Vehicle;
use crate::core::model::omni::Omni;
use crate::core::model::unicycle_dynamic::UnicycleDynamic;
use crate::core::planner::QpCounts;

/// A model's plan as the wire has it, the QPs it solved, and its figure when asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelPlanReply {
    pub json: PlanResponseJson,
    pub counts: QpCounts,
    pub svg: Option<String>,
}

/// The planner of one plan request, its time, warm start and last applied input set.
pub(super) fn planner_for<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
    model: M,
    p: &ModelPlanInput<NX, NU>,
) -> ModelPlanner<M, NX, NU> {
    let mut planner = ModelPlanner::new(
        model,
        p.config.clone(),
        p.reference.clone(),
        p.world.clone(),
    );
    planner.set_time(p.time);
    planner.set_warm_start(p.warm_start.clone());
    planner.set_previous_input(p.config.rates.and(p.previous_input));
    planner
}

fn plan_with<M: Vehicle<NX, NU>, const NX: usize, const NU: usize>(
    model: M,
    kind: ModelKind,
    p: &ModelPlanInput<NX, NU>,
    figure: bool,
) -> Result<ModelPlanReply, ServiceError> {
    let step = planner_for(model, p).plan(&p.state);
    let svg = if figure {
        Some(figures::model_plan_figure(kind, p, &step)?)
    } else {
        None
    };
    Ok(ModelPlanReply {
        json: render::model_plan(&step, p.config.error_bound),
        counts: step.qp_counts,
        svg,
    })
}

/// The plan of `req`, as the wire has it, the QPs it solved and, with `figure`, its SVG
/// figure (thesis Figs. 6.7–6.8).
///
/// # Errors
/// `Internal` if the figure cannot be drawn.
pub fn plan(req: &ModelPlanRequest, figure: bool) -> Result<ModelPlanReply, ServiceError> {
    match req {
        ModelPlanRequest::Omni(p) => plan_with(Omni, ModelKind::Omni, p, figure),
        ModelPlanRequest::UnicycleDynamic(p) => {
            plan_with(UnicycleDynamic, ModelKind::UnicycleDynamic, p, figure)
        }
    }
}
