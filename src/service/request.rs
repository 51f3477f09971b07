//! Parse, don't validate: wire requests become domain requests here, or a list of every
//! offending field. Both transports go through these conversions (gRPC maps its messages
//! onto the same wire model first), so both accept and reject exactly the same inputs.

use nalgebra::{DMatrix, DVector};

use super::scenarios::{self, Scenario};
use super::validate::{limits, Violations};
use super::world;
use crate::api::json::{
    ConfigJson, FailureJson, MeasurementJson, PassiveSafetyJson, PlanRequestJson, ScenarioJson,
    SessionRequestJson, WallsJson, ZonotopeJson,
};
use crate::api::FieldViolation;
use crate::core::config::{
    ErrorBoundMode, InputLimits, Linearization, PassiveSafety, PlannerConfig, QpSolverKind, Walls,
    Weights,
};
use crate::core::fail_safe::row_count;
use crate::core::session::{Failure, FailureMode, MeasurementUpdate, SessionSpec};
use crate::core::unicycle::{Input, State};
use crate::core::world::World;
use crate::core::zonotope::Zonotope;

/// A validated POST /v1/plan request.
pub type PlanRequest = crate::core::planner::PlanInput;

/// A validated POST /v1/sessions request.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionRequest {
    pub spec: SessionSpec,
    pub include_plans: bool,
}

/// The request was not acceptable; each violation names its field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid request: {}", .0.iter().map(|v| v.to_string()).collect::<Vec<_>>().join("; "))]
pub struct InvalidRequest(pub Vec<FieldViolation>);

pub(crate) fn finish<T>(v: Violations, value: Option<T>) -> Result<T, InvalidRequest> {
    match value {
        Some(value) if v.is_empty() => Ok(value),
        _ => {
            let mut list = v.into_vec();
            if list.is_empty() {
                list.push(FieldViolation {
                    field: String::new(),
                    message: "invalid request".into(),
                });
            }
            Err(InvalidRequest(list))
        }
    }
}

/// A 3-D zonotope; `max_generators` bounds its generator count.
fn zonotope3(
    v: &mut Violations,
    field: &str,
    z: &ZonotopeJson,
    position_bound: f64,
) -> Option<Zonotope> {
    zonotope_of::<3>(v, field, z, position_bound)
}

/// An N-D zonotope (the state of a model with N states, its heading the third), at most
/// [`limits::MAX_GENERATORS`] generators.
pub(crate) fn zonotope_of<const N: usize>(
    v: &mut Violations,
    field: &str,
    z: &ZonotopeJson,
    position_bound: f64,
) -> Option<Zonotope> {
    let center = v.vector::<N>(&format!("{field}/center"), &z.center, position_bound);
    if let Some(c) = &center {
        v.number(
            &format!("{field}/center/2"),
            c[2],
            -limits::MAX_ANGLE,
            limits::MAX_ANGLE,
        );
    }
    let g = generators_of::<N>(v, &format!("{field}/generators"), &z.generators);
    let (center, g) = (center?, g?);
    Zonotope::new(DVector::from_column_slice(&center), g).ok()
}

fn generators3(v: &mut Violations, field: &str, gens: &[Vec<f64>]) -> Option<DMatrix<f64>> {
    generators_of::<3>(v, field, gens)
}

/// N × m generators, m at most [`limits::MAX_GENERATORS`].
pub(crate) fn generators_of<const N: usize>(
    v: &mut Violations,
    field: &str,
    gens: &[Vec<f64>],
) -> Option<DMatrix<f64>> {
    if !v.at_most(field, "generators", gens.len(), limits::MAX_GENERATORS) {
        return None;
    }
    let mut g = DMatrix::zeros(N, gens.len());
    let mut ok = true;
    for (j, col) in gens.iter().enumerate() {
        match v.vector::<N>(&format!("{field}/{j}"), col, limits::MAX_GENERATOR_ENTRY) {
            Some(c) => g.set_column(j, &nalgebra::SVector::<f64, N>::from(c)),
            None => ok = false,
        }
    }
    ok.then_some(g)
}

