//! The motion models planned by `core::generic` (docs/motion-models.md): `omni` and
//! `unicycle_dynamic` requests, validated into their planners' inputs. The unicycle and the
//! Ackermann vehicle keep `super::request`; [`kind_of`] tells which path a request takes.
//!
//! What these models take differs from the unicycle's config: U is `input_bounds` with one
//! entry per input (`input_limits` about u* is the unicycle's), the state bounds are in
//! `config.model`, the error bound is `tight` or `sound` (`thesis` is the unicycle's
//! reading), and the linearisation is about the set's centre.

use nalgebra::{DMatrix, SVector};

use super::request::{
    failure, finish, generators_of, measurement_update, session_steps, walls, warm_start_of,
    zonotope_of, InvalidRequest,
};
use super::validate::{limits, Violations};
use super::world;
use crate::api::json::{ConfigJson, MeasurementJson, ModelJson, PlanRequestJson};
use crate::core::config::{ErrorBoundMode, Path, Reference};
use crate::core::footprint::Footprint;
use crate::core::generic::session::ModelSessionSpec;
use crate::core::generic::{ModelConfig, StateBound};
use crate::core::session::Failure;
use crate::core::world::World;
use crate::core::zonotope::Zonotope;

/// Every `config.model` kind, in the order the docs list them.
pub const KINDS: [&str; 4] = ["unicycle", "ackermann", "omni", "unicycle_dynamic"];

/// A model `core::generic` plans.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    Omni,
    UnicycleDynamic,
}

impl ModelKind {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Omni => "omni",
            Self::UnicycleDynamic => "unicycle_dynamic",
        }
    }

    /// NX, its states.
    pub fn states(self) -> usize {
        match self {
            Self::Omni => 3,
            Self::UnicycleDynamic => 5,
        }
    }

    /// "an omni", "a unicycle_dynamic": how messages name the model.
    pub fn with_article(self) -> &'static str {
        match self {
            Self::Omni => "an omni",
            Self::UnicycleDynamic => "a unicycle_dynamic",
        }
    }

    /// The inputs' names, as messages name them.
    pub fn inputs(self) -> &'static [&'static str] {
        match self {
            Self::Omni => &["v_x", "v_y", "ω"],
            Self::UnicycleDynamic => &["a", "α"],
        }
    }
}

/// The model of a config (`None`: the unicycle's path, `super::request`).
pub fn kind_of(config: Option<&ConfigJson>) -> Option<ModelKind> {
    match config?.model.as_ref()?.kind.as_str() {
        "omni" => Some(ModelKind::Omni),
        "unicycle_dynamic" => Some(ModelKind::UnicycleDynamic),
        _ => None,
    }
}

/// One planning problem of a model (`POST /v1/plan`).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelPlanInput<const NX: usize, const NU: usize> {
    pub state: Zonotope,
    pub reference: Reference,
    pub world: World,
    pub time: f64,
    pub config: ModelConfig<NX, NU>,
    pub warm_start: Option<Vec<SVector<f64, NU>>>,
    /// The last applied input, for the acceleration limits of the first input.
    pub previous_input: Option<SVector<f64, NU>>,
}

/// A validated plan request of a `core::generic` model.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelPlanRequest {
    Omni(ModelPlanInput<3, 3>),
    UnicycleDynamic(ModelPlanInput<5, 2>),
}

impl ModelPlanRequest {
    /// N.
    pub fn horizon(&self) -> usize {
        match self {
            Self::Omni(p) => p.config.horizon,
            Self::UnicycleDynamic(p) => p.config.horizon,
        }
    }

    /// The passive-safety constraint it plans under.
    pub fn passive_safety(&self) -> Option<crate::core::config::PassiveSafety> {
        match self {
            Self::Omni(p) => p.config.passive.as_ref().map(|p| p.resolved()),
            Self::UnicycleDynamic(p) => p.config.passive.as_ref().map(|p| p.resolved()),
        }
    }

