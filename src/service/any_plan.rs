//! One plan step of a `core::generic` model (`POST /v1/plan`, gRPC `Plan`), rendered.

use super::models::{ModelPlanInput, ModelPlanRequest};
use crate::api::json::PlanResponseJson;
use crate::api::render;
use crate::core::generic::planner::ModelPlanner;
use crate::core::model::omni::Omni;
use crate::core::model::unicycle_dynamic::UnicycleDynamic;
use crate::core::model::Model;
use crate::core::planner::QpCounts;

fn plan_with<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: M,
    p: &ModelPlanInput<NX, NU>,
) -> (PlanResponseJson, QpCounts) {
    let mut planner = ModelPlanner::new(
        model,
        p.config.clone(),
        p.reference.clone(),
        p.world.clone(),
    );
    planner.set_time(p.time);
    planner.set_warm_start(p.warm_start.clone());
    planner.set_previous_input(p.config.rates.and(p.previous_input));
    let step = planner.plan(&p.state);
    (
        render::model_plan(&step, p.config.error_bound),
        step.qp_counts,
    )
}

/// The plan of `req`, as the wire has it, and the QPs it solved.
pub fn plan(req: &ModelPlanRequest) -> (PlanResponseJson, QpCounts) {
    match req {
        ModelPlanRequest::Omni(p) => plan_with(Omni, p),
        ModelPlanRequest::UnicycleDynamic(p) => plan_with(UnicycleDynamic, p),
    }
}
