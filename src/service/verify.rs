//! `POST /v1/verify`: a plan request plus a sample count, checked like a plan request (the
//! report is rendered by `api::render::verify`).

use super::request::{finish, InvalidRequest, PlanRequest};
use super::validate::Violations;
use crate::api::json::{PlanRequestJson, VerifyRequestJson};
use crate::core::config::{FailureMode, PassiveSafety};
use crate::core::verify::{Sampling, MAX_INSTANTS, MAX_SAMPLES};

pub const DEFAULT_SAMPLES: u64 = 10_000;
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

impl TryFrom<VerifyRequestJson> for VerifyRequest {
    type Error = InvalidRequest;

    fn try_from(r: VerifyRequestJson) -> Result<Self, Self::Error> {
        let mut v = Violations::default();
        let samples = r.samples.unwrap_or(DEFAULT_SAMPLES);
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
        let plan = PlanRequest::try_from(PlanRequestJson {
            state: r.state,
            reference: r.reference,
            walls: r.walls,
            obstacles: r.obstacles,
            time: r.time,
            config: r.config,
            warm_start: r.warm_start,
            previous_input: r.previous_input,
        });
        let plan = match plan {
            Ok(p) => Some(p),
            Err(e) => {
                for f in e.0 {
                    v.push(f.field, f.message);
                }
                None
            }
        };
        let value = plan.map(|plan| VerifyRequest {
            passive: r.passive.unwrap_or(false).then(|| {
                let cfg = &plan.config;
                cfg.passive_safety.clone().unwrap_or_else(|| {
                    PassiveSafety::new(&FailureMode::ALL, cfg.horizon as f64 * cfg.step)
                })
            }),
            plan,
            sampling: Sampling {
                samples: samples as usize,
                seed: r.seed.unwrap_or(0),
                instants: instants as usize,
            },
        });
        finish(v, value)
    }
}
