//! The sweep spec (docs/api.md, "Sweeps"): YAML or JSON text to a checked [`Spec`]. Every
//! error names its field and, where the text shows it, its line.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::hash;
use super::metrics::METRIC_COLUMNS;

/// Largest spec file read.
pub const MAX_SPEC_BYTES: usize = 1 << 20;
/// Most runs one spec may expand to (1,000 perturbed starts × 16 scenarios × 3 modes fits).
pub const MAX_RUNS: usize = 100_000;
/// Most values one grid axis may list (or perturbations / repeats it may ask for).
pub const MAX_VALUES_PER_AXIS: usize = 10_000;
/// Most grid axes.
pub const MAX_AXES: usize = 16;

/// The spec file as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecJson {
    /// A POST /v1/sessions request: a preset (`scenario`) and/or any of its fields.
    base: Value,
    /// The axes, outermost first.
    grid: Vec<AxisJson>,
    #[serde(default)]
    summary: Option<SummaryJson>,
    #[serde(default)]
    plot: Option<PlotJson>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisJson {
    #[serde(default)]
    pointer: Option<String>,
    #[serde(default)]
    values: Option<Vec<Value>>,
    #[serde(default)]
    perturb: Option<Perturb>,
    #[serde(default)]
    repeat: Option<RepeatJson>,
}

