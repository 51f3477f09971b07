//! `config.passive_safety` of a `core::generic` model (docs/motion-models.md, "Passive
//! safety"): the failures, each with the input the actuator holds after it, and T.

use nalgebra::SVector;

use super::models::ModelKind;
use super::validate::{limits, Violations};
use crate::api::json::PassiveSafetyJson;
use crate::core::config::FailureMode;
use crate::core::generic::fail_safe::{FailureInput, ModelPassive};
use crate::core::generic::{ModelConfig, Vehicle};
use crate::core::model::omni::Omni;
use crate::core::model::unicycle_dynamic::UnicycleDynamic;
use crate::core::world::World;

/// The passive safety of `p` for a model of config `cfg` (its step, horizon, u*, U and
/// acceleration limits); `None` when disabled or faulty (the faults pushed to `v`).
pub fn passive<const NX: usize, const NU: usize>(
    v: &mut Violations,
    field: &str,
    kind: ModelKind,
    p: &PassiveSafetyJson,
    cfg: &ModelConfig<NX, NU>,
) -> Option<ModelPassive<NU>> {
    if p.enabled == Some(false) {
        return None;
    }
    let mut ok = true;
    let names: Vec<String> = match &p.failures {
        Some(list) if list.is_empty() => {
            v.push(
                format!("{field}/failures"),
                "must list at least one of stuck, zero, nominal",
            );
            return None;
        }
        Some(list) => list.clone(),
        None => FailureMode::ALL.iter().map(|m| m.as_str().into()).collect(),
    };
    let mut failures = Vec::new();
    for (i, name) in names.iter().enumerate() {
        let input = match FailureMode::KNOWN.into_iter().find(|m| m.as_str() == name) {
            Some(FailureMode::Stuck) => Some(FailureInput::Stuck),
            Some(FailureMode::Zero) => Some(FailureInput::Held(SVector::zeros())),
            Some(FailureMode::Nominal) => Some(FailureInput::Held(cfg.operating_input)),
            // Without acceleration limits a velocity model's brake is its stop input, held
            // (its continuation sampled as the others'); else the input changes as the
            // vehicle slows, and the rows bound how far it gets (`Vehicle::brake_motion`).
            Some(FailureMode::Brake) if kind == ModelKind::Omni && cfg.rates.is_none() => {
                let stop = SVector::from_fn(|i, _| 0.0_f64.max(cfg.lower[i]).min(cfg.upper[i]));
                Some(FailureInput::Held(stop))
            }
            Some(FailureMode::Brake) => Some(FailureInput::Brake {
                pieces: match kind {
                    ModelKind::Omni => <Omni as Vehicle<3, 3>>::BRAKE_PIECES,
                    ModelKind::UnicycleDynamic => <UnicycleDynamic as Vehicle<5, 2>>::BRAKE_PIECES,
                },
            }),
            None => {
                v.push(
                    format!("{field}/failures/{i}"),
                    format!("must be stuck, zero, nominal or brake; got {name:?}"),
                );
                None
            }
        };
        match (
            input,
            FailureMode::KNOWN.into_iter().find(|m| m.as_str() == name),
        ) {
            (Some(f), Some(m)) if !failures.iter().any(|(n, _)| *n == m) => failures.push((m, f)),
            (Some(_), Some(_)) => {}
            _ => ok = false,
        }
    }
    let horizon = super::request::passive_horizon(v, field, p.horizon, (cfg.horizon, cfg.step));
    ok &= horizon.is_some();
    let horizon = horizon.unwrap_or(cfg.horizon as f64 * cfg.step);
    failures.sort_by_key(|(m, _)| FailureMode::KNOWN.iter().position(|k| k == m));
    ok.then_some(ModelPassive { failures, horizon })
}

/// The passive rows of a plan in `world` under `cfg` stay within
/// [`limits::MAX_PASSIVE_ROWS`].
pub fn rows_within_limit<const NX: usize, const NU: usize>(
    v: &mut Violations,
    cfg: &ModelConfig<NX, NU>,
    world: &World,
) {
    let Some(p) = &cfg.passive else {
        return;
    };
    let (walls, obstacles) = (world.walls.len(), world.obstacles.len());
    let rows = p.row_count(cfg.horizon, cfg.step, walls, obstacles);
    if rows > limits::MAX_PASSIVE_ROWS {
        v.push(
            "/config/passive_safety",
            format!(
                "needs {rows} QP rows for N = {}, T = {} s and {walls} walls and {obstacles} obstacles; at most {} (shorten T or N)",
                cfg.horizon,
                p.horizon,
                limits::MAX_PASSIVE_ROWS
            ),
        );
    }
}
