//! The runs of a spec: the cartesian product of its axes (the first axis outermost), each
//! with an index, a stable id and, on a `perturb` axis, its offset. Shards are taken by
//! index, so the set of runs and their ids never depend on how they are executed.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

use super::hash;
use super::metrics::cell;
use super::spec::{Axis, Perturb, Spec};

/// One run of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Position in the grid order (0-based).
    pub index: usize,
    /// `{index:06}-{hash}`: the index, and a hash of the run's overrides.
    pub id: String,
    /// The value index on each axis.
    pub choice: Vec<usize>,
    /// The initial centre's offset (x, y, θ), on a `perturb` axis.
    pub offset: Option<[f64; 3]>,
}

/// `--shard I/N`: the runs whose index is I modulo N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const WHOLE: Self = Self { index: 0, count: 1 };

    pub fn contains(&self, run: usize) -> bool {
        run % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s:?}: expected I/N with 0 <= I < N <= 10000, e.g. 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || count > 10_000 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// Every run of the spec, in grid order.
pub fn runs(spec: &Spec) -> Vec<Run> {
    let sizes: Vec<usize> = spec.axes.iter().map(Axis::values).collect();
    let offsets = perturbations(spec);
    (0..spec.runs())
        .map(|index| {
            // Mixed radix, the last axis fastest.
            let mut choice = vec![0; sizes.len()];
            let mut rest = index;
            for a in (0..sizes.len()).rev() {
                choice[a] = rest % sizes[a];
                rest /= sizes[a];
            }
            let offset = offsets.as_ref().map(|o| o.offset(&choice, &sizes));
            let overrides = overrides(spec, &choice, offset);
            let id = format!(
                "{index:06}-{}",
                &hash::hex(hash::fnv1a64(hash::canonical_json(&overrides).as_bytes()))[..8]
            );
            Run {
                index,
                id,
                choice,
                offset,
            }
        })
        .collect()
}

/// The run's overrides as one JSON object (pointer → value, and `perturb`).
fn overrides(spec: &Spec, choice: &[usize], offset: Option<[f64; 3]>) -> Value {
    let mut map = serde_json::Map::new();
    for (axis, &c) in spec.axes.iter().zip(choice) {
        match axis {
            Axis::Set {
                pointer, values, ..
            } => {
                map.insert(pointer.clone(), values[c].clone());
            }
            Axis::Perturb(_) => {
                let o = offset.unwrap_or_default();
                map.insert("perturb".into(), serde_json::json!([c, o[0], o[1], o[2]]));
            }
        }
    }
    Value::Object(map)
}

/// The parameter columns of runs.csv.
pub fn parameter_columns(spec: &Spec) -> Vec<String> {
    let mut out = Vec::new();
    for axis in &spec.axes {
        match axis {
            Axis::Set { pointer, .. } => out.push(pointer.clone()),
            Axis::Perturb(_) => out.extend(
                ["perturb", "perturb/dx", "perturb/dy", "perturb/dtheta"].map(String::from),
            ),
        }
    }
    out
}

/// The run's cells under [`parameter_columns`]: canonical JSON of each value, strings bare.
pub fn parameter_cells(spec: &Spec, run: &Run) -> Vec<String> {
    let mut out = Vec::new();
    for (axis, &c) in spec.axes.iter().zip(&run.choice) {
        match axis {
            Axis::Set { values, .. } => out.push(match &values[c] {
                Value::String(s) => s.clone(),
                other => hash::canonical_json(other),
            }),
            Axis::Perturb(_) => {
                out.push(c.to_string());
                let o = run.offset.unwrap_or_default();
                out.extend(o.iter().map(|x| cell(&Value::from(*x))));
            }
        }
    }
    out
}

/// The offsets of a `perturb` axis: one ChaCha8 stream, `count` draws for each combination
/// of the axes before it, in grid order (so axes after it, e.g. the mode, share the offset).
struct Perturbations {
    axis: usize,
    perturb: Perturb,
    draws: Vec<[f64; 3]>,
}

fn perturbations(spec: &Spec) -> Option<Perturbations> {
    let (axis, perturb) = spec.axes.iter().enumerate().find_map(|(i, a)| match a {
        Axis::Perturb(p) => Some((i, p.clone())),
        Axis::Set { .. } => None,
    })?;
    let groups: usize = spec.axes[..axis].iter().map(Axis::values).product();
    let mut rng = ChaCha8Rng::seed_from_u64(perturb.seed);
    let (xy, th) = (perturb.xy, perturb.theta);
    let draws = (0..groups * perturb.count)
        .map(|_| {
            [
                rng.random_range(-xy..=xy),
                rng.random_range(-xy..=xy),
                rng.random_range(-th..=th),
            ]
        })
        .collect();
    Some(Perturbations {
        axis,
        perturb,
        draws,
    })
}

impl Perturbations {
    fn offset(&self, choice: &[usize], sizes: &[usize]) -> [f64; 3] {
        let group = choice[..self.axis]
            .iter()
            .zip(sizes)
            .fold(0, |g, (&c, &n)| g * n + c);
        let j = choice[self.axis];
        if self.perturb.nominal {
            if j == 0 {
                return [0.0; 3];
            }
            self.draws[group * self.perturb.count + j - 1]
        } else {
            self.draws[group * self.perturb.count + j]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::spec::parse;

    #[test]
    fn runs_are_the_product_in_order_with_stable_ids() {
        let spec = parse(
            "base: {}\ngrid:\n  - {pointer: /walls/x_max, values: [0.15, 0.19]}\n  - {pointer: /config/error_bound, values: [thesis, tight]}\n",
            false,
        )
        .unwrap();
        let runs = runs(&spec);
        assert_eq!(runs.len(), 4);
        assert_eq!(runs[1].choice, vec![0, 1]);
        assert_eq!(parameter_cells(&spec, &runs[2]), vec!["0.19", "thesis"]);
        assert!(runs[3].id.starts_with("000003-"));
        assert_eq!(runs, super::runs(&spec));
        let ids: std::collections::HashSet<_> = runs.iter().map(|r| r.id.clone()).collect();
        assert_eq!(ids.len(), 4);
    }

    #[test]
    fn perturbations_are_shared_by_later_axes_and_drawn_per_group() {
        let spec = parse(
            "base: {}\ngrid:\n  - {pointer: /scenario, values: [default, wall-0.15]}\n  - perturb: {seed: 7, count: 2, xy: 0.003, theta: 0.02, nominal: true}\n  - {pointer: /config/error_bound, values: [thesis, tight]}\n",
            false,
        )
        .unwrap();
        let runs = runs(&spec);
        assert_eq!(runs.len(), 12);
        assert_eq!(runs[0].offset, Some([0.0; 3]));
        assert_eq!(runs[2].offset, runs[3].offset);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut draw = || {
            [
                rng.random_range(-0.003..=0.003),
                rng.random_range(-0.003..=0.003),
                rng.random_range(-0.02..=0.02),
            ]
        };
        let (a, b, c) = (draw(), draw(), draw());
        assert_eq!(runs[2].offset, Some(a));
        assert_eq!(runs[4].offset, Some(b));
        // The second scenario's first perturbation continues the stream.
        assert_eq!(runs[8].offset, Some(c));
    }

    #[test]
    fn shards_partition_the_runs() {
        let s: Shard = "2/4".parse().unwrap();
        assert!(s.contains(6) && !s.contains(7));
        for bad in ["4/4", "1", "a/2", "0/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
