//! The JSON wire model (v1, see `openapi.yaml`), shared by the REST transport and the CLI.
//! Requests reject unknown fields; every field the contract calls optional is `Option`.

use serde::{Deserialize, Serialize};

/// Zonotope (5.1): `generators` are the columns of G, each as long as `center`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZonotopeJson {
    pub center: Vec<f64>,
    #[serde(default)]
    pub generators: Vec<Vec<f64>>,
}

/// Walls (4.4); `null`/absent or |value| ≥ 1e20 is no wall.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallsJson {
    #[serde(default)]
    pub x_min: Option<f64>,
    #[serde(default)]
    pub x_max: Option<f64>,
    #[serde(default)]
    pub y_min: Option<f64>,
    #[serde(default)]
    pub y_max: Option<f64>,
}

/// An obstacle (docs/api.md, "Obstacles, time and paths"); `kind` picks the shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleJson {
    /// The free side is normal · p ≤ offset.
    HalfPlane { normal: Vec<f64>, offset: f64 },
    /// A convex polygon, vertices [x, y] in either orientation.
    Polygon {
        vertices: Vec<Vec<f64>>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<Vec<f64>>,
    },
    Disc {
        center: Vec<f64>,
        radius: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<Vec<f64>>,
    },
}

/// A plan's target: one point [x, y], or one per predicted step [[x, y], ...].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ReferenceJson {
    Point(Vec<f64>),
    PerStep(Vec<Vec<f64>>),
}

/// Waypoints a session follows instead of `reference`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathJson {
    pub waypoints: Vec<Vec<f64>>,
    /// Default 0.05 m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub switch_radius: Option<f64>,
    /// m/s, in (0, 100]: predicted step j aims at the point reached at t_{k+j} at this speed
    /// (docs/api.md, "Paths at a speed"); absent: waypoint by waypoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPointJson {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputLimitsJson {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dv_max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dw_max: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsJson {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terminal: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<Vec<f64>>,
}

/// A non-negative whole number, also written as a float (`4.0`), which JSON Schema counts as
/// an integer too.
fn whole_number<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
    use serde::de::Error;
    let Some(n) = Option::<serde_json::Number>::deserialize(d)? else {
        return Ok(None);
    };
    if let Some(u) = n.as_u64() {
        return Ok(Some(u));
    }
    match n.as_f64() {
        Some(f) if f.fract() == 0.0 && (0.0..=1e15).contains(&f) => Ok(Some(f as u64)),
        _ => Err(D::Error::custom(format!(
            "invalid value: {n}, expected a whole number >= 0"
        ))),
    }
}

/// A required [`whole_number`].
fn whole<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    use serde::de::Error;
    whole_number(d)?.ok_or_else(|| D::Error::custom("expected a whole number >= 0, got null"))
}

/// Config: every field optional; defaults are thesis Table 6.1.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigJson {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_number"
    )]
    pub horizon: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operating_point: Option<OperatingPointJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_limits: Option<InputLimitsJson>,
    /// Absolute bounds on u = (v, ω); when given they are U, and `input_limits` no longer
    /// applies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_bounds: Option<InputBoundsJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<WeightsJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_bound: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linearization: Option<String>,
    /// `auto` (default), `clarabel` or `active_set`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qp_solver: Option<String>,
    /// Passive safety as a constraint (docs/error-bounds.md, "Passive safety"); off when
    /// absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub passive_safety: Option<PassiveSafetyJson>,
    /// The vehicle's body about the reference point (docs/footprint.md); a point when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub footprint: Option<FootprintJson>,
    /// Limits on consecutive inputs (docs/acceleration-limits.md); none when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration_limits: Option<AccelerationLimitsJson>,
    /// The motion model (docs/ackermann.md); the unicycle when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelJson>,
}

/// `config.model`: `{"kind": "unicycle"}`, `{"kind": "ackermann", "wheelbase": L,
/// "max_steering": δ_max}` (m, rad), `{"kind": "omni"}` or `{"kind": "unicycle_dynamic"}`
/// (docs/motion-models.md), the last two with optional state bounds.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelJson {
    pub kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheelbase: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steering: Option<f64>,
    /// `omni`, `unicycle_dynamic`: [θ_min, θ_max] (rad), a bound on every predicted
    /// heading (docs/motion-models.md, "State bounds").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading: Option<Vec<f64>>,
    /// `unicycle_dynamic`: [v_min, v_max] (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<Vec<f64>>,
    /// `unicycle_dynamic`: [ω_min, ω_max] (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_rate: Option<Vec<f64>>,
}