/// Seeded uniform offsets of the initial state's centre, as tests/it/tight_performance.rs
/// draws them (ChaCha8: x, y in ±`xy`, then θ in ±`theta`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturb {
    pub seed: u64,
    pub count: usize,
    pub xy: f64,
    pub theta: f64,
    /// Also run the unperturbed start, as perturbation 0 (drawing nothing).
    #[serde(default)]
    pub nominal: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RepeatJson {
    count: usize,
    #[serde(default)]
    first_seed: u64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SummaryJson {
    metrics: Vec<SummaryMetricJson>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SummaryMetricJson {
    metric: String,
    /// `max` or `min`: which end is the worst.
    worst: String,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlotJson {
    /// A grid axis's pointer (or `perturb`).
    x: String,
    /// A metric column.
    y: String,
    /// A grid axis's pointer; default `/config/error_bound` when the grid has it.
    #[serde(default)]
    series: Option<String>,
}

/// One axis of the grid.
#[derive(Debug, Clone, PartialEq)]
pub enum Axis {
    /// The request value at `pointer` takes each value in turn. `replicate`: a noise seed
    /// (`repeat`), pooled in the summary rather than a group of its own.
    Set {
        pointer: String,
        values: Vec<Value>,
        replicate: bool,
    },
    /// Perturbed initial centres (pooled in the summary).
    Perturb(Perturb),
}

impl Axis {
    /// How many values the axis takes.
    pub fn values(&self) -> usize {
        match self {
            Self::Set { values, .. } => values.len(),
            Self::Perturb(p) => p.count + usize::from(p.nominal),
        }
    }

    /// The parameter's name in runs.csv and in `plot`.
    pub fn name(&self) -> &str {
        match self {
            Self::Set { pointer, .. } => pointer,
            Self::Perturb(_) => "perturb",
        }
    }

    /// Whether runs differing only here belong to one summary group.
    pub fn pooled(&self) -> bool {
        matches!(
            self,
            Self::Set {
                replicate: true,
                ..
            } | Self::Perturb(_)
        )
    }
}

/// Which end of a metric is the worst.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Worst {
    Max,
    Min,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SummaryMetric {
    pub metric: String,
    pub worst: Worst,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    pub x: String,
    pub y: String,
    pub series: Option<String>,
}

/// A checked spec.
#[derive(Debug, Clone)]
pub struct Spec {
    pub base: Value,
    pub axes: Vec<Axis>,
    pub summary: Vec<SummaryMetric>,
    pub plot: PlotSpec,
    /// The spec as canonical JSON (keys sorted), the same for its YAML and JSON spellings.
    pub canonical: String,
    /// FNV-1a 64 of `canonical` and the zonoplan version, in hex: the journal's guard.
    pub hash: String,
    /// The spec file's text, to place errors found later (a run's request) on a line.
    pub text: String,
}

impl Spec {
    pub fn runs(&self) -> usize {
        self.axes.iter().map(Axis::values).product()
    }
}

/// A spec error: what and where (`field` a JSON pointer into the spec, `line` 1-based).
#[derive(Debug, Clone, PartialEq)]
pub struct SpecError {
    pub field: String,
    pub line: Option<usize>,
    pub message: String,
}

impl SpecError {
    fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            line: None,
            message: message.into(),
        }
    }

    /// This error with the line of the first line of `text` that contains `needle`, if the
    /// error has no line yet.
    pub fn at_text(mut self, text: &str, needle: &str) -> Self {
        if self.line.is_none() && !needle.is_empty() {
            self.line = text.lines().position(|l| l.contains(needle)).map(|i| i + 1);
        }
        self
    }

    /// The one line the CLI prints, prefixed with the file name.
    pub fn describe(&self, file: &str) -> String {
        let line = self.line.map_or(String::new(), |l| format!(" line {l}"));
        let field = if self.field.is_empty() {
            String::new()
        } else {
            format!(" at {}", self.field)
        };
        format!("{file}{line}{field}: {}", self.message)
    }
}

/// Parses a spec: YAML unless `json` (a `.json` file), then checks it.
///
/// # Errors
/// The first problem found, with its field and line.
pub fn parse(text: &str, json: bool) -> Result<Spec, SpecError> {
    if text.len() > MAX_SPEC_BYTES {
        return Err(SpecError::new(
            "",
            format!(
                "the spec is {} bytes; at most {MAX_SPEC_BYTES} are read",
                text.len()
            ),
        ));
    }
    let (raw, value): (SpecJson, Value) = if json {
        let de = &mut serde_json::Deserializer::from_str(text);
        let raw = serde_path_to_error::deserialize(de).map_err(|e| {
            let line = e.inner().line();
            SpecError {
                field: path_pointer(e.path()),
                line: (line > 0).then_some(line),
                message: e.inner().to_string(),
            }
        })?;
        let value = serde_json::from_str(text).map_err(|e| SpecError::new("", e.to_string()))?;
        (raw, value)
    } else {
        let de = serde_yaml_ng::Deserializer::from_str(text);
        let raw = serde_path_to_error::deserialize(de).map_err(|e| SpecError {
            field: path_pointer(e.path()),
            line: e.inner().location().map(|l| l.line()),
            message: e.inner().to_string(),
        })?;
        let value = serde_yaml_ng::from_str(text).map_err(|e| SpecError::new("", e.to_string()))?;
        (raw, value)
    };
    let canonical = hash::canonical_json(&value);
    let hash = hash::hex(hash::fnv1a64(
        format!("zonoplan {} {canonical}", env!("CARGO_PKG_VERSION")).as_bytes(),
    ));
    check(raw, canonical, hash, text).map_err(|e| {
        // An error found after parsing names a field: place it on the line of its key.
        let key = e
            .field
            .rsplit('/')
            .find(|k| k.parse::<usize>().is_err())
            .unwrap_or_default()
            .to_string();
        e.at_text(text, &key)
    })
}

fn path_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    path.iter()
        .filter_map(|s| match s {
            Segment::Seq { index } => Some(format!("/{index}")),
            Segment::Map { key } => Some(format!("/{key}")),
            Segment::Enum { variant } => Some(format!("/{variant}")),
            Segment::Unknown => None,
        })
        .collect()
}

