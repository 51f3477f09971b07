//! `config.model` (docs/ackermann.md): the motion model, validated against the rest of
//! the config.

use std::f64::consts::FRAC_PI_2;

use crate::api::json::ModelJson;
use crate::core::config::{PlannerConfig, QpSolverKind};
use crate::core::motion::MotionModel;

use super::validate::Violations;

/// The longest wheelbase (m) a model may name.
pub const MAX_WHEELBASE: f64 = 100.0;
/// The shortest wheelbase (m): with [`MAX_STEERING`] it keeps κ = tan δ_max / L below
/// 1e5 /m, a row coefficient the QP solvers take without losing the rest of the plan.
pub const MIN_WHEELBASE: f64 = 1e-3;
/// The largest max_steering (rad), short of π/2 where tan δ has its pole.
pub const MAX_STEERING: f64 = 1.56;

/// `unicycle` (no parameters) or `ackermann` with a wheelbase in [[`MIN_WHEELBASE`],
/// [`MAX_WHEELBASE`]] and a max_steering in (0, [`MAX_STEERING`]]; the operating input u* must be one the steering allows
/// (|ω*| ≤ |v*| tan δ_max / L), and a named `riccati` solver cannot take the steering rows.
/// Each fault names its field.
pub fn model(
    v: &mut Violations,
    field: &str,
    m: &ModelJson,
    cfg: &PlannerConfig,
) -> Option<MotionModel> {
    let stray = |v: &mut Violations, name: &str, given: bool| {
        if given {
            v.push(
                format!("{field}/{name}"),
                format!("a {} model has no {name}", m.kind),
            );
        }
        !given
    };
    // The state bounds are the other models' (`super::models`).
    let bounds = stray(v, "heading", m.heading.is_some())
        & stray(v, "speed", m.speed.is_some())
        & stray(v, "yaw_rate", m.yaw_rate.is_some());
    match m.kind.as_str() {
        "unicycle" => (stray(v, "wheelbase", m.wheelbase.is_some())
            & stray(v, "max_steering", m.max_steering.is_some())
            & bounds)
            .then_some(MotionModel::Unicycle),
        "ackermann" if bounds => ackermann(v, field, m, cfg),
        "ackermann" => None,
        kind @ ("omni" | "unicycle_dynamic") => {
            v.push(
                format!("{field}/kind"),
                format!(
                    "this takes the unicycle and ackermann models; {} {kind} model is planned (POST /v1/plan) and run (POST /v1/sessions) by its own planner (docs/motion-models.md)",
                    if kind == "omni" { "an" } else { "a" }
                ),
            );
            None
        }
        other => {
            v.push(
                format!("{field}/kind"),
                format!(
                    "unknown model kind {other:?}; known: {}",
                    super::models::KINDS.join(", ")
                ),
            );
            None
        }
    }
}

fn ackermann(
    v: &mut Violations,
    field: &str,
    m: &ModelJson,
    cfg: &PlannerConfig,
) -> Option<MotionModel> {
    let required = |v: &mut Violations, name: &str, x: Option<f64>, unit: &str| {
        if x.is_none() {
            v.push(
                format!("{field}/{name}"),
                format!("an ackermann model needs {name} ({unit})"),
            );
        }
        x
    };
    let wheelbase = required(v, "wheelbase", m.wheelbase, "m");
    let steering = required(v, "max_steering", m.max_steering, "rad");
    let wheelbase = v.number(
        &format!("{field}/wheelbase"),
        wheelbase?,
        MIN_WHEELBASE,
        MAX_WHEELBASE,
    );
    let max_steering = steering?;
    let max_steering =
        if max_steering.is_finite() && max_steering > 0.0 && max_steering <= MAX_STEERING {
            Some(max_steering)
        } else {
            v.push(
                format!("{field}/max_steering"),
                format!(
                    "must be > 0 and at most {MAX_STEERING} (rad; pi/2 = {FRAC_PI_2} is the \
                     pole of tan), got {max_steering}"
                ),
            );
            None
        };
    let model = MotionModel::Ackermann {
        wheelbase: wheelbase?,
        max_steering: max_steering?,
    };
    let u = cfg.operating_input;
    if !model.allows(&u, 1e-12) {
        let config = field.strip_suffix("/model").unwrap_or(field);
        v.push(
            format!("{config}/operating_point/input"),
            format!(
                "an ackermann vehicle cannot turn at {} rad/s at {} m/s: |w*| must be at most \
                 |v*| tan(max_steering) / wheelbase = {}",
                u[1],
                u[0],
                u[0].abs() * model.curvature_limit().unwrap_or(0.0)
            ),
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
    Some(model)
}