pub(crate) fn walls(v: &mut Violations, field: &str, w: &WallsJson) -> Walls {
    let mut wall = |name: &str, x: Option<f64>| -> Option<f64> {
        let x = x?;
        if !x.is_finite() {
            v.push(format!("{field}/{name}"), "must be a finite number or null");
            return None;
        }
        Some(x)
    };
    let walls = Walls::new(
        wall("x_min", w.x_min),
        wall("x_max", w.x_max),
        wall("y_min", w.y_min),
        wall("y_max", w.y_max),
    );
    for (name, x) in [
        ("x_min", walls.x_min),
        ("x_max", walls.x_max),
        ("y_min", walls.y_min),
        ("y_max", walls.y_max),
    ] {
        if let Some(x) = x {
            if x.abs() > limits::MAX_COORDINATE {
                v.push(
                    format!("{field}/{name}"),
                    format!(
                        "must be at most {} in magnitude (or >= 1e20 for no wall), got {x}",
                        limits::MAX_COORDINATE
                    ),
                );
            }
        }
    }
    if let (Some(lo), Some(hi)) = (walls.x_min, walls.x_max) {
        if lo >= hi {
            v.push(format!("{field}/x_min"), "must be below x_max");
        }
    }
    if let (Some(lo), Some(hi)) = (walls.y_min, walls.y_max) {
        if lo >= hi {
            v.push(format!("{field}/y_min"), "must be below y_max");
        }
    }
    walls
}

/// The value named `name` among `options`, or a violation listing them.
/// Sets `target` to the option `given` names, if one is given; `false` (and a violation)
/// if it names none.
fn set_choice<T: Copy>(
    v: &mut Violations,
    field: &str,
    given: &Option<String>,
    options: &[(&str, T)],
    target: &mut T,
) -> bool {
    let Some(name) = given else {
        return true;
    };
    match choice(v, field, name, options) {
        Some(t) => {
            *target = t;
            true
        }
        None => false,
    }
}

fn choice<T: Copy>(
    v: &mut Violations,
    field: &str,
    name: &str,
    options: &[(&str, T)],
) -> Option<T> {
    let found = options.iter().find(|(n, _)| *n == name).map(|(_, t)| *t);
    if found.is_none() {
        let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
        v.push(
            field,
            format!("must be one of {}; got {name:?}", names.join(", ")),
        );
    }
    found
}