    /// h (s).
    pub fn step(&self) -> f64 {
        match self {
            Self::Omni(p) => p.config.step,
            Self::UnicycleDynamic(p) => p.config.step,
        }
    }
}

/// A validated session of a `core::generic` model.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelSession {
    Omni(ModelSessionSpec<3, 3>),
    UnicycleDynamic(ModelSessionSpec<5, 2>),
}

impl ModelSession {
    pub fn kind(&self) -> ModelKind {
        match self {
            Self::Omni(_) => ModelKind::Omni,
            Self::UnicycleDynamic(_) => ModelKind::UnicycleDynamic,
        }
    }

    pub fn error_bound(&self) -> ErrorBoundMode {
        match self {
            Self::Omni(s) => s.config.error_bound,
            Self::UnicycleDynamic(s) => s.config.error_bound,
        }
    }

    pub fn steps(&self) -> usize {
        match self {
            Self::Omni(s) => s.steps(),
            Self::UnicycleDynamic(s) => s.steps(),
        }
    }

    pub fn horizon_and_step(&self) -> (usize, f64) {
        match self {
            Self::Omni(s) => (s.config.horizon, s.config.step),
            Self::UnicycleDynamic(s) => (s.config.horizon, s.config.step),
        }
    }

    pub fn update(&self) -> crate::core::session::MeasurementUpdate {
        match self {
            Self::Omni(s) => s.update,
            Self::UnicycleDynamic(s) => s.update,
        }
    }

    /// The passive-safety constraint its plans are made under.
    pub fn passive_safety(&self) -> Option<crate::core::config::PassiveSafety> {
        match self {
            Self::Omni(s) => s.config.passive.as_ref().map(|p| p.resolved()),
            Self::UnicycleDynamic(s) => s.config.passive.as_ref().map(|p| p.resolved()),
        }
    }

    /// The passive-safety report: the session once per failure step and mode
    /// (`core::generic::passive`).
    pub fn passive_report(
        &self,
        modes: &[crate::core::session::FailureMode],
    ) -> crate::core::passive::PassiveReport {
        use crate::core::generic::passive::model_passive_report;
        match self {
            Self::Omni(s) => model_passive_report(&crate::core::model::omni::Omni, s, modes),
            Self::UnicycleDynamic(s) => model_passive_report(
                &crate::core::model::unicycle_dynamic::UnicycleDynamic,
                s,
                modes,
            ),
        }
    }
}

/// The defaults of a model's config where the request is silent.
struct Defaults<const NX: usize, const NU: usize> {
    lower: [f64; NU],
    upper: [f64; NU],
    /// v and ω of the dynamic unicycle (its state components 3 and 4).
    state_bounds: Vec<StateBound>,
}

fn omni_defaults() -> Defaults<3, 3> {
    Defaults {
        lower: [-0.5, -0.5, -1.0],
        upper: [0.5, 0.5, 1.0],
        state_bounds: Vec::new(),
    }
}

/// acados' zoRO `diff_drive`: a ∈ [−1, 0.3] m/s², |α| ≤ 2.84 rad/s², v ∈ [0, 1] m/s,
/// |ω| ≤ 1 rad/s.
fn dynamic_defaults() -> Defaults<5, 2> {
    Defaults {
        lower: [-1.0, -2.84],
        upper: [0.3, 2.84],
        state_bounds: vec![
            StateBound {
                component: 3,
                lo: 0.0,
                hi: 1.0,
            },
            StateBound {
                component: 4,
                lo: -1.0,
                hi: 1.0,
            },
        ],
    }
}

/// A [lo, hi] pair of finite numbers within `bound`, lo < hi.
fn range(v: &mut Violations, field: &str, x: &[f64], bound: f64) -> Option<(f64, f64)> {
    let [lo, hi] = v.vector::<2>(field, x, bound)?;
    if lo >= hi {
        v.push(field, format!("lower ({lo}) must be below upper ({hi})"));
        return None;
    }
    Some((lo, hi))
}