/// `config.input_bounds`: `{"lower": [v, ω], "upper": [v, ω]}` (m/s, rad/s).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputBoundsJson {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

/// `config.acceleration_limits`: `{"linear": [a_min, a_max], "angular": alpha_max}` (m/s²,
/// rad/s²).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccelerationLimitsJson {
    pub linear: Vec<f64>,
    pub angular: f64,
    /// `omni`: [a_min, a_max] (m/s²) on v_y (default `linear`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateral: Option<Vec<f64>>,
}

/// `config.footprint`: `{"kind": "disc", "radius": r}` or `{"kind": "polygon", "vertices":
/// [[x, y], ...]}` in the body frame (m; x ahead, y to the left).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootprintJson {
    /// `point`, `disc` or `polygon`.
    pub kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertices: Option<Vec<Vec<f64>>>,
}

/// `config.passive_safety`: the failures every predicted set must survive, for T seconds.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassiveSafetyJson {
    /// Any of `stuck`, `zero`, `nominal` (default: all three).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failures: Option<Vec<String>>,
    /// T (s); default N·h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizon: Option<f64>,
    /// `false` plans without it (turns a preset's off); default true.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub enabled: Option<bool>,
}

/// The passive-safety constraint a reply was planned under, resolved: the failures and T.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PassiveSafetyEchoJson {
    pub failures: Vec<String>,
    /// T (s).
    pub horizon: f64,
}

impl ConfigJson {
    /// Field-by-field overlay: values set in `self` win over `base`.
    pub fn overlay(self, base: &ConfigJson) -> ConfigJson {
        fn pick<T: Clone>(a: Option<T>, b: &Option<T>) -> Option<T> {
            a.or_else(|| b.clone())
        }
        let op = match (self.operating_point, &base.operating_point) {
            (Some(a), Some(b)) => Some(OperatingPointJson {
                state: pick(a.state, &b.state),
                input: pick(a.input, &b.input),
            }),
            (a, b) => a.or_else(|| b.clone()),
        };
        let limits = match (self.input_limits, &base.input_limits) {
            (Some(a), Some(b)) => Some(InputLimitsJson {
                dv_max: a.dv_max.or(b.dv_max),
                dw_max: a.dw_max.or(b.dw_max),
            }),
            (a, b) => a.or_else(|| b.clone()),
        };
        let weights = match (self.weights, &base.weights) {
            (Some(a), Some(b)) => Some(WeightsJson {
                position: pick(a.position, &b.position),
                terminal: pick(a.terminal, &b.terminal),
                input: pick(a.input, &b.input),
            }),
            (a, b) => a.or_else(|| b.clone()),
        };
        ConfigJson {
            step: self.step.or(base.step),
            horizon: self.horizon.or(base.horizon),
            operating_point: op,
            input_limits: limits,
            input_bounds: pick(self.input_bounds, &base.input_bounds),
            weights,
            error_bound: pick(self.error_bound, &base.error_bound),
            linearization: pick(self.linearization, &base.linearization),
            qp_solver: pick(self.qp_solver, &base.qp_solver),
            passive_safety: match (self.passive_safety, &base.passive_safety) {
                (Some(a), Some(b)) => Some(PassiveSafetyJson {
                    failures: pick(a.failures, &b.failures),
                    horizon: a.horizon.or(b.horizon),
                    enabled: a.enabled.or(b.enabled),
                }),
                (a, b) => a.or_else(|| b.clone()),
            },
            footprint: pick(self.footprint, &base.footprint),
            acceleration_limits: pick(self.acceleration_limits, &base.acceleration_limits),
            model: pick(self.model, &base.model),
        }
    }
}

/// POST /v1/plan request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequestJson {
    pub state: ZonotopeJson,
    pub reference: ReferenceJson,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walls: Option<WallsJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<ObstacleJson>>,
    /// The time of `state` (s, default 0): where moving obstacles are.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<ConfigJson>,
    /// The previous plan's inputs [v, ω] (`tight` mode): the nominal plan to start from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<Vec<Vec<f64>>>,
    /// The last applied input [v, ω], which the first input's acceleration limits are
    /// against (ignored without `config.acceleration_limits`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub previous_input: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementJson {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generators: Option<Vec<Vec<f64>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub update: Option<String>,
    /// Seeds the `intersect` measurement noise (default 0), so runs repeat.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_number"
    )]
    pub seed: Option<u64>,
}

