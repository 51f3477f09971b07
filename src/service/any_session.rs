//! Sessions of any motion model as the transports take them: the unicycle's and the
//! Ackermann vehicle's (`core::session`) or a `core::generic` model's (`omni`,
//! `unicycle_dynamic`), chosen by the merged `config.model.kind`.
//!
//! A generic model's steps reach the transports rendered already (the same JSON shape, one
//! entry per state and input), with the counts the service's metrics need.

use std::ops::ControlFlow;

use super::models::{self, kind_of, ModelKind, ModelSession, SessionParts};
use super::request::{finish, merged_measurement, session_target, InvalidRequest, SessionRequest};
use super::scenarios::{self, Scenario};
use super::validate::Violations;
use super::world;
use crate::api::json::{
    ConfigJson, ScenarioJson, SessionRequestJson, SessionStepJson, ZonotopeJson,
};
use crate::api::render;
use crate::core::config::ErrorBoundMode;
use crate::core::conic::SolveOutcome;
use crate::core::generic::session::{
    pose, run_model_session, ModelSessionOutcome, ModelSessionStep,
};
use crate::core::generic::Vehicle;
use crate::core::model::omni::Omni;
use crate::core::model::unicycle_dynamic::UnicycleDynamic;
use crate::core::planner::QpCounts;
use crate::core::session::{Certificate, SessionOutcome, SessionStep};
use crate::core::unicycle::State;
use crate::plot::FigureStep;

/// A validated POST /v1/sessions request of any model.
#[derive(Debug, Clone, PartialEq)]
pub enum AnySessionRequest {
    Unicycle(SessionRequest),
    Model {
        session: ModelSession,
        include_plans: bool,
    },
}

/// One step of any model's session.
#[derive(Debug, Clone, PartialEq)]
pub enum StepItem {
    Unicycle(SessionStep),
    Model(ModelStepItem),
}

/// A generic model's step, rendered, with what the metrics count and what the figure draws.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelStepItem {
    pub json: SessionStepJson,
    /// The step without the model's types, for the session figure.
    pub figure: FigureStep,
    /// The true state's pose (x, y, θ) with `intersect`.
    pub true_pose: Option<State>,
    pub certificate: Certificate,
    pub qp_solves: u32,
    pub qp_iterations: u32,
    pub outcome: SolveOutcome,
    pub qp_counts: QpCounts,
}

impl StepItem {
    /// The step as the wire has it.
    pub fn json(&self, mode: ErrorBoundMode, include_plans: bool) -> SessionStepJson {
        match self {
            Self::Unicycle(s) => render::session_step(s, mode, include_plans),
            Self::Model(m) => m.json.clone(),
        }
    }

    pub fn k(&self) -> usize {
        match self {
            Self::Unicycle(s) => s.k,
            Self::Model(m) => m.json.k,
        }
    }

    pub fn time(&self) -> f64 {
        match self {
            Self::Unicycle(s) => s.time,
            Self::Model(m) => m.json.time,
        }
    }

    pub fn certificate(&self) -> Certificate {
        match self {
            Self::Unicycle(s) => s.certificate,
            Self::Model(m) => m.certificate,
        }
    }

    pub fn qp_solves(&self) -> u32 {
        match self {
            Self::Unicycle(s) => s.plan.qp_solves,
            Self::Model(m) => m.qp_solves,
        }
    }

    pub fn qp_iterations(&self) -> u32 {
        match self {
            Self::Unicycle(s) => s.plan.qp.iterations,
            Self::Model(m) => m.qp_iterations,
        }
    }

    pub fn outcome(&self) -> SolveOutcome {
        match self {
            Self::Unicycle(s) => s.plan.qp.outcome,
            Self::Model(m) => m.outcome,
        }
    }

    pub fn qp_counts(&self) -> &QpCounts {
        match self {
            Self::Unicycle(s) => &s.plan.qp_counts,
            Self::Model(m) => &m.qp_counts,
        }
    }
}

impl AnySessionRequest {
    pub fn error_bound(&self) -> ErrorBoundMode {
        match self {
            Self::Unicycle(r) => r.spec.config.error_bound,
            Self::Model { session, .. } => session.error_bound(),
        }
    }

    pub fn include_plans(&self) -> bool {
        match self {
            Self::Unicycle(r) => r.include_plans,
            Self::Model { include_plans, .. } => *include_plans,
        }
    }