fn check(raw: SpecJson, canonical: String, hash: String, text: &str) -> Result<Spec, SpecError> {
    if !raw.base.is_object() {
        return Err(SpecError::new(
            "/base",
            "must be a session request object (POST /v1/sessions), e.g. {scenario: default}",
        ));
    }
    if raw.grid.is_empty() {
        return Err(SpecError::new(
            "/grid",
            "the grid is empty; give at least one axis",
        ));
    }
    if raw.grid.len() > MAX_AXES {
        return Err(SpecError::new(
            "/grid",
            format!("{} axes; at most {MAX_AXES} are allowed", raw.grid.len()),
        ));
    }
    let mut axes = Vec::new();
    for (i, a) in raw.grid.into_iter().enumerate() {
        let axis = axis(i, a)?;
        if axes.iter().any(|b: &Axis| b.name() == axis.name()) {
            return Err(SpecError::new(
                format!("/grid/{i}"),
                format!("{} is already an axis", axis.name()),
            ));
        }
        axes.push(axis);
    }
    let mut runs: usize = 1;
    for a in &axes {
        runs = runs.saturating_mul(a.values());
    }
    if runs > MAX_RUNS {
        return Err(SpecError::new(
            "/grid",
            format!(
                "the grid expands to {runs} runs; at most {MAX_RUNS} are allowed per spec (split it)"
            ),
        ));
    }
    let summary = match raw.summary {
        None => vec![SummaryMetric {
            metric: "min_position_error".into(),
            worst: Worst::Max,
        }],
        Some(s) => summary(s)?,
    };
    let plot = plot(raw.plot, &axes)?;
    Ok(Spec {
        base: raw.base,
        axes,
        summary,
        plot,
        canonical,
        hash,
        text: text.to_string(),
    })
}

fn axis(i: usize, a: AxisJson) -> Result<Axis, SpecError> {
    let field = format!("/grid/{i}");
    let too_many = |n: usize, what: &str| {
        SpecError::new(
            format!("{field}/{what}"),
            format!("{n} values; at most {MAX_VALUES_PER_AXIS} per axis"),
        )
    };
    let axis = match (a.pointer, a.values, a.perturb, a.repeat) {
        (Some(pointer), Some(values), None, None) => {
            if !pointer.starts_with('/') {
                return Err(SpecError::new(
                    format!("{field}/pointer"),
                    format!("{pointer:?} is not a JSON pointer (it starts with /)"),
                ));
            }
            if values.len() > MAX_VALUES_PER_AXIS {
                return Err(too_many(values.len(), "values"));
            }
            Axis::Set {
                pointer,
                values,
                replicate: false,
            }
        }
        (None, None, Some(p), None) => {
            if p.count > MAX_VALUES_PER_AXIS {
                return Err(too_many(p.count, "perturb/count"));
            }
            for (name, x) in [("xy", p.xy), ("theta", p.theta)] {
                if !(x.is_finite() && (0.0..=1.0).contains(&x)) {
                    return Err(SpecError::new(
                        format!("{field}/perturb/{name}"),
                        format!("must be between 0 and 1, got {x}"),
                    ));
                }
            }
            Axis::Perturb(p)
        }
        (None, None, None, Some(r)) => {
            if r.count > MAX_VALUES_PER_AXIS {
                return Err(too_many(r.count, "repeat/count"));
            }
            let seeds = (0..r.count as u64)
                .map(|k| r.first_seed.checked_add(k).map(Value::from))
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| {
                    SpecError::new(
                        format!("{field}/repeat/first_seed"),
                        "first_seed + count overflows a 64-bit seed",
                    )
                })?;
            Axis::Set {
                pointer: "/measurement/seed".into(),
                values: seeds,
                replicate: true,
            }
        }
        _ => {
            return Err(SpecError::new(
                field,
                "an axis is one of {pointer, values}, {perturb: {...}} or {repeat: {...}}",
            ))
        }
    };
    if axis.values() == 0 {
        return Err(SpecError::new(
            format!("/grid/{i}"),
            format!("axis {} has no values", axis.name()),
        ));
    }
    Ok(axis)
}

