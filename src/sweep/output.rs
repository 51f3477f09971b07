//! The sweep's outputs in DIR, made from the journal's records in grid order: runs.csv
//! (one row per run), summary.md (per grid group: count, median, worst) and plot.svg.

use std::collections::BTreeMap;
use std::path::Path;

use super::expand::{parameter_cells, parameter_columns, Run};
use super::journal::Record;
use super::metrics::METRIC_COLUMNS;
use super::spec::{Axis, Spec, Worst};
use crate::plot::{sweep_svg, SweepSeries};

/// One finished run with its cells.
struct Row<'a> {
    run: &'a Run,
    record: &'a Record,
    params: Vec<String>,
}

impl Row<'_> {
    fn metric(&self, name: &str) -> Option<f64> {
        let i = METRIC_COLUMNS.iter().position(|c| *c == name)?;
        metric_value(&self.record.metrics[i])
    }

    /// The value of parameter `name` (an axis's name), as its runs.csv cell.
    fn param(&self, spec: &Spec, name: &str) -> Option<&str> {
        let cols = parameter_columns(spec);
        let i = cols.iter().position(|c| c == name)?;
        Some(self.params[i].as_str())
    }
}

/// A metric cell as a number (`true`/`false` as 1/0); empty cells are none.
fn metric_value(cell: &str) -> Option<f64> {
    match cell {
        "true" => Some(1.0),
        "false" => Some(0.0),
        c => c.parse().ok(),
    }
}

/// Writes runs.csv, summary.md and plot.svg for `records` (every run of the shard).
///
/// # Errors
/// An I/O error, naming the file; a plot that cannot be drawn.
pub fn write_all(
    dir: &Path,
    spec: &Spec,
    runs: &[Run],
    records: &BTreeMap<usize, Record>,
) -> Result<(), String> {
    let rows: Vec<Row> = records
        .values()
        .filter_map(|r| runs.get(r.index).map(|run| (run, r)))
        .map(|(run, record)| Row {
            run,
            record,
            params: parameter_cells(spec, run),
        })
        .collect();
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| format!("writing {}: {e}", path.display()))
    };
    write("runs.csv", csv(spec, &rows))?;
    write("summary.md", summary(spec, &rows))?;
    write("plot.svg", plot(spec, &rows)?)
}

/// RFC 4180: a cell with a comma, quote or line break is quoted, quotes doubled.
fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn csv_line(cells: impl IntoIterator<Item = String>) -> String {
    let mut line = cells
        .into_iter()
        .map(|c| csv_cell(&c))
        .collect::<Vec<_>>()
        .join(",");
    line.push('\n');
    line
}

fn csv(spec: &Spec, rows: &[Row]) -> String {
    let header = ["id".to_string()]
        .into_iter()
        .chain(parameter_columns(spec))
        .chain(["status".to_string()])
        .chain(METRIC_COLUMNS.iter().map(|c| c.to_string()));
    let mut out = csv_line(header);
    for r in rows {
        out.push_str(&csv_line(
            [r.run.id.clone()]
                .into_iter()
                .chain(r.params.iter().cloned())
                .chain([r.record.status.clone()])
                .chain(r.record.metrics.iter().cloned()),
        ));
    }
    out
}

/// Six significant digits, integers as integers.
fn number(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        return format!("{x:.0}");
    }
    let magnitude = x.abs().log10().floor();
    let decimals = (5.0 - magnitude).clamp(0.0, 12.0) as usize;
    format!("{x:.decimals$}")
}

fn median(mut xs: Vec<f64>) -> Option<f64> {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(xs[n / 2]),
        _ => Some(0.5 * (xs[n / 2 - 1] + xs[n / 2])),
    }
}

/// The names of the axes that are (`true`) or are not pooled, in grid order.
fn axis_names(spec: &Spec, pooled: bool) -> Vec<&str> {
    spec.axes
        .iter()
        .filter(|a| a.pooled() == pooled)
        .map(Axis::name)
        .collect()
}

/// Runs grouped by the values of the axes not pooled, in grid order.
fn groups<'r, 'a>(spec: &Spec, rows: &'r [Row<'a>]) -> Vec<(Vec<String>, Vec<&'r Row<'a>>)> {
    let keys = axis_names(spec, false);
    let mut out: Vec<(Vec<String>, Vec<&Row>)> = Vec::new();
    for r in rows {
        let key: Vec<String> = keys
            .iter()
            .map(|k| r.param(spec, k).unwrap_or_default().to_string())
            .collect();
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, members)) => members.push(r),
            None => out.push((key, vec![r])),
        }
    }
    out
}