/// `config.model` of a generic model: its state bounds (each replacing the default on its
/// component), the fields of other kinds refused.
fn state_bounds(
    v: &mut Violations,
    field: &str,
    kind: ModelKind,
    m: &ModelJson,
    mut bounds: Vec<StateBound>,
) -> Option<Vec<StateBound>> {
    let mut ok = true;
    for (name, given) in [
        ("wheelbase", m.wheelbase.is_some()),
        ("max_steering", m.max_steering.is_some()),
    ] {
        if given {
            v.push(
                format!("{field}/{name}"),
                format!(
                    "{} model has no {name} (it is the ackermann model's)",
                    kind.with_article()
                ),
            );
            ok = false;
        }
    }
    let mut set =
        |name: &str, x: &Option<Vec<f64>>, component: usize, bound: f64, ok: &mut bool| {
            let Some(x) = x else { return };
            match range(v, &format!("{field}/{name}"), x, bound) {
                Some((lo, hi)) => {
                    bounds.retain(|b| b.component != component);
                    bounds.push(StateBound { component, lo, hi });
                }
                None => *ok = false,
            }
        };
    set("heading", &m.heading, 2, limits::MAX_INPUT, &mut ok);
    match kind {
        ModelKind::UnicycleDynamic => {
            set("speed", &m.speed, 3, limits::MAX_INPUT, &mut ok);
            set("yaw_rate", &m.yaw_rate, 4, limits::MAX_INPUT, &mut ok);
        }
        ModelKind::Omni => {
            for (name, given) in [
                ("speed", m.speed.is_some()),
                ("yaw_rate", m.yaw_rate.is_some()),
            ] {
                if given {
                    v.push(
                        format!("{field}/{name}"),
                        format!(
                            "an omni model's {name} is an input: bound it with config.input_bounds"
                        ),
                    );
                    ok = false;
                }
            }
        }
    }
    bounds.sort_by_key(|b| b.component);
    ok.then_some(bounds)
}

/// A field of the unicycle's config that this model does not take: refused, naming it.
fn refuse(v: &mut Violations, field: &str, given: bool, kind: ModelKind, why: &str) -> bool {
    if given {
        v.push(field, format!("{} model {why}", kind.with_article()));
    }
    !given
}