/// Config over the Table 6.1 defaults.
pub fn config(v: &mut Violations, field: &str, c: &ConfigJson) -> Option<PlannerConfig> {
    let mut cfg = PlannerConfig::default();
    let mut ok = true;
    if let Some(h) = c.step {
        match v.number(
            &format!("{field}/step"),
            h,
            limits::MIN_STEP,
            limits::MAX_STEP,
        ) {
            Some(h) => cfg.step = h,
            None => ok = false,
        }
    }
    if let Some(n) = c.horizon {
        if n == 0 || n > limits::MAX_HORIZON {
            v.push(
                format!("{field}/horizon"),
                format!("must be between 1 and {}, got {n}", limits::MAX_HORIZON),
            );
            ok = false;
        } else {
            cfg.horizon = n as usize;
        }
    }
    if let Some(op) = &c.operating_point {
        if let Some(s) = &op.state {
            match v.vector::<3>(
                &format!("{field}/operating_point/state"),
                s,
                limits::MAX_COORDINATE,
            ) {
                Some(s) if s[2].abs() <= limits::MAX_ANGLE => {
                    cfg.operating_state = Some(State::from(s))
                }
                Some(_) => {
                    v.push(
                        format!("{field}/operating_point/state/2"),
                        format!("must be at most {} in magnitude", limits::MAX_ANGLE),
                    );
                    ok = false;
                }
                None => ok = false,
            }
        }
        if let Some(u) = &op.input {
            match v.vector::<2>(
                &format!("{field}/operating_point/input"),
                u,
                limits::MAX_INPUT,
            ) {
                Some(u) => cfg.operating_input = Input::from(u),
                None => ok = false,
            }
        }
    }
    if let Some(l) = &c.input_limits {
        let mut limit = |name: &str, x: Option<f64>, slot: &mut f64| {
            if let Some(x) = x {
                match v.positive(
                    &format!("{field}/input_limits/{name}"),
                    x,
                    limits::MAX_INPUT,
                ) {
                    Some(x) => *slot = x,
                    None => ok = false,
                }
            }
        };
        let mut lim: InputLimits = cfg.input_limits;
        limit("dv_max", l.dv_max, &mut lim.dv_max);
        limit("dw_max", l.dw_max, &mut lim.dw_max);
        cfg.input_limits = lim;
    }
    if let Some(b) = &c.input_bounds {
        match super::input_bounds::input_bounds(v, &format!("{field}/input_bounds"), b) {
            Some(b) => cfg.input_bounds = Some(b),
            None => ok = false,
        }
    }
    if let Some(w) = &c.weights {
        let mut weights: Weights = cfg.weights;
        let mut weight = |name: &str, x: &Option<Vec<f64>>, slot: &mut [f64; 2]| {
            if let Some(x) = x {
                let f = format!("{field}/weights/{name}");
                match v.vector::<2>(&f, x, limits::MAX_WEIGHT) {
                    Some(w) if w.iter().all(|w| *w >= 0.0) => *slot = w,
                    Some(_) => {
                        v.push(f, "weights must be >= 0");
                        ok = false;
                    }
                    None => ok = false,
                }
            }
        };
        weight("position", &w.position, &mut weights.position);
        weight("terminal", &w.terminal, &mut weights.terminal);
        weight("input", &w.input, &mut weights.input);
        cfg.weights = weights;
    }
    let modes = [
        ("tight", ErrorBoundMode::Tight),
        ("sound", ErrorBoundMode::Sound),
        ("thesis", ErrorBoundMode::Thesis),
    ];
    let field_of = |name: &str| format!("{field}/{name}");
    ok &= set_choice(
        v,
        &field_of("error_bound"),
        &c.error_bound,
        &modes,
        &mut cfg.error_bound,
    );
    let kinds = [
        ("current", Linearization::Current),
        ("fixed", Linearization::Fixed),
    ];
    let linearization = &mut cfg.linearization;
    ok &= set_choice(
        v,
        &field_of("linearization"),
        &c.linearization,
        &kinds,
        linearization,
    );
    let solvers = QpSolverKind::ALL.map(|k| (k.as_str(), k));
    ok &= set_choice(
        v,
        &field_of("qp_solver"),
        &c.qp_solver,
        &solvers,
        &mut cfg.qp_solver,
    );
    if let Some(a) = &c.acceleration_limits {
        match super::acceleration::acceleration_limits(v, &field_of("acceleration_limits"), a, &cfg)
        {
            Some(a) => cfg.acceleration_limits = Some(a),
            None => ok = false,
        }
    }
    if let Some(p) = c
        .passive_safety
        .as_ref()
        .filter(|p| p.enabled != Some(false))
    {
        match passive_safety(v, &field_of("passive_safety"), p, &cfg) {
            Some(p) => cfg.passive_safety = Some(p),
            None => ok = false,
        }
    }
    if let Some(f) = &c.footprint {
        match super::footprint::footprint(v, &field_of("footprint"), f) {
            Some(f) => cfg.footprint = f,
            None => ok = false,
        }
    }
    if let Some(m) = &c.model {
        match super::motion::model(v, &field_of("model"), m, &cfg) {
            Some(m) => cfg.model = m,
            None => ok = false,
        }
    }
    ok.then_some(cfg)
}

/// `config.passive_safety` under the rest of `cfg`: known failures (default all three),
/// 0 < T with ⌈T/h⌉ ≤ [`limits::MAX_PASSIVE_STEPS`] (default N·h), a sound error bound,
/// and a solver that takes its rows.
fn passive_safety(
    v: &mut Violations,
    field: &str,
    p: &PassiveSafetyJson,
    cfg: &PlannerConfig,
) -> Option<PassiveSafety> {
    let mut ok = true;
    let mut modes = Vec::new();
    match &p.failures {
        Some(list) if list.is_empty() => {
            v.push(
                format!("{field}/failures"),
                "must list at least one of stuck, zero, nominal",
            );
            ok = false;
        }
        Some(list) => {
            for (i, name) in list.iter().enumerate() {
                match FailureMode::KNOWN.into_iter().find(|m| m.as_str() == name) {
                    Some(FailureMode::Brake)
                        if !cfg.acceleration_limits.is_some_and(|a| a.linear[0] < 0.0) =>
                    {
                        v.push(
                            format!("{field}/failures/{i}"),
                            "brake needs config.acceleration_limits with a_min < 0 (without \
                             them the vehicle stops at once: that is zero)",
                        );
                        ok = false;
                    }
                    Some(m) => modes.push(m),
                    None => {
                        v.push(
                            format!("{field}/failures/{i}"),
                            format!("must be stuck, zero, nominal or brake; got {name:?}"),
                        );
                        ok = false;
                    }
                }
            }
        }
        None => modes.extend(FailureMode::ALL),
    }
    let horizon = passive_horizon(v, field, p.horizon, (cfg.horizon, cfg.step));
    ok &= horizon.is_some();
    let horizon = horizon.unwrap_or(cfg.horizon as f64 * cfg.step);
    if cfg.error_bound == ErrorBoundMode::Thesis {
        v.push(
            field,
            "needs error_bound sound or tight: the thesis bound is not a valid bound",
        );
        ok = false;
    }
    if cfg.qp_solver == QpSolverKind::Riccati {
        v.push(
            field,
            "the riccati solver takes stage rows only; use auto, active_set or clarabel",
        );
        ok = false;
    }
    ok.then(|| PassiveSafety::new(&modes, horizon))
}

