//! `stickleg batch`: many runs of one scenario with parameters varied by
//! path, resumable and shardable; `stickleg batch merge` joins shards.
//!
//! DIR/batch.json records the spec (and the base files' text) and the
//! shard; each finished run is DIR/runs/ID.json, written atomically when
//! the run ends, and DIR/results.jsonl and DIR/results.csv are rewritten
//! (atomically) from them after every run. A rerun of the same command
//! skips the runs that have their file, so a batch killed at any moment
//! loses at most the runs in progress.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::{print_stdout, CliError, SolverArgs, RUN_DEFAULTS};
use crate::model::Scenario;
use crate::output;
use crate::sim::config::Integration;
use crate::sim::studies::batch::{self, BatchRow, BatchRun};

mod loaded;
pub(crate) use loaded::Loaded;
mod measure;
use measure::one_run;

mod merge;
mod results;
mod table;

#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BatchArgs {
    #[command(subcommand)]
    pub command: Option<BatchCommand>,
    /// The batch spec (JSON, "format": "stickleg-batch/1").
    pub spec: Option<PathBuf>,
    /// Folder for batch.json, runs/ and results.csv/.jsonl (created if missing).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Runs at a time.
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Run only the K-th of N disjoint parts (1-based), e.g. 2/4, for a
    /// scheduler's job array; join the parts with `batch merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Keep each run's folder (trace.csv, spikes.csv, run.json) in runs/ID/.
    #[arg(long)]
    pub keep_runs: bool,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Most runs a design may have (a guard against a mistyped size:
    /// every run is checked before the first starts).
    #[arg(long, default_value_t = crate::sim::limits::MAX_RUNS)]
    pub max_runs: usize,
    #[command(flatten)]
    pub solver: SolverArgs,
}

#[derive(Debug, clap::Subcommand)]
pub enum BatchCommand {
    /// Join shard folders of one batch into --out, checking that every run
    /// of the design is there exactly once.
    Merge {
        /// The shard folders; with --shards N, the one folder that holds
        /// shard-1 … shard-N.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Merge DIR/shard-1 … DIR/shard-N of the one DIR given (as
        /// examples/slurm_batch.sh writes them).
        #[arg(long, value_name = "N")]
        shards: Option<usize>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Plot a column of a batch's results.csv over one varied parameter (a
    /// line) or two (a heat map): DIR/plot_*.svg and .png.
    Plot {
        /// The batch folder.
        dir: PathBuf,
        /// The varied parameter on the x axis (its path).
        #[arg(long)]
        x: String,
        /// A second varied parameter: a heat map over x and y.
        #[arg(long)]
        y: Option<String>,
        /// The column plotted: a metric (step_period_ms, ...) or a switch's
        /// transition (switch_1.transition_ms).
        #[arg(long)]
        z: String,
    },
}

/// The output step of a batch's runs \[ms\] (its metrics are `run`'s at
/// its default step).
pub(crate) const BATCH_DT_MS: f64 = 0.5;

/// `K/N` with 1 <= K <= N.
fn parse_shard(s: &str) -> Result<(usize, usize), CliError> {
    let bad = || CliError::input(format!("--shard: must be K/N with 1 <= K <= N, got {s}"));
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (k.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    crate::sim::limits::check_shards(n, crate::sim::limits::MAX_RUNS)
        .map_err(|e| CliError::input(format!("--shard {s}: N {e}")))?;
    Ok((k, n))
}

pub fn run(args: &BatchArgs) -> Result<(), CliError> {
    match &args.command {
        Some(BatchCommand::Merge { dirs, shards, out }) => {
            return merge::merge(&merge::shard_dirs(dirs, *shards)?, out)
        }
        Some(BatchCommand::Plot { dir, x, y, z }) => return results::plot(dir, x, y.as_deref(), z),
        None => {}
    }
    let spec_path = args.spec.as_ref().ok_or_else(|| {
        CliError::input("SPEC: a batch spec is required (or `batch merge DIR... --out DIR`)")
    })?;
    let out = args
        .out
        .as_ref()
        .ok_or_else(|| CliError::input("--out: the batch's folder is required"))?;
    if args.jobs == 0 {
        return Err(CliError::input("--jobs: must be >= 1, got 0"));
    }
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let loaded = Loaded::read(spec_path)?;
    let all = loaded.runs(args.max_runs)?;
    let integration = args.solver.integration(&RUN_DEFAULTS)?;
    // Every run is checked before any runs: a value out of range stops
    // the batch here. Each is built again when it starts, so memory does
    // not grow with the design.
    let mut joints = Vec::new();
    for (i, r) in all.iter().enumerate() {
        let s = loaded.scenario(r)?;
        if i == 0 {
            joints = s.model.joints.clone();
        }
    }
    let mine: Vec<usize> = match shard {
        Some((k, n)) => batch::shard(all.clone(), k, n)
            .iter()
            .map(|r| r.index)
            .collect(),
        None => (0..all.len()).collect(),
    };
    let solver = crate::sim::setups::SolverRecord::of(&integration, &joints);
    let (runs_dir, _lock) = results::prepare(out, &loaded, &solver, shard)?;
    let todo: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|&i| !runs_dir.join(format!("{}.json", all[i].id)).is_file())
        .collect();
    let bar = progress(args.quiet, todo.len(), mine.len() - todo.len());
    let job = Job {
        all: &all,
        loaded: &loaded,
        integration: &integration,
        keep_runs: args.keep_runs,
        runs_dir: &runs_dir,
        out,
        paths: loaded.spec.vary.iter().map(|v| v.path.clone()).collect(),
    };
    let mut rows = job.run_all(results::rows(out, &all)?, &todo, args.jobs, &bar)?;
    bar.finish_and_clear();
    results::write_rows(out, &job.paths, &mut rows)?;
    let failed = rows.iter().filter(|r| r.status() != "ok").count();
    print_stdout(&format!(
        "{} runs of {} in {} ({} run now, {} done before{}); results.csv and results.jsonl in {}\n",
        mine.len(),
        all.len(),
        shard.map_or("the whole design".to_string(), |(k, n)| format!(
            "shard {k}/{n}"
        )),
        todo.len(),
        mine.len() - todo.len(),
        if failed > 0 {
            format!(", {failed} failed")
        } else {
            String::new()
        },
        out.display()
    ))
}

/// What the workers share.
struct Job<'a> {
    all: &'a [BatchRun],
    loaded: &'a Loaded,
    integration: &'a Integration,
    keep_runs: bool,
    runs_dir: &'a Path,
    out: &'a Path,
    /// The varied parameters (the tables' columns).
    paths: Vec<String>,
}