/// An actuation failure injected into a session.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailureJson {
    #[serde(deserialize_with = "whole")]
    pub at_step: u64,
    pub mode: String,
}

/// POST /v1/sessions request: every field optional; the scenario supplies the rest.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionRequestJson {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<ZonotopeJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PathJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walls: Option<WallsJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<ObstacleJson>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<ConfigJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurement: Option<MeasurementJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub include_plans: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<FailureJson>,
}

/// A preset of scenarios.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioJson {
    pub description: String,
    pub source: String,
    pub initial_state: ZonotopeJson,
    /// The goal (with a `path`, its last waypoint).
    pub reference: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PathJson>,
    pub walls: WallsJson,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleJson>,
    pub config: ConfigJson,
    pub duration: f64,
    pub measurement: MeasurementJson,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverJson {
    /// The solver of the returned QP (`clarabel` after an active-set fallback).
    pub name: String,
    pub iterations: u32,
    pub solve_time_us: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingJson {
    pub error_estimation: f64,
    pub solve: f64,
    pub total: f64,
}

/// POST /v1/plan response 200.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanResponseJson {
    pub status: String,
    /// u_j, j < N: (v, ω) for the unicycle and the Ackermann vehicle, (v_x, v_y, ω) for
    /// `omni`, (a, α) for `unicycle_dynamic`.
    pub controls: Option<Vec<Vec<f64>>>,
    /// An Ackermann vehicle's steering angle δ_j (rad) of each control (absent for a
    /// unicycle): its inputs are (v_j, δ_j), `controls` holds (v_j, ω_j).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steering: Option<Vec<f64>>,
    pub predicted: Option<Vec<ZonotopeJson>>,
    pub model_error: Vec<ZonotopeJson>,
    pub tightening: Vec<[f64; 2]>,
    pub cost: Option<f64>,
    pub solver: SolverJson,
    pub timing_us: TimingJson,
    /// x* used (an addition to the contract: callers stepping their own loop need it), one
    /// entry per state.
    pub operating_point: Vec<f64>,
    pub error_bound: String,
    /// Which rule produced the plan: direct (sound/thesis), tight, sound_fallback, none.
    pub rule: String,
    /// QPs solved for this plan (trust-region iterations and fallback included).
    pub qp_solves: u32,
    /// The trust-region fraction of the accepted `tight` plan.
    pub trust_region: Option<f64>,
    /// The passive-safety constraint the plan was made under (null: off).
    #[serde(default)]
    pub passive_safety: Option<PassiveSafetyEchoJson>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionStepJson {
    pub k: usize,
    pub time: f64,
    pub state: ZonotopeJson,
    /// u_k applied (the model's inputs).
    pub control: Vec<f64>,
    /// An Ackermann vehicle's steering angle δ (rad) of `control` (absent for a unicycle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steering: Option<f64>,
    pub status: String,
    /// Which rule produced `control`: plan | previous_plan | stop | operating_input | failure.
    pub applied: String,
    /// Whether `control` carries a certificate (`certificate` is plan, previous_plan or stop).
    pub certified: bool,
    /// What certifies `control`: plan | previous_plan | stop | none | failure.
    pub certificate: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanResponseJson>,
    /// With `intersect`: the simulated vehicle (its whole state: [x, y, θ], and [v, ω] for
    /// `unicycle_dynamic`) and the measured point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_state: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurement: Option<Vec<f64>>,
    /// The target this step's plan aimed at (a path's current waypoint).
    pub target: [f64; 2],
    /// A sound lower bound on the least signed distance (m) from the step's swept set (X_k
    /// to X_{k+1} under the applied input, in continuous time) to the walls and obstacles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsJson {
    pub min_position_error: f64,
    pub min_error_step: usize,
    pub steps: usize,
    pub violations: usize,
    pub min_clearance: Option<f64>,
    pub infeasible_steps: usize,
    /// Steps whose applied input had no certificate (`certificate: none`).
    pub uncertified_steps: usize,
    pub elapsed_ms: f64,
    /// Mean full widths of the interval hulls of X_0..X_K: [x, y, θ].
    pub mean_width: Vec<f64>,
    /// `intersect`: states whose X_k misses the true state, and updates that fell back to M.
    pub estimate_misses: usize,
    pub estimate_resets: usize,
    /// QPs solved over the run (trust-region iterates and fallbacks included).
    pub qp_solves: usize,
    /// The same QPs by the solver that produced each outcome.
    pub qp_solves_by_solver: QpSolvesJson,
    /// Active-set solves that failed numerically and were solved by Clarabel instead.
    pub qp_fallbacks: u64,
    /// With a `failure`: the first step after it whose true position crosses a wall (or
    /// null), the same for the set X_k, and the least clearances over the N steps after it.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    pub failure_first_crossing_step: Option<Option<usize>>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    pub failure_set_first_crossing_step: Option<Option<usize>>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    pub failure_min_clearance_horizon: Option<Option<f64>>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    pub failure_min_true_clearance_horizon: Option<Option<f64>>,
    /// With a `failure`: the first obstacle the vehicle touched after it was moving.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure_struck_by_moving_obstacle: Option<bool>,
    /// With a `path` (docs/api.md, "Paths at a speed"): k·h of the first X_k whose centre is
    /// within `switch_radius` of the last waypoint (s; null: never), and the largest and the
    /// mean distance from the centres of X_0..X_K to the polyline from the start (m).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    pub time_to_path_end: Option<Option<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_path_distance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_path_distance: Option<f64>,
}

/// QPs per solver: every solver name is present, 0 when it did not run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct QpSolvesJson {
    pub clarabel: u64,
    pub active_set: u64,
    #[serde(default)]
    pub riccati: u64,
}

