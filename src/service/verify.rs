//! `POST /v1/verify`: a plan request plus a sample count, checked like a plan request (the
//! report is rendered by `api::render::verify`). A request of a `core::generic` model
//! (`config.model.kind` omni or unicycle_dynamic) is checked like that model's plan request.

use super::models::{self, ModelKind, ModelPlanRequest};
use super::request::{finish, InvalidRequest, PlanRequest};
use super::validate::Violations;
use crate::api::json::{PlanRequestJson, VerifyRequestJson};
use crate::core::config::{FailureMode, PassiveSafety};
use crate::core::verify::{Sampling, MAX_INSTANTS, MAX_SAMPLES};

pub const DEFAULT_SAMPLES: u64 = 10_000;
/// The dynamic unicycle's default: its flow costs ten times the others' (about a second).
pub const DEFAULT_DYNAMIC_SAMPLES: u64 = 2_000;
/// Instants per step of the check between the samples (issue 26: at least 20).
pub const DEFAULT_INSTANTS: u64 = 20;

/// A checked verify request.
#[derive(Debug, Clone)]
pub struct VerifyRequest {
    pub plan: PlanRequest,
    pub sampling: Sampling,
    /// The failures to run from every predicted set (`passive`): the plan's passive-safety
    /// constraint, else all three over N·h.
    pub passive: Option<PassiveSafety>,
}

/// A checked verify request of a `core::generic` model.
#[derive(Debug, Clone)]
pub struct ModelVerifyRequest {
    pub plan: ModelPlanRequest,
    pub sampling: Sampling,
    /// The failures run from every predicted set (`passive`): the plan's passive-safety
    /// constraint, else all four over N·h.
    pub passive: Option<PassiveSafety>,
}

/// A checked verify request of any model.
#[derive(Debug, Clone)]
pub enum AnyVerifyRequest {
    Unicycle(VerifyRequest),
    Model(ModelVerifyRequest),
}

/// The sampling of a request, its faults pushed to `v`.
fn sampling(v: &mut Violations, r: &VerifyRequestJson, default_samples: u64) -> Sampling {
    let samples = r.samples.unwrap_or(default_samples);
    if samples == 0 || samples > MAX_SAMPLES as u64 {
        v.push(
            "/samples",
            format!("must be between 1 and {MAX_SAMPLES}, got {samples}"),
        );
    }
    let instants = r.instants.unwrap_or(DEFAULT_INSTANTS);
    if instants == 0 || instants > MAX_INSTANTS as u64 {
        v.push(
            "/instants",
            format!("must be between 1 and {MAX_INSTANTS}, got {instants}"),
        );
    }
    Sampling {
        samples: usize::try_from(samples).unwrap_or(usize::MAX),
        seed: r.seed.unwrap_or(0),
        instants: usize::try_from(instants).unwrap_or(usize::MAX),
    }
}

/// The plan request inside a verify request.
fn plan_json(r: VerifyRequestJson) -> PlanRequestJson {
    PlanRequestJson {
        state: r.state,
        reference: r.reference,
        walls: r.walls,
        obstacles: r.obstacles,
        time: r.time,
        config: r.config,
        warm_start: r.warm_start,
        previous_input: r.previous_input,
    }
}

/// The faults of `e` added to `v`.
fn absorb(v: &mut Violations, e: InvalidRequest) {
    for f in e.0 {
        v.push(f.field, f.message);
    }
}

impl TryFrom<VerifyRequestJson> for VerifyRequest {
    type Error = InvalidRequest;

    fn try_from(r: VerifyRequestJson) -> Result<Self, Self::Error> {
        let mut v = Violations::default();
        let sampling = sampling(&mut v, &r, DEFAULT_SAMPLES);
        let passive = r.passive.unwrap_or(false);
        let plan = PlanRequest::try_from(plan_json(r))
            .map_err(|e| absorb(&mut v, e))
            .ok();
        let value = plan.map(|plan| VerifyRequest {
            passive: passive.then(|| {
                let cfg = &plan.config;
                cfg.passive_safety.clone().unwrap_or_else(|| {
                    PassiveSafety::new(&FailureMode::ALL, cfg.horizon as f64 * cfg.step)
                })
            }),
            plan,
            sampling,
        });
        finish(v, value)
    }
}

impl TryFrom<VerifyRequestJson> for AnyVerifyRequest {
    type Error = InvalidRequest;

    fn try_from(r: VerifyRequestJson) -> Result<Self, Self::Error> {
        let Some(kind) = models::kind_of(r.config.as_ref()) else {
            return VerifyRequest::try_from(r).map(Self::Unicycle);
        };
        let mut v = Violations::default();
        let default_samples = match kind {
            ModelKind::UnicycleDynamic => DEFAULT_DYNAMIC_SAMPLES,
            ModelKind::Omni => DEFAULT_SAMPLES,
        };
        let sampling = sampling(&mut v, &r, default_samples);
        let passive = r.passive.unwrap_or(false);
        let plan = models::plan_request(kind, &plan_json(r))
            .map_err(|e| absorb(&mut v, e))
            .ok();
        let value = plan.map(|plan| {
            let horizon = plan.horizon() as f64 * plan.step();
            // The plan's own constraint when it has one, else every failure over N·h.
            let checked = plan
                .passive_safety()
                .unwrap_or_else(|| PassiveSafety::new(&FailureMode::KNOWN, horizon));
            Self::Model(ModelVerifyRequest {
                passive: passive.then_some(checked),
                plan,
                sampling,
            })
        });
        finish(v, value)
    }
}