impl Job<'_> {
    /// Runs `todo` (indices into the design), `jobs` at a time; each run's
    /// file and the tables (from `done`, the rows finished before, and the
    /// new ones, kept in memory) are written as it ends. Returns all rows.
    fn run_all(
        &self,
        done: Vec<BatchRow>,
        todo: &[usize],
        jobs: usize,
        bar: &ProgressBar,
    ) -> Result<Vec<BatchRow>, CliError> {
        let next = AtomicUsize::new(0);
        let rows = Mutex::new(done);
        let first_error: Mutex<Option<CliError>> = Mutex::new(None);
        std::thread::scope(|scope| {
            for _ in 0..jobs.min(todo.len().max(1)) {
                scope.spawn(|| loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = todo.get(k) else { break };
                    let run = &self.all[i];
                    let scenario = self
                        .loaded
                        .scenario(run)
                        .expect("checked before the first run");
                    let row = one_run(
                        run,
                        scenario,
                        self.integration,
                        self.keep_runs.then(|| self.runs_dir.join(&run.id)),
                    );
                    let mut rows = rows.lock().expect("not poisoned");
                    let written =
                        output::write_json(&self.runs_dir.join(format!("{}.json", run.id)), &row)
                            .map_err(|e| CliError::Run(e.into()))
                            .and_then(|_| {
                                rows.push(row);
                                results::write_rows(self.out, &self.paths, &mut rows)
                            });
                    if let Err(e) = written {
                        first_error.lock().expect("not poisoned").get_or_insert(e);
                        break;
                    }
                    bar.inc(1);
                });
            }
        });
        if let Some(e) = first_error.into_inner().expect("not poisoned") {
            return Err(e);
        }
        Ok(rows.into_inner().expect("not poisoned"))
    }
}

fn progress(quiet: bool, todo: usize, done: usize) -> ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar =
        ProgressBar::with_draw_target(Some((todo + done) as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix:>6} [{bar:40}] {pos}/{len} runs, {elapsed} elapsed, about {eta} left",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix("batch");
    bar.set_position(done as u64);
    bar
}
