//! `POST /v1/verify` for a `core::generic` model: its plan step, checked by
//! `core::generic::verify` (the planned tube, the all-input tube, and the failures'
//! continuations when asked), rendered.

use super::any_plan::planner_for;
use super::models::{ModelPlanInput, ModelPlanRequest};
use super::verify::ModelVerifyRequest;
use crate::api::json::VerifyResponseJson;
use crate::api::render;
use crate::core::config::PassiveSafety;
use crate::core::generic::verify::{check_model_continuations, verify_model_plan};
use crate::core::generic::Vehicle;
use crate::core::model::omni::Omni;
use crate::core::model::unicycle_dynamic::UnicycleDynamic;
use crate::core::verify::{Sampling, VerifyError};

fn verify_with<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: M,
    p: &ModelPlanInput<NX, NU>,
    sampling: Sampling,
    passive: Option<&PassiveSafety>,
) -> Result<VerifyResponseJson, VerifyError> {
    let step = planner_for(model.clone(), p).plan(&p.state);
    let around = (&p.state, &p.world, p.time);
    let mut report = verify_model_plan(&model, around, &p.config, &step, sampling)?;
    if let (Some(passive), Some(_)) = (passive, &step.plan.predicted) {
        let s = sampling;
        let previous = p.config.rates.and(p.previous_input);
        let checks = check_model_continuations(
            &model,
            &step,
            (&p.world, p.time),
            &p.config,
            previous,
            passive,
            (s.samples, s.instants, s.seed),
        )?;
        report.continuations = Some((passive.horizon, checks));
    }
    Ok(render::model_verify(&step, &report))
}

/// The verification of `req`, as the wire has it.
///
/// # Errors
/// A work limit, the deadline, or a set that cannot be checked.
pub fn verify(req: &ModelVerifyRequest) -> Result<VerifyResponseJson, VerifyError> {
    let passive = req.passive.as_ref();
    match &req.plan {
        ModelPlanRequest::Omni(p) => verify_with(Omni, p, req.sampling, passive),
        ModelPlanRequest::UnicycleDynamic(p) => {
            verify_with(UnicycleDynamic, p, req.sampling, passive)
        }
    }
}
