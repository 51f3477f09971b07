//! One plan step of a `core::generic` model (`POST /v1/plan`, gRPC `Plan`), rendered.

use super::models::{self, ModelPlanInput, ModelPlanRequest};
use super::request::{InvalidRequest, PlanRequest};
use crate::api::json::{PlanRequestJson, PlanResponseJson};
use crate::api::render;
use crate::core::generic::planner::ModelPlanner;
use crate::core::model::omni::Omni;
use crate::core::model::unicycle_dynamic::UnicycleDynamic;
use crate::core::model::Model;
use crate::core::planner::QpCounts;

/// The planner of one plan request, its time, warm start and last applied input set.
pub(super) fn planner_for<M: Model<NX, NU>, const NX: usize, const NU: usize>(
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

fn plan_with<M: Model<NX, NU>, const NX: usize, const NU: usize>(
    model: M,
    p: &ModelPlanInput<NX, NU>,
) -> (PlanResponseJson, QpCounts) {
    let step = planner_for(model, p).plan(&p.state);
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

/// A checked plan request of any model (the CLI's `plan`; the transports dispatch on
/// [`models::kind_of`] themselves, before the compute slot).
#[derive(Debug, Clone)]
pub enum AnyPlanRequest {
    Unicycle(PlanRequest),
    Model(ModelPlanRequest),
}

impl TryFrom<PlanRequestJson> for AnyPlanRequest {
    type Error = InvalidRequest;

    fn try_from(r: PlanRequestJson) -> Result<Self, Self::Error> {
        match models::kind_of(r.config.as_ref()) {
            Some(kind) => models::plan_request(kind, &r).map(Self::Model),
            None => PlanRequest::try_from(r).map(Self::Unicycle),
        }
    }
}