/// `passive_safety.horizon` T of a plan of N steps of h: given, in (0, 64 h]; else N·h (at
/// most 64 h). `None` (the fault pushed to `v`) when out of range.
pub(super) fn passive_horizon(
    v: &mut Violations,
    field: &str,
    given: Option<f64>,
    (horizon, step): (usize, f64),
) -> Option<f64> {
    let most = limits::MAX_PASSIVE_STEPS as f64 * step;
    match given {
        Some(t) => v.positive(&format!("{field}/horizon"), t, most),
        None => Some((horizon as f64 * step).min(most)),
    }
}

/// The passive-safety rows of a plan in `world` under `cfg` stay within
/// [`limits::MAX_PASSIVE_ROWS`] (they grow as N·⌈T/h⌉·(walls + 2·obstacles)).
pub(crate) fn passive_rows_within_limit(v: &mut Violations, cfg: &PlannerConfig, world: &World) {
    let Some(p) = &cfg.passive_safety else {
        return;
    };
    let walls = world.walls.len();
    let rows = row_count(
        p,
        cfg.horizon,
        cfg.step,
        &cfg.operating_input,
        walls,
        &world.obstacles,
    ) + if p.has(FailureMode::Brake) {
        // One brake row per wall and obstacle at every predicted step.
        (cfg.horizon + 1) * (walls + world.obstacles.len())
    } else {
        0
    };
    if rows > limits::MAX_PASSIVE_ROWS {
        v.push(
            "/config/passive_safety",
            format!(
                "needs {rows} QP rows for N = {}, T = {} s and {walls} walls and {} obstacles; at most {} (shorten T or N)",
                cfg.horizon,
                p.horizon,
                world.obstacles.len(),
                limits::MAX_PASSIVE_ROWS
            ),
        );
    }
}

impl TryFrom<PlanRequestJson> for PlanRequest {
    type Error = InvalidRequest;

    fn try_from(r: PlanRequestJson) -> Result<Self, Self::Error> {
        let mut v = Violations::default();
        let state = zonotope3(&mut v, "/state", &r.state, limits::MAX_COORDINATE);
        let walls = walls(&mut v, "/walls", &r.walls.unwrap_or_default());
        let config = config(&mut v, "/config", &r.config.unwrap_or_default());
        let reference = world::reference(&mut v, &r.reference, config.as_ref().map(|c| c.horizon));
        let obstacles = world::obstacles(&mut v, r.obstacles.as_deref().unwrap_or_default());
        let time = start_time(&mut v, r.time);
        let warm_start = r.warm_start.as_ref().map(|w| warm_start(&mut v, w));
        let previous_input = r
            .previous_input
            .as_ref()
            .map(|u| super::acceleration::previous_input(&mut v, "/previous_input", u));
        let value = match (state, reference, config, obstacles, time) {
            (Some(state), Some(reference), Some(config), Some(obstacles), Some(time)) => {
                let world = World::new(walls, obstacles).with_footprint(config.footprint.clone());
                world::start_clear(&mut v, &world, time, &state);
                passive_rows_within_limit(&mut v, &config, &world);
                Some(PlanRequest {
                    state,
                    reference,
                    walls,
                    obstacles: world.obstacles,
                    time,
                    config,
                    warm_start: warm_start.flatten(),
                    previous_input: previous_input.flatten(),
                })
            }
            _ => None,
        };
        finish(v, value)
    }
}

