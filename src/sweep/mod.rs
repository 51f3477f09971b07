//! `zonoplan sweep`: thousands of closed-loop sessions from one spec (docs/api.md, "Sweeps"),
//! on every core, resumable, sharded across processes or a Kubernetes Indexed Job and merged.
//!
//! | module | job |
//! |---|---|
//! | [`spec`] | the spec file (YAML or JSON) to a checked spec, limits |
//! | [`expand`] | the runs: cartesian product, stable ids, perturbations, shards |
//! | [`request`] | one run's session request: preset written out, overrides by pointer, validation |
//! | [`execute`] | the sessions on a rayon pool, stopping cleanly |
//! | [`journal`] | finished runs, checksummed line by line, for resuming |
//! | [`output`] | runs.csv, summary.md, plot.svg |
//! | [`merge`] | shard directories into one |

pub mod execute;
pub mod expand;
pub mod hash;
pub mod journal;
pub mod merge;
pub mod metrics;
pub mod output;
pub mod progress;
pub mod request;
pub mod spec;
pub mod stop;

use std::io::Write;
use std::path::{Path, PathBuf};

use expand::{Run, Shard};
use spec::Spec;

/// `zonoplan sweep --spec FILE --out DIR [--shard I/N] [--jobs J]`, or `zonoplan sweep merge`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// The sweep spec (YAML, or JSON if the name ends in .json).
    #[arg(long, required = true)]
    spec: Option<PathBuf>,
    /// The output directory (created; rerunning into it resumes).
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// Run only the runs whose index is I modulo N (0 <= I < N).
    #[arg(long, default_value = "0/1")]
    shard: Shard,
    /// Sessions run at once [default: the number of cores].
    #[arg(long, env = "ZONOPLAN_SWEEP_JOBS", value_parser = clap::value_parser!(u32).range(1..=1024))]
    jobs: Option<u32>,
}

#[derive(Debug, clap::Subcommand)]
enum SweepCommand {
    /// Join the output directories of every shard of one spec into DIR.
    Merge {
        /// The merged output directory.
        #[arg(long)]
        out: PathBuf,
        /// The shards' output directories, one per shard.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
}

/// Runs the command.
///
/// # Errors
/// One line for the CLI: a spec error naming its line or pointer, an I/O error naming its
/// file, a refused directory, or an interruption.
pub fn run(args: SweepArgs) -> Result<(), String> {
    match args.command {
        Some(SweepCommand::Merge { out, shards }) => merge::merge(&out, &shards),
        None => {
            let (Some(spec), Some(out)) = (args.spec, args.out) else {
                return Err("sweep needs --spec FILE and --out DIR".into());
            };
            let jobs = args.jobs.map_or_else(
                || std::thread::available_parallelism().map_or(1, |n| n.get()),
                |j| j as usize,
            );
            sweep(&spec, &out, args.shard, jobs)
        }
    }
}

/// The file a spec's copy is kept in, in every output directory (`merge` reads it).
pub const SPEC_COPY: &str = "spec.json";

/// Reads and checks a spec file.
///
/// # Errors
/// The spec error, prefixed with the file name.
pub fn load_spec(path: &Path) -> Result<Spec, String> {
    let size = std::fs::metadata(path)
        .map_err(|e| format!("reading {}: {e}", path.display()))?
        .len();
    if size > spec::MAX_SPEC_BYTES as u64 {
        return Err(format!(
            "{}: {size} bytes; a spec is at most {} bytes",
            path.display(),
            spec::MAX_SPEC_BYTES
        ));
    }
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let json = path.extension().is_some_and(|e| e == "json");
    spec::parse(&text, json).map_err(|e| e.describe(&path.display().to_string()))
}

/// Every run's request is built and validated before any run starts.
///
/// # Errors
/// The first refusal, naming the grid axis, the run and the request field.
pub fn validate(spec: &Spec, runs: &[Run], file: &Path) -> Result<(), String> {
    for run in runs {
        request::build(spec, run).map_err(|e| e.describe(&file.display().to_string()))?;
    }
    Ok(())
}

fn sweep(spec_path: &Path, out: &Path, shard: Shard, jobs: usize) -> Result<(), String> {
    let spec = load_spec(spec_path)?;
    let runs = expand::runs(&spec);
    validate(&spec, &runs, spec_path)?;
    std::fs::create_dir_all(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let header = journal::header(&spec.hash, shard, runs.len());
    let loaded = journal::load(out, &header, &runs)?.unwrap_or_default();
    for (line, why) in &loaded.dropped {
        eprintln!(
            "sweep: {} line {line}: {why}; its run is redone",
            out.join(journal::FILE).display()
        );
    }
    let copy = out.join(SPEC_COPY);
    std::fs::write(&copy, format!("{}\n", spec.canonical))
        .map_err(|e| format!("writing {}: {e}", copy.display()))?;
    let mut journal = journal::Journal::create(out, &header, loaded.records.values())?;
    let todo: Vec<Run> = runs
        .iter()
        .filter(|r| shard.contains(r.index) && !loaded.records.contains_key(&r.index))
        .cloned()
        .collect();
    let in_shard = runs.iter().filter(|r| shard.contains(r.index)).count();
    eprintln!(
        "sweep: {} runs in the grid, {in_shard} in shard {shard}, {} journaled, {} to run on {jobs} threads",
        runs.len(),
        loaded.records.len(),
        todo.len()
    );
    let stop = stop::on_signal()?;
    let mut progress = progress::Progress::new(todo.len());
    let done = execute::execute(&spec, &todo, jobs, &stop, &mut journal, &mut progress)?;
    let (secs, rate) = progress.finish(done);
    journal.sync()?;
    if done < todo.len() {
        return Err(format!(
            "interrupted: {} of {in_shard} runs are journaled in {} (runs in flight were discarded); rerun the same command to finish",
            loaded.records.len() + done,
            out.join(journal::FILE).display()
        ));
    }
    let records = journal::load(out, &header, &runs)?
        .map(|l| l.records)
        .unwrap_or_default();
    output::write_all(out, &spec, &runs, &records)?;
    let _ = writeln!(
        std::io::stdout(),
        "sweep: shard {shard}: {in_shard} runs ({done} run now in {secs:.1} s, {rate:.2} sessions/s on {jobs} threads); wrote {}",
        ["runs.csv", "summary.md", "plot.svg"]
            .map(|f| out.join(f).display().to_string())
            .join(", ")
    );
    Ok(())
}
