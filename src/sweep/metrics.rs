//! A session's metrics (docs/api.md, the `metrics` object of POST /v1/sessions) as the cells
//! of one runs.csv row: nested fields flattened by their pointer below `metrics`
//! (`mean_width/0`), null or absent as an empty cell. `elapsed_ms` is left out: it is the
//! one metric that differs between two runs of the same request, and runs.csv is
//! byte-identical whatever `--jobs` and the sharding (the journal keeps the time).

use serde_json::Value;

use crate::api::render;
use crate::core::session::SessionMetrics;

/// The metric columns of runs.csv, in order.
pub const METRIC_COLUMNS: &[&str] = &[
    "min_position_error",
    "min_error_step",
    "steps",
    "violations",
    "min_clearance",
    "infeasible_steps",
    "uncertified_steps",
    "mean_width/0",
    "mean_width/1",
    "mean_width/2",
    "estimate_misses",
    "estimate_resets",
    "qp_solves",
    "qp_solves_by_solver/clarabel",
    "qp_solves_by_solver/active_set",
    "qp_solves_by_solver/riccati",
    "qp_fallbacks",
    "failure_first_crossing_step",
    "failure_set_first_crossing_step",
    "failure_min_clearance_horizon",
    "failure_min_true_clearance_horizon",
    "failure_struck_by_moving_obstacle",
    "time_to_path_end",
    "max_path_distance",
    "mean_path_distance",
];

/// One cell per [`METRIC_COLUMNS`] entry.
pub fn cells(m: &SessionMetrics) -> Vec<String> {
    let value = serde_json::to_value(render::metrics(m)).unwrap_or(Value::Null);
    METRIC_COLUMNS
        .iter()
        .map(|c| value.pointer(&format!("/{c}")).map_or(String::new(), cell))
        .collect()
}

/// A JSON value as a CSV cell's text (numbers in their shortest round-trip form).
pub fn cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every field of the metrics object (with a failure and a path, so that all are present)
    /// has a column, except the elapsed time.
    #[test]
    fn the_columns_are_the_metrics_object() {
        let req = crate::service::SessionRequest::from_json(crate::api::json::SessionRequestJson {
            scenario: Some("default".into()),
            duration: Some(0.5),
            path: Some(crate::api::json::PathJson {
                waypoints: vec![vec![0.15, 2.0]],
                switch_radius: None,
                speed: Some(0.4),
            }),
            failure: Some(crate::api::json::FailureJson {
                at_step: 1,
                mode: "zero".into(),
            }),
            ..Default::default()
        })
        .unwrap();
        let out = crate::service::PlannerService::default()
            .run_session(&req, |_| std::ops::ControlFlow::Continue(()))
            .unwrap();
        let value = serde_json::to_value(render::metrics(&out.metrics)).unwrap();
        let mut leaves = Vec::new();
        flatten(&value, String::new(), &mut leaves);
        leaves.retain(|l| l != "elapsed_ms");
        assert_eq!(leaves, METRIC_COLUMNS);
        assert_eq!(cells(&out.metrics).len(), METRIC_COLUMNS.len());
    }

    /// docs/sweep-spec.schema.json lists the same metric columns.
    #[test]
    fn the_schema_names_the_same_columns() {
        let schema: Value = serde_json::from_str(include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/docs/sweep-spec.schema.json"
        )))
        .unwrap();
        let listed: Vec<&str> = schema["$defs"]["metric"]["enum"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(Value::as_str)
            .collect();
        assert_eq!(listed, METRIC_COLUMNS);
    }

    fn flatten(v: &Value, at: String, out: &mut Vec<String>) {
        let join = |k: &str| {
            if at.is_empty() {
                k.to_string()
            } else {
                format!("{at}/{k}")
            }
        };
        match v {
            Value::Object(m) => m.iter().for_each(|(k, x)| flatten(x, join(k), out)),
            Value::Array(a) => a
                .iter()
                .enumerate()
                .for_each(|(i, x)| flatten(x, join(&i.to_string()), out)),
            _ => out.push(at),
        }
    }
}