/// The time of the request's state set (s, default 0).
pub(crate) fn start_time(v: &mut Violations, t: Option<f64>) -> Option<f64> {
    v.number("/time", t.unwrap_or(0.0), 0.0, limits::MAX_TIME)
}

/// 1..=64 inputs [v, ω]; fitted to the horizon later (truncated or padded with the last).
fn warm_start(v: &mut Violations, w: &[Vec<f64>]) -> Option<Vec<Input>> {
    warm_start_of::<2>(v, w)
}

/// 1..=64 inputs of N entries each (the model's); the first faulty one is named.
pub(crate) fn warm_start_of<const N: usize>(
    v: &mut Violations,
    w: &[Vec<f64>],
) -> Option<Vec<nalgebra::SVector<f64, N>>> {
    if w.is_empty() || w.len() as u64 > limits::MAX_HORIZON {
        v.push(
            "/warm_start",
            format!(
                "must have between 1 and {} inputs, got {}",
                limits::MAX_HORIZON,
                w.len()
            ),
        );
        return None;
    }
    w.iter()
        .enumerate()
        .map(|(j, u)| {
            v.vector::<N>(&format!("/warm_start/{j}"), u, limits::MAX_INPUT)
                .map(nalgebra::SVector::from)
        })
        .collect()
}

fn measurement(
    v: &mut Violations,
    m: &MeasurementJson,
) -> (Option<DMatrix<f64>>, Option<MeasurementUpdate>) {
    // (The seed is any u64; serde has checked it.)
    let g = m
        .generators
        .as_ref()
        .map_or(Some(DMatrix::zeros(3, 0)), |g| {
            generators3(v, "/measurement/generators", g)
        });
    (g, measurement_update(v, m))
}

/// `measurement.update`: `replace` (default) or `intersect`.
pub(crate) fn measurement_update(
    v: &mut Violations,
    m: &MeasurementJson,
) -> Option<MeasurementUpdate> {
    match m.update.as_deref() {
        None | Some("replace") => Some(MeasurementUpdate::Replace),
        Some("intersect") => Some(MeasurementUpdate::Intersect),
        Some(other) => {
            v.push(
                "/measurement/update",
                format!("must be replace or intersect; got {other:?}"),
            );
            None
        }
    }
}

/// The request's measurement field by field over the preset's.
pub(crate) fn merged_measurement(r: &SessionRequestJson, base: &ScenarioJson) -> MeasurementJson {
    match &r.measurement {
        Some(m) => MeasurementJson {
            generators: m
                .generators
                .clone()
                .or_else(|| base.measurement.generators.clone()),
            update: m.update.clone().or_else(|| base.measurement.update.clone()),
            seed: m.seed.or(base.measurement.seed),
        },
        None => base.measurement.clone(),
    }
}

/// A session's path and goal: the request's reference or path replaces the preset's target,
/// whichever it has (not both).
pub(crate) fn session_target(
    v: &mut Violations,
    r: &SessionRequestJson,
    base: &ScenarioJson,
) -> (Option<crate::core::config::Path>, Option<[f64; 2]>) {
    if r.reference.is_some() && r.path.is_some() {
        v.push(
            "/path",
            "give either reference or path, not both (a path's last waypoint is the goal)",
        );
    }
    let path_json = match (&r.reference, &r.path) {
        (_, Some(p)) => Some(p),
        (Some(_), None) => None,
        (None, None) => base.path.as_ref(),
    };
    let path = path_json.and_then(|p| world::path(v, p));
    let reference = match (&path, path_json) {
        (Some(p), _) => Some(p.goal()),
        (None, Some(_)) => None,
        (None, None) => v.vector::<2>(
            "/reference",
            r.reference.as_ref().unwrap_or(&base.reference),
            limits::MAX_COORDINATE,
        ),
    };
    (path, reference)
}

/// K = round(duration / h), which must lie in 1..=[`limits::MAX_STEPS`].
pub(crate) fn session_steps(v: &mut Violations, step: f64, duration: f64) -> f64 {
    let k = (duration / step).round();
    if k < 1.0 || k > limits::MAX_STEPS as f64 {
        v.push(
            "/duration",
            format!(
                "duration / step must round to between 1 and {} steps, got {k}",
                limits::MAX_STEPS
            ),
        );
    }
    k
}