fn metric_column(field: &str, name: &str) -> Result<(), SpecError> {
    if METRIC_COLUMNS.contains(&name) {
        Ok(())
    } else {
        Err(SpecError::new(
            field,
            format!(
                "unknown metric {name:?}; known: {}",
                METRIC_COLUMNS.join(", ")
            ),
        ))
    }
}

fn summary(s: SummaryJson) -> Result<Vec<SummaryMetric>, SpecError> {
    let mut out = Vec::new();
    for (i, m) in s.metrics.into_iter().enumerate() {
        metric_column(&format!("/summary/metrics/{i}/metric"), &m.metric)?;
        let worst = match m.worst.as_str() {
            "max" => Worst::Max,
            "min" => Worst::Min,
            other => {
                return Err(SpecError::new(
                    format!("/summary/metrics/{i}/worst"),
                    format!("must be max or min, got {other:?}"),
                ))
            }
        };
        out.push(SummaryMetric {
            metric: m.metric,
            worst,
        });
    }
    Ok(out)
}

fn plot(p: Option<PlotJson>, axes: &[Axis]) -> Result<PlotSpec, SpecError> {
    let has = |name: &str| axes.iter().any(|a| a.name() == name);
    let Some(p) = p else {
        // The outermost axis against e_p, per mode when the grid has modes.
        return Ok(PlotSpec {
            x: axes[0].name().to_string(),
            y: "min_position_error".into(),
            series: has("/config/error_bound").then(|| "/config/error_bound".into()),
        });
    };
    if !has(&p.x) {
        return Err(SpecError::new(
            "/plot/x",
            format!("{:?} is not a grid axis", p.x),
        ));
    }
    metric_column("/plot/y", &p.y)?;
    let series = match p.series {
        Some(s) if !has(&s) => {
            return Err(SpecError::new(
                "/plot/series",
                format!("{s:?} is not a grid axis"),
            ))
        }
        Some(s) => Some(s),
        None => has("/config/error_bound").then(|| "/config/error_bound".into()),
    };
    Ok(PlotSpec {
        x: p.x,
        y: p.y,
        series,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = "base: {scenario: default}\ngrid:\n  - pointer: /walls/x_max\n    values: [0.15, 0.19]\n  - repeat: {count: 3}\n";

    #[test]
    fn yaml_and_json_spellings_hash_alike() {
        let y = parse(OK, false).unwrap();
        let j = parse(
            r#"{"grid": [{"pointer": "/walls/x_max", "values": [0.15, 0.19]}, {"repeat": {"count": 3}}], "base": {"scenario": "default"}}"#,
            true,
        )
        .unwrap();
        assert_eq!(y.hash, j.hash);
        assert_eq!(y.runs(), 6);
        assert_eq!(y.plot.x, "/walls/x_max");
    }

    #[test]
    fn errors_name_field_and_line() {
        let e = parse("base: {scenario: default}\ngrid: []\n", false).unwrap_err();
        assert_eq!(e.field, "/grid");
        let e = parse(
            "base: {scenario: default}\ngrid:\n  - pointer: /x\n    values: 3\n",
            false,
        )
        .unwrap_err();
        assert_eq!(e.field, "/grid/0/values");
        assert_eq!(e.line, Some(4), "{e:?}");
        let e = parse(
            "base: {}\ngrid:\n  - {pointer: /a, values: [1]}\nsummary: {metrics: [{metric: e_p, worst: max}]}\n",
            false,
        )
        .unwrap_err();
        assert!(e.message.contains("unknown metric"), "{e:?}");
    }

    #[test]
    fn the_run_limit_is_enforced() {
        let e = parse(
            "base: {}\ngrid:\n  - repeat: {count: 1000}\n  - perturb: {seed: 1, count: 1000, xy: 0.001, theta: 0}\n",
            false,
        )
        .unwrap_err();
        assert!(e.message.contains("1000000 runs"), "{e:?}");
        assert!(e.message.contains(&MAX_RUNS.to_string()), "{e:?}");
    }
}