/// POST /v1/sessions response 200.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionResponseJson {
    pub steps: Vec<SessionStepJson>,
    pub final_state: ZonotopeJson,
    pub metrics: MetricsJson,
    /// The passive-safety constraint the run planned under (null: off).
    #[serde(default)]
    pub passive_safety: Option<PassiveSafetyEchoJson>,
}

/// A key that is present (possibly `null`) deserialises to `Some(value)`; an absent key
/// stays `None` through `#[serde(default)]`.
fn present<'de, D, T>(d: D) -> Result<Option<Option<T>>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    Option::<T>::deserialize(d).map(Some)
}

/// A constrained convex generator (thesis eq. 5.11): {G ξ + c : A ξ = b, ξ ∈ C_1 × … × C_p}.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CcgJson {
    pub center: Vec<f64>,
    /// The columns of G.
    #[serde(default)]
    pub generators: Vec<Vec<f64>>,
    /// A ξ = b (rows of A); absent: no constraints.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constraints: Option<ConstraintsJson>,
    /// The generator columns split into consecutive blocks; absent: one `inf` block (a
    /// zonotope, or a constrained zonotope with constraints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<Vec<BlockJson>>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsJson {
    pub matrix: Vec<Vec<f64>>,
    pub vector: Vec<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockJson {
    /// `inf` (unit l_inf ball) or `2` (unit l_2 ball).
    pub norm: String,
    #[serde(deserialize_with = "whole")]
    pub size: u64,
}

/// The heading interval [θ_n − d, θ_n + d].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadingJson {
    pub nominal: f64,
    pub deviation: f64,
}

/// `input` as an object: a speed and an interval of angular velocities.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertainInputJson {
    pub speed: f64,
    pub angular_velocity: Vec<f64>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_number"
    )]
    pub samples: Option<u64>,
}

/// `input`: `[v, ω]` or `{"speed", "angular_velocity": [min, max], "samples"}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PropagationInputJson {
    Known(Vec<f64>),
    Uncertain(UncertainInputJson),
}

/// By the JSON type (array or object), so an error names what is wrong inside the chosen
/// form (an unknown key, a missing speed) instead of "did not match any variant".
impl<'de> Deserialize<'de> for PropagationInputJson {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        match serde_json::Value::deserialize(d)? {
            v @ serde_json::Value::Array(_) => serde_json::from_value(v)
                .map(Self::Known)
                .map_err(|e| D::Error::custom(format!("[v, ω]: {e}"))),
            v @ serde_json::Value::Object(_) => {
                serde_json::from_value(v).map(Self::Uncertain).map_err(|e| {
                    D::Error::custom(format!("{{speed, angular_velocity, samples}}: {e}"))
                })
            }
            other => Err(D::Error::custom(format!(
                "must be [v, ω] or {{\"speed\", \"angular_velocity\", \"samples\"}}, got {other}"
            ))),
        }
    }
}