/// The config of a generic model with NX states and NU inputs; every fault names its field.
fn config<const NX: usize, const NU: usize>(
    v: &mut Violations,
    field: &str,
    kind: ModelKind,
    c: &ConfigJson,
    defaults: Defaults<NX, NU>,
) -> Option<ModelConfig<NX, NU>> {
    let f = |name: &str| format!("{field}/{name}");
    let mut ok = true;
    ok &= refuse(
        v,
        &f("input_limits"),
        c.input_limits.is_some(),
        kind,
        "takes U as absolute config.input_bounds, one entry per input (input_limits about u* are the unicycle's)",
    );
    ok &= refuse(
        v,
        &f("acceleration_limits"),
        kind == ModelKind::UnicycleDynamic && c.acceleration_limits.is_some(),
        kind,
        "takes the accelerations as its inputs: bound them with config.input_bounds",
    );
    let rates = match (&c.acceleration_limits, kind) {
        (Some(a), ModelKind::Omni) => {
            let rates = omni_rates(v, &f("acceleration_limits"), a);
            ok &= rates.is_some();
            rates.map(|r| {
                // (NU is 3 for omni.)
                let lo = std::array::from_fn(|i| r.lo[i.min(2)]);
                let hi = std::array::from_fn(|i| r.hi[i.min(2)]);
                crate::core::generic::InputRates { lo, hi }
            })
        }
        _ => None,
    };
    ok &= refuse(
        v,
        &f("operating_point/state"),
        c.operating_point
            .as_ref()
            .is_some_and(|o| o.state.is_some()),
        kind,
        "is linearised about the set's centre (and its nominal plan): it takes no x*",
    );
    let step = match c.step {
        Some(h) => v.number(&f("step"), h, limits::MIN_STEP, limits::MAX_STEP),
        None => Some(0.1),
    };
    let horizon = match c.horizon {
        Some(n) if n == 0 || n > limits::MAX_HORIZON => {
            v.push(
                f("horizon"),
                format!("must be between 1 and {}, got {n}", limits::MAX_HORIZON),
            );
            None
        }
        Some(n) => Some(n as usize),
        None => Some(20),
    };
    let names = kind.inputs().join(", ");
    let (mut lower, mut upper) = (defaults.lower, defaults.upper);
    if let Some(b) = &c.input_bounds {
        let count = |v: &mut Violations, name: &str, x: &[f64]| {
            if x.len() != NU {
                v.push(
                    format!("{field}/input_bounds/{name}"),
                    format!(
                        "{} model has {NU} inputs ({names}): must have exactly {NU} entries, got {}",
                        kind.with_article(),
                        x.len()
                    ),
                );
                return None;
            }
            v.vector::<NU>(
                &format!("{field}/input_bounds/{name}"),
                x,
                limits::MAX_INPUT,
            )
        };
        match (count(v, "lower", &b.lower), count(v, "upper", &b.upper)) {
            (Some(lo), Some(hi)) => {
                if let Some(i) = (0..NU).find(|&i| lo[i] > hi[i]) {
                    v.push(
                        f("input_bounds/lower"),
                        format!(
                            "lower {} ({}) must not exceed upper {} ({})",
                            kind.inputs()[i],
                            lo[i],
                            kind.inputs()[i],
                            hi[i]
                        ),
                    );
                    ok = false;
                }
                (lower, upper) = (lo, hi);
            }
            _ => ok = false,
        }
    }
    let mut operating_input = SVector::<f64, NU>::zeros();
    if let Some(u) = c.operating_point.as_ref().and_then(|o| o.input.as_ref()) {
        match v.vector::<NU>(&f("operating_point/input"), u, limits::MAX_INPUT) {
            Some(u) => operating_input = SVector::from(u),
            None => ok = false,
        }
    }
    let mut position_weight = [1e4, 1e4];
    let mut terminal_weight = [1e6, 1e6];
    let mut input_weight = [1e3; NU];
    if let Some(w) = &c.weights {
        let mut pair = |name: &str, x: &Option<Vec<f64>>, slot: &mut [f64; 2]| {
            if let Some(x) = x {
                match v.vector::<2>(&f(&format!("weights/{name}")), x, limits::MAX_WEIGHT) {
                    Some(w) if w.iter().all(|w| *w >= 0.0) => *slot = w,
                    Some(_) => {
                        v.push(f(&format!("weights/{name}")), "weights must be >= 0");
                        ok = false;
                    }
                    None => ok = false,
                }
            }
        };
        pair("position", &w.position, &mut position_weight);
        pair("terminal", &w.terminal, &mut terminal_weight);
        if let Some(x) = &w.input {
            match v.vector::<NU>(&f("weights/input"), x, limits::MAX_WEIGHT) {
                Some(r) if r.iter().all(|r| *r > 0.0) => input_weight = r,
                Some(_) => {
                    v.push(f("weights/input"), "input weights must be > 0");
                    ok = false;
                }
                None => ok = false,
            }
        }
    }
    let error_bound = match c.error_bound.as_deref() {
        None | Some("tight") => Some(ErrorBoundMode::Tight),
        Some("sound") => Some(ErrorBoundMode::Sound),
        Some(other) => {
            v.push(
                f("error_bound"),
                format!(
                    "{} model is planned with tight or sound; got {other:?} (thesis is the unicycle's reading of the thesis)",
                    kind.with_article()
                ),
            );
            None
        }
    };
    if let Some(l) = c.linearization.as_deref().filter(|l| *l != "current") {
        v.push(
            f("linearization"),
            format!(
                "{} model is linearised about the set's centre: current; got {l:?}",
                kind.with_article()
            ),
        );
        ok = false;
    }
    if let Some(s) = c
        .qp_solver
        .as_deref()
        .filter(|s| !matches!(*s, "auto" | "active_set"))
    {
        v.push(
            f("qp_solver"),
            format!(
                "{} model's QPs go to the active-set method (Clarabel on a numerical failure): auto or active_set; got {s:?}",
                kind.with_article()
            ),
        );
        ok = false;
    }
    let footprint = match &c.footprint {
        Some(fp) => super::footprint::footprint(v, &f("footprint"), fp),
        None => Some(Footprint::Point),
    };
    let bounds = match &c.model {
        Some(m) => state_bounds(v, &f("model"), kind, m, defaults.state_bounds),
        None => Some(defaults.state_bounds),
    };
    let (step, horizon, error_bound, footprint, state_bounds) =
        (step?, horizon?, error_bound?, footprint?, bounds?);
    ok.then(|| ModelConfig {
        step,
        horizon,
        operating_input,
        lower: SVector::from(lower),
        upper: SVector::from(upper),
        state_bounds,
        position_weight,
        terminal_weight,
        input_weight,
        footprint,
        error_bound,
        rates,
        passive: None,
    })
    .and_then(|mut cfg| {
        if let Some(p) = &c.passive_safety {
            cfg.passive = super::model_passive::passive(v, &f("passive_safety"), kind, p, &cfg);
            if cfg.passive.is_none() && p.enabled != Some(false) {
                return None;
            }
        }
        Some(cfg)
    })
}

