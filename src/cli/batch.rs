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
use serde_json::Value;

use super::{print_stdout, CliError, SolverArgs, RUN_DEFAULTS};
use crate::model::{self, Scenario};
use crate::output;
use crate::sim::config::Integration;
use crate::sim::studies::batch::{self, BatchRow, BatchRun, BatchSpec, PathTarget};

mod measure;
use measure::one_run;

mod merge;
mod results;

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

/// A batch, loaded: the spec, the base files' JSON and where they are.
pub(crate) struct Loaded {
    pub spec: BatchSpec,
    pub scenario: Value,
    pub scenario_path: PathBuf,
    /// The model file in the current format (`model::file_value`).
    pub model: Value,
    /// Whether the model file is in the first format (its paths are then
    /// read as `model::current_path` says).
    pub first_format: bool,
    pub model_path: PathBuf,
}

/// A spec, scenario or model file: bounded in size, a regular file, and
/// parsed as strictly as `run` parses it (a key given twice is an error).
fn read_json(path: &Path) -> Result<(String, Value), CliError> {
    let label = path.display().to_string();
    let text = crate::files::read_text_bounded(path, model::MAX_INPUT_BYTES)
        .map_err(|e| CliError::input(format!("{label}: cannot read: {e}")))?;
    let v = model::from_json(&text, &label).map_err(|e| CliError::input(e.to_string()))?;
    Ok((text, v))
}

impl Loaded {
    pub(crate) fn read(spec_path: &Path) -> Result<Loaded, CliError> {
        let label = spec_path.display().to_string();
        let (spec_text, _) = read_json(spec_path)?;
        let spec: BatchSpec =
            model::from_json(&spec_text, &label).map_err(|e| CliError::input(e.to_string()))?;
        spec.check(&label)
            .map_err(|e| CliError::input(e.to_string()))?;
        let dir = spec_path.parent().unwrap_or(Path::new("."));
        let scenario_path = dir.join(&spec.scenario);
        let (_, scenario) = read_json(&scenario_path)?;
        let model_rel = scenario
            .get("model")
            .and_then(Value::as_str)
            .ok_or_else(|| {
                CliError::input(format!(
                    "{}: `model`: must name the model file",
                    scenario_path.display()
                ))
            })?;
        let model_path = scenario_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(model_rel);
        let (text, _) = read_json(&model_path)?;
        let (model, first_format) = model::file_value(&text, &model_path.display().to_string())
            .map_err(|e| CliError::input(e.to_string()))?;
        Ok(Loaded {
            spec,
            scenario,
            scenario_path,
            model,
            first_format,
            model_path,
        })
    }

    /// The base value at `path` (model or scenario file).
    fn base(&self, path: &str) -> Result<f64, String> {
        match batch::target_of(path) {
            PathTarget::Model => {
                let at = self.model_path_of(path);
                batch::get(&self.model, &at).map_err(|rule| batch::said_of(rule, path, &at))
            }
            PathTarget::Scenario => batch::get(&self.scenario, path),
        }
    }

    /// A model path as the current format spells it.
    fn model_path_of(&self, path: &str) -> String {
        model::current_path(path, self.first_format)
    }

    /// Every run of the design, each path checked against the base files,
    /// no two paths naming one number, and at most `max_runs` of them.
    pub(crate) fn runs(&self, max_runs: usize) -> Result<Vec<BatchRun>, CliError> {
        let mut pointers: Vec<(String, usize)> = Vec::new();
        for (i, v) in self.spec.vary.iter().enumerate() {
            let at = |rule: String| {
                CliError::input(format!(
                    "batch spec: `vary[{i}].path` \"{}\": {rule}",
                    v.path
                ))
            };
            self.base(&v.path).map_err(at)?;
            let root = match batch::target_of(&v.path) {
                PathTarget::Model => ("model", &self.model, self.model_path_of(&v.path)),
                PathTarget::Scenario => ("scenario", &self.scenario, v.path.clone()),
            };
            let pointer = format!(
                "{}:{}",
                root.0,
                batch::pointer(root.1, &root.2).map_err(at)?
            );
            if let Some((_, j)) = pointers.iter().find(|(p, _)| *p == pointer) {
                return Err(at(format!(
                    "names the same number as vary[{j}].path \"{}\" (the {} file's {}); vary it once",
                    self.spec.vary[*j].path,
                    root.0,
                    pointer.split_once(':').map_or("", |x| x.1)
                )));
            }
            pointers.push((pointer, i));
        }
        let nonzero = self
            .spec
            .vary
            .iter()
            .filter(|v| self.base(&v.path).is_ok_and(|b| b != 0.0))
            .count();
        match self.spec.run_count(nonzero) {
            Some(n) if n <= max_runs => {}
            n => {
                return Err(CliError::input(format!(
                    "batch spec: `design`: has {} runs, more than --max-runs ({max_runs}); raise that if you mean it",
                    n.map_or("more than 2^64".to_string(), |n| n.to_string())
                )))
            }
        }
        Ok(self.spec.runs(|p| self.base(p).expect("checked")))
    }

    /// The scenario of `run`: the base files with its overrides, checked.
    pub(crate) fn scenario(&self, run: &BatchRun) -> Result<Scenario, CliError> {
        let (mut m, mut s) = (self.model.clone(), self.scenario.clone());
        batch::apply_all(&mut m, self.first_format, &mut s, &run.overrides)
            .map_err(|e| CliError::input(format!("batch run {}: {e}", run.id)))?;
        if let Some(t) = self.spec.t_end_ms {
            s["t_end_ms"] = t.into();
            if let Some(cs) = s["commands"].as_array_mut() {
                cs.retain(|c| c["t_ms"].as_f64().is_some_and(|tc| tc < t || tc == 0.0));
            }
        }
        let label = format!("{} (batch run {})", self.scenario_path.display(), run.id);
        let scenario = model::scenario_from_texts(
            &s.to_string(),
            &label,
            m.to_string(),
            self.model_path.clone(),
        )
        .map_err(|e| {
            let overrides: Vec<String> = run
                .overrides
                .iter()
                .map(|(p, v)| format!("{p} = {v}"))
                .collect();
            match overrides.is_empty() {
                true => CliError::input(e.to_string()),
                false => CliError::input(format!("{e} (with {})", overrides.join(", "))),
            }
        })?;
        use crate::session::run::{check_scenario, PreflightError};
        use crate::sim::limits::{MAX_ROWS, MAX_T_END_MS};
        let t_end = scenario.file.t_end_ms;
        check_scenario(&scenario, (t_end, BATCH_DT_MS), (MAX_T_END_MS, MAX_ROWS)).map_err(|e| {
            let place = match (
                self.spec.t_end_ms,
                run.overrides.iter().any(|(p, _)| p == "t_end_ms"),
            ) {
                (Some(_), _) => "batch spec: `t_end_ms`".to_string(),
                (None, true) => format!("batch run {}: `t_end_ms`", run.id),
                (None, false) => format!("{}: `t_end_ms`", self.scenario_path.display()),
            };
            match e {
                PreflightError::TEnd(e) | PreflightError::Dt(e) => {
                    CliError::input(format!("{place}: {e}"))
                }
                e => CliError::input(e.to_string()),
            }
        })?;
        Ok(scenario)
    }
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