/// `failure`: a step in 0..K and a known mode.
pub(crate) fn failure(v: &mut Violations, f: &FailureJson, steps: Option<f64>) -> Option<Failure> {
    let mode = match f.mode.as_str() {
        "nominal" => Some(FailureMode::Nominal),
        "zero" => Some(FailureMode::Zero),
        "stuck" => Some(FailureMode::Stuck),
        "brake" => Some(FailureMode::Brake),
        other => {
            v.push(
                "/failure/mode",
                format!("must be nominal, zero, stuck or brake; got {other:?}"),
            );
            None
        }
    };
    let at_step = match steps {
        Some(k) if f.at_step as f64 >= k => {
            v.push(
                "/failure/at_step",
                format!(
                    "must be below the number of steps K = {k}, got {}",
                    f.at_step
                ),
            );
            None
        }
        _ => Some(f.at_step as usize),
    };
    Some(Failure {
        at_step: at_step?,
        mode: mode?,
    })
}

impl SessionRequest {
    /// Resolves the named scenario (default `"default"`) and overlays the request.
    ///
    /// # Errors
    /// Every invalid field, including an unknown scenario name.
    pub fn from_json(r: SessionRequestJson) -> Result<Self, InvalidRequest> {
        let name = r.scenario.as_deref().unwrap_or(scenarios::DEFAULT);
        let Some(Scenario { spec: base, .. }) = scenarios::get(name) else {
            let mut v = Violations::default();
            v.push(
                "/scenario",
                format!(
                    "unknown scenario {name:?}; known: {}",
                    scenarios::names().collect::<Vec<_>>().join(", ")
                ),
            );
            return finish::<Self>(v, None);
        };
        Self::from_preset(r, base)
    }

    /// [`Self::from_json`] over the preset `base` (a motion-model preset adapted to the
    /// unicycle by `super::any_session`).
    ///
    /// # Errors
    /// Every invalid field.
    pub(crate) fn from_preset(
        r: SessionRequestJson,
        base: &ScenarioJson,
    ) -> Result<Self, InvalidRequest> {
        let mut v = Violations::default();
        let initial = r.initial_state.as_ref().unwrap_or(&base.initial_state);
        let initial_state = zonotope3(&mut v, "/initial_state", initial, limits::MAX_COORDINATE);
        let (path, reference) = session_target(&mut v, &r, base);
        let walls = walls(&mut v, "/walls", r.walls.as_ref().unwrap_or(&base.walls));
        let obstacles = world::obstacles(&mut v, r.obstacles.as_ref().unwrap_or(&base.obstacles));
        let merged = r.config.clone().unwrap_or_default().overlay(&base.config);
        let config = config(&mut v, "/config", &merged);
        let duration = v.positive("/duration", r.duration.unwrap_or(base.duration), 1e6);
        let m = merged_measurement(&r, base);
        let (generators, update) = measurement(&mut v, &m);
        let steps = match (&config, duration) {
            (Some(cfg), Some(d)) => Some(session_steps(&mut v, cfg.step, d)),
            _ => None,
        };
        let failure = r.failure.as_ref().and_then(|f| failure(&mut v, f, steps));
        if let (Some(start), Some(obstacles)) = (&initial_state, &obstacles) {
            let footprint = config.as_ref().map(|c| c.footprint.clone());
            let world =
                World::new(walls, obstacles.clone()).with_footprint(footprint.unwrap_or_default());
            world::start_clear(&mut v, &world, 0.0, start);
            if let Some(cfg) = &config {
                passive_rows_within_limit(&mut v, cfg, &world);
            }
        }
        let value = match (
            initial_state,
            reference,
            config,
            duration,
            generators,
            update,
            obstacles,
        ) {
            (
                Some(initial_state),
                Some(reference),
                Some(config),
                Some(duration),
                Some(g),
                Some(u),
                Some(obstacles),
            ) => Some(SessionRequest {
                spec: SessionSpec {
                    initial_state,
                    reference,
                    walls,
                    obstacles,
                    path,
                    config,
                    duration,
                    measurement_generators: g,
                    update: u,
                    measurement_seed: m.seed.unwrap_or(0),
                    failure,
                },
                include_plans: r.include_plans.unwrap_or(false),
            }),
            _ => None,
        };
        finish(v, value)
    }
}
