//! `zonoplan sweep merge --out DIR SHARD_DIR...`: the shards of one spec, each complete, into
//! one directory that looks as if the sweep had run unsharded (same runs.csv, byte for byte).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::expand::{self, Shard};
use super::journal::{self, Journal};
use super::{load_spec, output, SPEC_COPY};

/// Merges `shards` into `out`.
///
/// # Errors
/// Naming the directories: a mismatched spec, a duplicated or missing shard, an incomplete
/// shard, or an I/O error.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<(), String> {
    let first = shards
        .first()
        .ok_or("sweep merge needs shard directories")?;
    let spec = load_spec(&first.join(SPEC_COPY))?;
    let runs = expand::runs(&spec);
    let mut by_index: BTreeMap<usize, &PathBuf> = BTreeMap::new();
    let mut count = None;
    for dir in shards {
        let h = journal::read_header(dir)?;
        if h.spec_hash != spec.hash {
            return Err(format!(
                "{} holds another spec (hash {}) than {} (hash {}): refusing to merge them",
                dir.display(),
                h.spec_hash,
                first.display(),
                spec.hash
            ));
        }
        let shard: Shard = h
            .shard
            .parse()
            .map_err(|e| format!("{}: {e}", dir.display()))?;
        match count {
            None => count = Some((shard.count, dir)),
            Some((n, other)) if n != shard.count => {
                return Err(format!(
                    "{} is a shard of {} but {} of {n}: refusing to merge them",
                    dir.display(),
                    shard.count,
                    other.display()
                ))
            }
            Some(_) => {}
        }
        if let Some(other) = by_index.insert(shard.index, dir) {
            return Err(format!(
                "{} and {} are both shard {shard}: give each shard once",
                other.display(),
                dir.display()
            ));
        }
    }
    let n = count.map_or(0, |(n, _)| n);
    let missing: Vec<String> = (0..n)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "missing shard(s) {} of {n}: give every shard's directory",
            missing.join(", ")
        ));
    }
    let mut records = BTreeMap::new();
    for (&index, dir) in &by_index {
        let shard = Shard { index, count: n };
        let header = journal::header(&spec.hash, shard, runs.len());
        let loaded = journal::load(dir, &header, &runs)?.unwrap_or_default();
        let want = runs.iter().filter(|r| shard.contains(r.index)).count();
        let have = loaded.records.len();
        if have != want || !loaded.dropped.is_empty() {
            return Err(format!(
                "{} (shard {shard}) is incomplete: {have} of {want} runs journaled, {} bad lines; rerun that shard",
                dir.display(),
                loaded.dropped.len()
            ));
        }
        records.extend(loaded.records);
    }
    std::fs::create_dir_all(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let copy = out.join(SPEC_COPY);
    std::fs::write(&copy, format!("{}\n", spec.canonical))
        .map_err(|e| format!("writing {}: {e}", copy.display()))?;
    let header = journal::header(&spec.hash, Shard::WHOLE, runs.len());
    Journal::create(out, &header, records.values())?.sync()?;
    output::write_all(out, &spec, &runs, &records)?;
    println!(
        "sweep merge: {n} shards, {} runs; wrote {}",
        records.len(),
        ["runs.csv", "summary.md", "plot.svg"]
            .map(|f| out.join(f).display().to_string())
            .join(", ")
    );
    Ok(())
}
