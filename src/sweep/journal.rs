//! The journal of finished runs (DIR/journal.jsonl) that makes a sweep resumable: a header
//! line naming the spec (by hash) and the shard, then one line per finished run, each line
//! `JSON<TAB>checksum` (FNV-1a 64 of the JSON, hex). A line that is torn (the process killed
//! mid-write) or edited fails its checksum: it is reported and its run redone, never used.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::expand::{Run, Shard};
use super::hash;

pub const FILE: &str = "journal.jsonl";
const FORMAT: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub zonoplan_sweep_journal: u32,
    pub spec_hash: String,
    pub shard: String,
    /// Runs in the whole grid.
    pub runs: usize,
}

/// One finished run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    pub index: usize,
    pub id: String,
    /// `ok`, or `error: ...` when the service refused to finish the session.
    pub status: String,
    /// The metric cells of runs.csv (metrics::METRIC_COLUMNS).
    pub metrics: Vec<String>,
    /// Wall time of the session (not in runs.csv: it differs between runs).
    pub elapsed_ms: f64,
}

/// A journal read back: the good records by run index, and the lines that were not.
#[derive(Debug, Default)]
pub struct Loaded {
    pub records: BTreeMap<usize, Record>,
    /// (1-based line, why) of every line dropped.
    pub dropped: Vec<(usize, String)>,
}

fn line(json: &str) -> String {
    format!("{json}\t{}\n", hash::hex(hash::fnv1a64(json.as_bytes())))
}

/// The JSON of a checksummed line, or why it is not one.
fn verify(text: &str) -> Result<&str, String> {
    let (json, sum) = text.rsplit_once('\t').ok_or("no checksum (a torn line)")?;
    if sum != hash::hex(hash::fnv1a64(json.as_bytes())) {
        return Err("checksum mismatch (a torn or edited line)".into());
    }
    Ok(json)
}

pub fn header(spec_hash: &str, shard: Shard, runs: usize) -> Header {
    Header {
        zonoplan_sweep_journal: FORMAT,
        spec_hash: spec_hash.into(),
        shard: shard.to_string(),
        runs,
    }
}

/// The header of DIR's journal.
///
/// # Errors
/// No journal, or a first line that is not a header.
pub fn read_header(dir: &Path) -> Result<Header, String> {
    let path = dir.join(FILE);
    let text = std::fs::read(&path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    parse_header(&path, &String::from_utf8_lossy(&text))
}

fn parse_header(path: &Path, text: &str) -> Result<Header, String> {
    let first = text.split_inclusive('\n').next().unwrap_or_default();
    verify(first.trim_end_matches('\n'))
        .and_then(|j| serde_json::from_str(j).map_err(|e| e.to_string()))
        .map_err(|why| {
            format!(
                "{} line 1: not a sweep journal header ({why}); remove the directory to start over",
                path.display()
            )
        })
}

/// Reads DIR's journal (`None`: there is none), checked against the spec and shard.
/// `runs` are the grid's runs, by index.
///
/// # Errors
/// A header that is corrupt or names another spec or shard: the directory is refused.
pub fn load(dir: &Path, expected: &Header, runs: &[Run]) -> Result<Option<Loaded>, String> {
    let path = dir.join(FILE);
    let text = match std::fs::read(&path) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("reading {}: {e}", path.display())),
    };
    let found = parse_header(&path, &text)?;
    let mut lines = text.split_inclusive('\n');
    lines.next();
    if found.spec_hash != expected.spec_hash {
        return Err(format!(
            "{} belongs to another spec (hash {}, this spec {}): refusing to resume into it; use another --out",
            dir.display(),
            found.spec_hash,
            expected.spec_hash
        ));
    }
    if found != *expected {
        return Err(format!(
            "{} holds shard {} of {} runs, not shard {} of {}: use the same --shard or another --out",
            dir.display(),
            found.shard,
            found.runs,
            expected.shard,
            expected.runs
        ));
    }
    let mut loaded = Loaded::default();
    for (i, raw) in lines.enumerate() {
        let number = i + 2;
        let record = match raw.strip_suffix('\n') {
            None => Err("no end of line (a torn line)".to_string()),
            Some(l) => verify(l).and_then(|j| {
                serde_json::from_str::<Record>(j).map_err(|e| format!("not a record: {e}"))
            }),
        }
        .and_then(|r| match runs.get(r.index) {
            Some(run) if run.id == r.id => Ok(r),
            _ => Err(format!("run {} is not in this grid", r.id)),
        });
        match record {
            Ok(r) if loaded.records.contains_key(&r.index) => {
                loaded
                    .dropped
                    .push((number, format!("run {} appears twice", r.id)));
            }
            Ok(r) => {
                loaded.records.insert(r.index, r);
            }
            Err(why) => loaded.dropped.push((number, why)),
        }
    }
    Ok(Some(loaded))
}

/// The journal being appended to.
pub struct Journal {
    file: std::fs::File,
    path: PathBuf,
}

impl Journal {
    /// Writes the header and `records` afresh (dropping any bad line for good), atomically,
    /// and opens the journal for appending.
    ///
    /// # Errors
    /// An I/O error, naming the file.
    pub fn create<'a>(
        dir: &Path,
        header: &Header,
        records: impl IntoIterator<Item = &'a Record>,
    ) -> Result<Self, String> {
        let path = dir.join(FILE);
        let tmp = dir.join(format!("{FILE}.tmp"));
        let io = |e: std::io::Error| format!("writing {}: {e}", path.display());
        let mut text = line(&serde_json::to_string(header).map_err(|e| e.to_string())?);
        for r in records {
            text.push_str(&line(&serde_json::to_string(r).map_err(|e| e.to_string())?));
        }
        std::fs::write(&tmp, text).map_err(io)?;
        std::fs::rename(&tmp, &path).map_err(io)?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(io)?;
        Ok(Self { file, path })
    }

    /// Appends one finished run, in one write.
    ///
    /// # Errors
    /// An I/O error, naming the file.
    pub fn append(&mut self, r: &Record) -> Result<(), String> {
        let json = serde_json::to_string(r).map_err(|e| e.to_string())?;
        self.file
            .write_all(line(&json).as_bytes())
            .map_err(|e| format!("writing {}: {e}", self.path.display()))
    }

    /// # Errors
    /// An I/O error, naming the file.
    pub fn sync(&self) -> Result<(), String> {
        self.file
            .sync_all()
            .map_err(|e| format!("writing {}: {e}", self.path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_verify_and_torn_ones_do_not() {
        let l = line(r#"{"a":1}"#);
        assert_eq!(verify(l.trim_end()), Ok(r#"{"a":1}"#));
        assert!(verify(&l[..l.len() - 4]).is_err());
        assert!(verify(r#"{"a":2}"#).is_err());
        let edited = l.replace("1", "2");
        assert!(verify(edited.trim_end()).is_err());
    }
}