/// An omni base's `acceleration_limits`: `linear` = [a_min, a_max] on v_x, `lateral` (default
/// `linear`) on v_y, both with a_min ≤ 0 ≤ a_max, and `angular` = α_max ≥ 0 on ω (Nav2's
/// ax, ay and az limits).
fn omni_rates(
    v: &mut Violations,
    field: &str,
    a: &crate::api::json::AccelerationLimitsJson,
) -> Option<crate::core::generic::InputRates<3>> {
    let bound = super::acceleration::MAX_ACCELERATION;
    let mut pair = |name: &str, x: &[f64]| {
        let [lo, hi] = v.vector::<2>(&format!("{field}/{name}"), x, bound)?;
        if !(lo <= 0.0 && 0.0 <= hi) {
            v.push(
                format!("{field}/{name}"),
                format!(
                    "must be [a_min, a_max] with a_min <= 0 <= a_max (m/s^2), got [{lo}, {hi}]"
                ),
            );
            return None;
        }
        Some((lo, hi))
    };
    let linear = pair("linear", &a.linear);
    let lateral = match &a.lateral {
        Some(l) => pair("lateral", l),
        None => linear,
    };
    let angular = v.number(&format!("{field}/angular"), a.angular, 0.0, bound);
    let ((xl, xh), (yl, yh), w) = (linear?, lateral?, angular?);
    Some(crate::core::generic::InputRates {
        lo: [xl, yl, -w],
        hi: [xh, yh, w],
    })
}

fn plan_input<const NX: usize, const NU: usize>(
    v: &mut Violations,
    kind: ModelKind,
    r: &PlanRequestJson,
    defaults: Defaults<NX, NU>,
) -> Option<ModelPlanInput<NX, NU>> {
    let state = zonotope_of::<NX>(v, "/state", &r.state, limits::MAX_COORDINATE);
    let walls = walls(v, "/walls", &r.walls.clone().unwrap_or_default());
    let config = config::<NX, NU>(
        v,
        "/config",
        kind,
        &r.config.clone().unwrap_or_default(),
        defaults,
    );
    let reference = world::reference(v, &r.reference, config.as_ref().map(|c| c.horizon));
    let obstacles = world::obstacles(v, r.obstacles.as_deref().unwrap_or_default());
    let time = super::request::start_time(v, r.time);
    let warm = r.warm_start.as_ref().map(|w| warm_start_of::<NU>(v, w));
    let previous = match &r.previous_input {
        Some(_) if kind == ModelKind::UnicycleDynamic => {
            v.push(
                "/previous_input",
                "a unicycle_dynamic model's inputs are its accelerations: its last speeds are in the state",
            );
            None
        }
        Some(u) => v
            .vector::<NU>("/previous_input", u, limits::MAX_INPUT)
            .map(SVector::from),
        None => None,
    };
    let (state, config, reference, obstacles, time) =
        (state?, config?, reference?, obstacles?, time?);
    let world = World::new(walls, obstacles).with_footprint(config.footprint.clone());
    super::model_passive::rows_within_limit(v, &config, &world);
    world::start_clear(v, &world, time, &state);
    Some(ModelPlanInput {
        state,
        reference,
        world,
        time,
        config,
        warm_start: warm.flatten(),
        previous_input: previous,
    })
}