fn summary(spec: &Spec, rows: &[Row]) -> String {
    let (keys, pooled) = (axis_names(spec, false), axis_names(spec, true));
    let errors = rows.iter().filter(|r| r.record.status != "ok").count();
    let mut out = format!(
        "# Sweep summary\n\nSpec hash {}; {} runs, {} with an error. Grouped by {}{}.\n\n",
        spec.hash,
        rows.len(),
        errors,
        if keys.is_empty() {
            "nothing (one group)".to_string()
        } else {
            keys.join(", ")
        },
        if pooled.is_empty() {
            String::new()
        } else {
            format!("; pooled over {}", pooled.join(", "))
        }
    );
    let mut header = String::from("|");
    let mut rule = String::from("|");
    for k in &keys {
        header.push_str(&format!(" {k} |"));
        rule.push_str("---|");
    }
    header.push_str(" runs |");
    rule.push_str("---:|");
    for m in &spec.summary {
        let worst = match m.worst {
            Worst::Max => "max",
            Worst::Min => "min",
        };
        header.push_str(&format!(" {0} median | {0} worst ({worst}) |", m.metric));
        rule.push_str("---:|---:|");
    }
    out.push_str(&header);
    out.push('\n');
    out.push_str(&rule);
    out.push('\n');
    for (key, members) in groups(spec, rows) {
        let mut line = String::from("|");
        for k in &key {
            line.push_str(&format!(" {k} |"));
        }
        line.push_str(&format!(" {} |", members.len()));
        for m in &spec.summary {
            let xs: Vec<f64> = members.iter().filter_map(|r| r.metric(&m.metric)).collect();
            let worst = match m.worst {
                Worst::Max => xs.iter().copied().reduce(f64::max),
                Worst::Min => xs.iter().copied().reduce(f64::min),
            };
            let show = |x: Option<f64>| x.map_or("-".to_string(), number);
            line.push_str(&format!(
                " {} | {} |",
                show(median(xs.clone())),
                show(worst)
            ));
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// The plot's x of each row: the parameter as a number, or, for a parameter that is not
/// one (a scenario name), its position among the axis's values (listed in the x label).
fn plot(spec: &Spec, rows: &[Row]) -> Result<String, String> {
    let p = &spec.plot;
    let raw: Vec<&str> = rows
        .iter()
        .map(|r| r.param(spec, &p.x).unwrap_or_default())
        .collect();
    let numeric = raw.iter().all(|c| c.parse::<f64>().is_ok());
    let mut categories: Vec<&str> = Vec::new();
    for c in &raw {
        if !categories.contains(c) {
            categories.push(c);
        }
    }
    let x_of = |c: &str| -> f64 {
        if numeric {
            c.parse().unwrap_or_default()
        } else {
            categories.iter().position(|k| *k == c).unwrap_or_default() as f64
        }
    };
    let mut series: Vec<(String, Vec<[f64; 2]>)> = Vec::new();
    for (r, c) in rows.iter().zip(&raw) {
        let Some(y) = r.metric(&p.y).filter(|y| y.is_finite()) else {
            continue;
        };
        let label = p
            .series
            .as_deref()
            .and_then(|s| r.param(spec, s))
            .unwrap_or_default()
            .to_string();
        let point = [x_of(c), y];
        match series.iter_mut().find(|(l, _)| *l == label) {
            Some((_, pts)) => pts.push(point),
            None => series.push((label, vec![point])),
        }
    }
    let series: Vec<SweepSeries> = series
        .into_iter()
        .map(|(label, runs)| {
            let mut xs: Vec<f64> = runs.iter().map(|p| p[0]).collect();
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            let medians = xs
                .iter()
                .filter_map(|&x| {
                    let ys = runs.iter().filter(|p| p[0] == x).map(|p| p[1]).collect();
                    median(ys).map(|y| [x, y])
                })
                .collect();
            SweepSeries {
                label,
                runs,
                medians,
            }
        })
        .collect();
    let x_label = if numeric {
        p.x.clone()
    } else {
        let listed: Vec<String> = categories
            .iter()
            .enumerate()
            .map(|(i, c)| format!("{i} {c}"))
            .collect();
        let listed = listed.join(", ");
        // A long list would run off the figure: runs.csv has the names.
        if listed.len() <= 110 {
            format!("{}: {listed}", p.x)
        } else {
            format!(
                "{}: index of the value in grid order (runs.csv names it)",
                p.x
            )
        }
    };
    let title = format!("{} against {}", p.y, p.x);
    sweep_svg(&title, &x_label, &p.y, &series)
        .map(|f| f.svg)
        .map_err(|e| format!("plot.svg: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_quoted_when_they_must_be() {
        assert_eq!(csv_cell("a,b"), "\"a,b\"");
        assert_eq!(csv_cell("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(csv_cell("0.15"), "0.15");
    }

    #[test]
    fn numbers_keep_six_significant_digits() {
        assert_eq!(number(0.000755123), "0.000755123");
        assert_eq!(number(1.860234), "1.86023");
        assert_eq!(number(30.0), "30");
        assert_eq!(median(vec![3.0, 1.0, 2.0, 10.0]), Some(2.5));
    }
}
