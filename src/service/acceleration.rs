//! `config.acceleration_limits` and a plan's `previous_input` (docs/acceleration-limits.md),
//! validated.

use crate::api::json::AccelerationLimitsJson;
use crate::core::config::{AccelerationLimits, PlannerConfig, QpSolverKind};
use crate::core::unicycle::Input;

use super::validate::{limits, Violations};

/// The largest |acceleration| (m/s² or rad/s²) a limit may name.
pub const MAX_ACCELERATION: f64 = 1e3;

/// `linear` = [a_min, a_max] with a_min ≤ 0 ≤ a_max and `angular` ≥ 0, all finite and
/// within [`MAX_ACCELERATION`]; a named `riccati` solver cannot take the rows.
pub fn acceleration_limits(
    v: &mut Violations,
    field: &str,
    a: &AccelerationLimitsJson,
    cfg: &PlannerConfig,
) -> Option<AccelerationLimits> {
    let linear = v.vector::<2>(&format!("{field}/linear"), &a.linear, MAX_ACCELERATION);
    if let Some([lo, hi]) = linear {
        if !(lo <= 0.0 && 0.0 <= hi) {
            v.push(
                format!("{field}/linear"),
                format!(
                    "must be [a_min, a_max] with a_min <= 0 <= a_max (m/s^2), got [{lo}, {hi}]"
                ),
            );
            return None;
        }
    }
    let angular = v.number(
        &format!("{field}/angular"),
        a.angular,
        0.0,
        MAX_ACCELERATION,
    );
    if a.lateral.is_some() {
        v.push(
            format!("{field}/lateral"),
            "the unicycle and ackermann models have no lateral speed (lateral limits v_y of the omni model)",
        );
        return None;
    }
    if cfg.qp_solver == QpSolverKind::Riccati {
        v.push(
            field,
            "the riccati solver takes stage rows only; use auto, active_set or clarabel",
        );
        return None;
    }
    Some(AccelerationLimits {
        linear: linear?,
        angular: angular?,
    })
}

/// `previous_input`: [v, ω], finite, within the inputs' bound.
pub fn previous_input(v: &mut Violations, field: &str, u: &[f64]) -> Option<Input> {
    v.vector::<2>(field, u, limits::MAX_INPUT)
        .map(|[a, b]| Input::new(a, b))
}