    /// The model's `config.model.kind`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Unicycle(r) => r.spec.config.model.kind(),
            Self::Model { session, .. } => session.kind().as_str(),
        }
    }

    /// Resolves the named scenario (default `"default"`), overlays the request and takes the
    /// path of the merged `config.model.kind`.
    ///
    /// # Errors
    /// Every invalid field, including an unknown scenario name.
    pub fn from_json(r: SessionRequestJson) -> Result<Self, InvalidRequest> {
        let name = r.scenario.as_deref().unwrap_or(scenarios::DEFAULT);
        let Some(Scenario { spec: base, .. }) = scenarios::get(name) else {
            return SessionRequest::from_json(r).map(Self::Unicycle);
        };
        let requested = r.config.clone().unwrap_or_default();
        let kind = kind_of(Some(&requested.clone().overlay(&base.config)));
        // A preset of another model gives only what every model shares, its start and G_M
        // fitted to this model's states (v = ω = 0 added, exactly, or dropped).
        let adapted;
        let base = if kind_of(Some(&base.config)) == kind {
            base
        } else {
            adapted = adapt(base, kind.map_or(3, ModelKind::states));
            &adapted
        };
        let Some(kind) = kind else {
            return SessionRequest::from_preset(r, base).map(Self::Unicycle);
        };
        let config = requested.overlay(&base.config);
        let mut v = Violations::default();
        let (path, reference) = session_target(&mut v, &r, base);
        let obstacles = world::obstacles(&mut v, r.obstacles.as_ref().unwrap_or(&base.obstacles));
        let duration = v.positive("/duration", r.duration.unwrap_or(base.duration), 1e6);
        let measurement = merged_measurement(&r, base);
        let parts = SessionParts {
            initial_state: r.initial_state.as_ref().unwrap_or(&base.initial_state),
            walls: r.walls.as_ref().unwrap_or(&base.walls),
            obstacles,
            reference,
            path,
            config: &config,
            duration,
            measurement: &measurement,
            failure: r.failure.as_ref(),
        };
        let session = models::session(&mut v, kind, &parts);
        finish(
            v,
            session.map(|session| Self::Model {
                session,
                include_plans: r.include_plans.unwrap_or(false),
            }),
        )
    }
}

/// What a preset of one model says that another model's session takes too: the step, the
/// horizon, the position weights, the footprint and the error bound.
fn shared_config(base: &ConfigJson) -> ConfigJson {
    ConfigJson {
        step: base.step,
        horizon: base.horizon,
        weights: base
            .weights
            .as_ref()
            .map(|w| crate::api::json::WeightsJson {
                input: None,
                ..w.clone()
            }),
        footprint: base.footprint.clone(),
        error_bound: base.error_bound.clone().filter(|e| e != "thesis"),
        ..ConfigJson::default()
    }
}

/// A vector of another model's states fitted to `dim` entries: padded with zeros (the
/// dynamic unicycle's v and ω from a pose) or cut to the pose.
fn fit(v: &[f64], dim: usize) -> Vec<f64> {
    let mut out = v.to_vec();
    out.resize(dim, 0.0);
    out
}

/// A preset of another model as a start for this one (`dim` states): the shared config,
/// the start and G_M fitted.
fn adapt(base: &ScenarioJson, dim: usize) -> ScenarioJson {
    let fit_set = |z: &ZonotopeJson| ZonotopeJson {
        center: fit(&z.center, dim),
        generators: z.generators.iter().map(|g| fit(g, dim)).collect(),
    };
    let mut measurement = base.measurement.clone();
    measurement.generators = measurement
        .generators
        .map(|g| g.iter().map(|c| fit(c, dim)).collect());
    ScenarioJson {
        config: shared_config(&base.config),
        initial_state: fit_set(&base.initial_state),
        measurement,
        ..base.clone()
    }
}

/// A generic model's step rendered for the wire.
fn model_item<const NX: usize, const NU: usize>(
    step: &ModelSessionStep<NX, NU>,
    mode: ErrorBoundMode,
    include_plans: bool,
) -> ModelStepItem {
    let plan = &step.plan;
    ModelStepItem {
        json: render::model_session_step(step, mode, include_plans),
        figure: FigureStep {
            k: step.k,
            time: step.time,
            state: step.state.clone(),
            control: step.control.as_slice().to_vec(),
            applied: step.applied,
            certificate: step.certificate,
            clearance: step.clearance,
        },
        true_pose: step.true_state.as_ref().map(pose),
        certificate: step.certificate,
        qp_solves: plan.qp_solves,
        qp_iterations: plan.plan.iterations,
        outcome: plan.outcome(),
        qp_counts: plan.qp_counts,
    }
}

fn run<M: Vehicle<NX, NU> + Clone, const NX: usize, const NU: usize>(
    model: &M,
    spec: &crate::core::generic::session::ModelSessionSpec<NX, NU>,
    include_plans: bool,
    mut on_step: impl FnMut(StepItem) -> ControlFlow<()>,
) -> SessionOutcome {
    let out: ModelSessionOutcome<NX> = run_model_session(model, spec, |step| {
        let mode = spec.config.error_bound;
        on_step(StepItem::Model(model_item(&step, mode, include_plans)))
    });
    SessionOutcome {
        final_state: out.final_state,
        final_true_state: out.final_true_state.as_ref().map(pose),
        metrics: out.metrics,
        completed: out.completed,
    }
}

/// Runs a generic model's session, each step to `on_step` as it is made.
pub fn run_model(
    session: &ModelSession,
    include_plans: bool,
    on_step: impl FnMut(StepItem) -> ControlFlow<()>,
) -> SessionOutcome {
    match session {
        ModelSession::Omni(spec) => run(&Omni, spec, include_plans, on_step),
        ModelSession::UnicycleDynamic(spec) => run(&UnicycleDynamic, spec, include_plans, on_step),
    }
}

/// The kind of a request's model (for the plan path): `None` for the unicycle's path.
pub fn plan_kind(config: Option<&ConfigJson>) -> Option<ModelKind> {
    kind_of(config)
}