/// A plan request of a `core::generic` model.
///
/// # Errors
/// Every invalid field.
pub fn plan_request(
    kind: ModelKind,
    r: &PlanRequestJson,
) -> Result<ModelPlanRequest, InvalidRequest> {
    let mut v = Violations::default();
    let value = match kind {
        ModelKind::Omni => plan_input(&mut v, kind, r, omni_defaults()).map(ModelPlanRequest::Omni),
        ModelKind::UnicycleDynamic => {
            plan_input(&mut v, kind, r, dynamic_defaults()).map(ModelPlanRequest::UnicycleDynamic)
        }
    };
    finish(v, value)
}

/// What a session request gives besides its config, already merged with its preset.
pub struct SessionParts<'a> {
    pub initial_state: &'a crate::api::json::ZonotopeJson,
    pub walls: &'a crate::api::json::WallsJson,
    pub obstacles: Option<Vec<crate::core::world::Obstacle>>,
    pub reference: Option<[f64; 2]>,
    pub path: Option<Path>,
    pub config: &'a ConfigJson,
    pub duration: Option<f64>,
    pub measurement: &'a MeasurementJson,
    pub failure: Option<&'a crate::api::json::FailureJson>,
}

fn session_spec<const NX: usize, const NU: usize>(
    v: &mut Violations,
    kind: ModelKind,
    p: &SessionParts<'_>,
    defaults: Defaults<NX, NU>,
) -> Option<ModelSessionSpec<NX, NU>> {
    let initial_state =
        zonotope_of::<NX>(v, "/initial_state", p.initial_state, limits::MAX_COORDINATE);
    let walls = walls(v, "/walls", p.walls);
    let config = config::<NX, NU>(v, "/config", kind, p.config, defaults);
    let g = match &p.measurement.generators {
        Some(g) => generators_of::<NX>(v, "/measurement/generators", g),
        None => Some(DMatrix::zeros(NX, 0)),
    };
    let update = measurement_update(v, p.measurement);
    let steps = match (&config, p.duration) {
        (Some(cfg), Some(d)) => Some(session_steps(v, cfg.step, d)),
        _ => None,
    };
    let failure: Option<Option<Failure>> = p.failure.map(|f| failure(v, f, steps));
    let (initial_state, config, g, update, obstacles, reference, duration) = (
        initial_state?,
        config?,
        g?,
        update?,
        p.obstacles.clone()?,
        p.reference?,
        p.duration?,
    );
    let failure = match failure {
        Some(f) => Some(f?),
        None => None,
    };
    let world = World::new(walls, obstacles).with_footprint(config.footprint.clone());
    super::model_passive::rows_within_limit(v, &config, &world);
    world::start_clear(v, &world, 0.0, &initial_state);
    Some(ModelSessionSpec {
        initial_state,
        reference,
        world,
        path: p.path.clone(),
        config,
        duration,
        measurement_generators: g,
        update,
        measurement_seed: p.measurement.seed.unwrap_or(0),
        failure,
    })
}

/// A session of a `core::generic` model; the violations go to `v`.
pub fn session(
    v: &mut Violations,
    kind: ModelKind,
    parts: &SessionParts<'_>,
) -> Option<ModelSession> {
    match kind {
        ModelKind::Omni => session_spec(v, kind, parts, omni_defaults()).map(ModelSession::Omni),
        ModelKind::UnicycleDynamic => {
            session_spec(v, kind, parts, dynamic_defaults()).map(ModelSession::UnicycleDynamic)
        }
    }
}