/// POST /v1/propagate request (§5.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropagateRequestJson {
    pub position_set: CcgJson,
    pub heading: HeadingJson,
    pub input: PropagationInputJson,
    pub step: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_number"
    )]
    pub directions: Option<u64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxJson {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

/// One propagated set T = S ⊕ Z ⊕ L (5.29) for one ω value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PropagatedSetJson {
    pub angular_velocity: f64,
    pub set: CcgJson,
    pub bounding_box: BoxJson,
    pub polygon: Vec<[f64; 2]>,
    /// The heading interval after the step.
    pub heading: HeadingJson,
}

/// The sound set for every ω in the requested interval (the thesis only samples ω).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvelopeJson {
    /// [ω_min, ω_max].
    pub angular_velocity: [f64; 2],
    pub set: CcgJson,
    pub bounding_box: BoxJson,
    pub polygon: Vec<[f64; 2]>,
    pub heading: HeadingJson,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PropagateTimingJson {
    pub build: f64,
    pub polygon: f64,
    pub total: f64,
}

/// POST /v1/propagate response 200.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PropagateResponseJson {
    pub sets: Vec<PropagatedSetJson>,
    pub envelope: Option<EnvelopeJson>,
    pub model: String,
    pub timing_us: PropagateTimingJson,
}

/// POST /v1/verify request: a plan request plus the sampling of the Monte-Carlo check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerifyRequestJson {
    pub state: ZonotopeJson,
    pub reference: ReferenceJson,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walls: Option<WallsJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<ObstacleJson>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<ConfigJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<Vec<Vec<f64>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub previous_input: Option<Vec<f64>>,
    /// Trajectories of each kind (default 10 000).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_number"
    )]
    pub samples: Option<u64>,
    /// Seeds the sampling (default 0), so results repeat.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_number"
    )]
    pub seed: Option<u64>,
    /// Instants per step at which every trajectory is checked against the walls and
    /// obstacles, by the exact flow between the samples (default 20; 1: sample times only).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "whole_number"
    )]
    pub instants: Option<u64>,
    /// Also run every failure of passive safety from every predicted set of the plan (the
    /// plan's `config.passive_safety`, else all three over N·h): `passive` in the reply.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub passive: Option<bool>,
}

/// One failure's continuations from every predicted set of a verified plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContinuationCheckJson {
    pub failure: String,
    /// T (s).
    pub horizon: f64,
    /// Trajectories drawn (starts per set × predicted sets).
    pub trajectories: usize,
    /// Trajectories that touched a wall or an obstacle at some instant.
    pub crossings: usize,
    pub least_clearance: Option<f64>,
    /// The first crossing: the predicted step j it started from.
    pub first_crossing_step: Option<usize>,
    /// ... and the seconds after t_{k+j} at which it touched.
    pub first_crossing_after: Option<f64>,
}

/// The check at one horizon index j.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorizonCheckJson {
    pub j: usize,
    /// Fraction of samples driven by the planned inputs that lie in X_{k+j} (null without
    /// a plan).
    pub inside_planned: Option<f64>,
    /// Fraction of samples driven by random inputs in U that lie in the all-input tube.
    pub inside_tube: f64,
    /// The largest distance (m) of a sample's position from the set's (x, y) projection.
    pub worst_excursion: f64,
    pub excursion_planned: Option<f64>,
    pub excursion_tube: f64,
}

/// POST /v1/verify response 200.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerifyResponseJson {
    pub plan: PlanResponseJson,
    pub samples: usize,
    pub seed: u64,
    /// Instants per step at which the walls and obstacles were checked.
    pub instants: usize,
    /// The error-bound mode whose L builds the all-input tube (`sound` for `tight` plans).
    pub tube_error_bound: String,
    pub per_step: Vec<HorizonCheckJson>,
    /// Samples (of both kinds) whose position crossed a wall or entered an obstacle at some
    /// instant (`instants` per step, the sample times included).
    pub wall_crossings: usize,
    pub wall_crossings_planned: Option<usize>,
    pub wall_crossings_tube: usize,
    /// With `passive`: one entry per failure (null otherwise).
    #[serde(default)]
    pub passive: Option<Vec<ContinuationCheckJson>>,
}
