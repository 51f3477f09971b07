//! The JSON wire model of API.md (v1), shared by the REST transport and the CLI.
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
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<WeightsJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_bound: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linearization: Option<String>,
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
            weights,
            error_bound: pick(self.error_bound, &base.error_bound),
            linearization: pick(self.linearization, &base.linearization),
        }
    }
}

/// POST /v1/plan request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequestJson {
    pub state: ZonotopeJson,
    pub reference: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walls: Option<WallsJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<ConfigJson>,
    /// The previous plan's inputs [v, ω] (`tight` mode): the nominal plan to start from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementJson {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generators: Option<Vec<Vec<f64>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub update: Option<String>,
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
    pub walls: Option<WallsJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<ConfigJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurement: Option<MeasurementJson>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub include_plans: Option<bool>,
}

/// A preset of scenarios.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioJson {
    pub description: String,
    pub source: String,
    pub initial_state: ZonotopeJson,
    pub reference: Vec<f64>,
    pub walls: WallsJson,
    pub config: ConfigJson,
    pub duration: f64,
    pub measurement: MeasurementJson,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverJson {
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
    pub controls: Option<Vec<[f64; 2]>>,
    pub predicted: Option<Vec<ZonotopeJson>>,
    pub model_error: Vec<ZonotopeJson>,
    pub tightening: Vec<[f64; 2]>,
    pub cost: Option<f64>,
    pub solver: SolverJson,
    pub timing_us: TimingJson,
    /// x* used (an addition to the contract: callers stepping their own loop need it).
    pub operating_point: [f64; 3],
    pub error_bound: String,
    /// Which rule produced the plan: direct (sound/thesis), tight, sound_fallback, none.
    pub rule: String,
    /// QPs solved for this plan (trust-region iterations and fallback included).
    pub qp_solves: u32,
    /// The trust-region fraction of the accepted `tight` plan.
    pub trust_region: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionStepJson {
    pub k: usize,
    pub time: f64,
    pub state: ZonotopeJson,
    pub control: [f64; 2],
    pub status: String,
    /// Which rule produced `control`: plan | previous_plan | operating_input.
    pub applied: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanResponseJson>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsJson {
    pub min_position_error: f64,
    pub min_error_step: usize,
    pub steps: usize,
    pub violations: usize,
    pub min_clearance: Option<f64>,
    pub infeasible_steps: usize,
    pub elapsed_ms: f64,
}

/// POST /v1/sessions response 200.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionResponseJson {
    pub steps: Vec<SessionStepJson>,
    pub final_state: ZonotopeJson,
    pub metrics: MetricsJson,
}
