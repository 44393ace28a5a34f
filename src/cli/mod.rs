//! Command-line interface: argument types and the commands behind them.

mod batch;
mod bench;
mod calibrate;
pub mod compare;
mod convergence;
mod describe;
mod export;
mod phases;
mod replicate;
pub mod run;
mod sensitivity;
mod settle;
mod solver;
mod sweep;
mod upgrade;
mod view;

pub use solver::{SolverArgs, SolverDefaults, MONOLITHIC_RUN, REFERENCE_DEFAULTS, RUN_DEFAULTS};

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::cvode::AbsTol;
use crate::model::{self, Model};

#[derive(Debug, Parser)]
#[command(
    name = "stickleg",
    version,
    about = "The stick-insect middle-leg model of Tóth, Knops & Daun-Gruhn (2012) on SUNDIALS CVODE"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Let an output folder that holds stickleg output of another kind (a
    /// run folder for `export neuron`, a batch for `run`) be replaced; by
    /// default that is refused, naming both kinds.
    #[arg(long, global = true)]
    pub replace_other_kind: bool,
}

/// `--replace-other-kind`, set once by [`run`] before any command starts.
static REPLACE_OTHER_KIND: std::sync::OnceLock<bool> = std::sync::OnceLock::new();

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The paper reproduced: the Fig. 5 sweeps and all four scenarios, the
    /// figures (SVG and PNG) and REPORT.md with every target checked.
    Replicate(replicate::ReplicateArgs),
    /// Fig. 5 and its LD counterpart: each joint driven by constant
    /// stationary moduli from rest at one extreme to the other.
    Sweep(sweep::SweepArgs),
    /// The state vector (`index name unit`, one per line) and the constants
    /// derived from the model.
    Describe(describe::DescribeArgs),
    /// Calibrate the open-loop network to the paper's rhythm and print the
    /// target table (pass/fail per target).
    Calibrate(calibrate::CalibrateArgs),
    /// Closed-loop simulation of a scenario: trace.csv, spikes.csv, run.json.
    Run(run::RunArgs),
    /// The direction switch at several phases of the step cycle, both ways:
    /// phases.csv and phases.json.
    Phases(phases::PhasesArgs),
    /// Time a closed-loop run: wall time, solver work per simulated second,
    /// and where the time goes.
    Bench(bench::BenchArgs),
    /// The same run at tolerances from 1e-4 to 1e-9 against a 1e-10
    /// reference: metrics and spike times.
    Convergence(convergence::ConvergenceArgs),
    /// Check a trace or spike file against a reference: weighted RMS error,
    /// largest error and its time per column (exit 1 beyond tolerance).
    Compare(compare::CompareArgs),
    /// Many runs of one scenario with parameters varied by path (a list, a
    /// grid, a Latin hypercube or one at a time), resumable and shardable;
    /// `batch merge` joins shards.
    Batch(batch::BatchArgs),
    /// Every calibrated or guessed parameter moved by ±x % one at a time in
    /// both switch scenarios, every target re-measured: sensitivity.csv and
    /// SENSITIVITY.md.
    Sensitivity(sensitivity::SensitivityArgs),
    /// Check that an output folder holds one run's complete set: every file
    /// its record (run.json, sweeps.json, …) lists, with that length and
    /// sha256 (exit 1 if not).
    Verify(VerifyArgs),
    /// A settled start for a scenario: the state on the walking cycle after
    /// a warm-up, at the first moment after a touch-down clear of every
    /// spike, as the scenario's `start` block (printed, or written with --write).
    Settle(settle::SettleArgs),
    /// One self-contained HTML page that animates a run folder: the leg
    /// from above and from the side, its muscles, the motoneuron rasters,
    /// C1–C4, α and β (offline; `#t=4450` in its address opens that moment).
    View(view::ViewArgs),
    /// The model in another simulator's format: `export sbml SCENARIO
    /// --out FILE.xml` writes SBML L3V1 core for COPASI, libRoadRunner,
    /// Tellurium and other SBML tools; `export neuron SCENARIO --out DIR`
    /// writes NMODL mechanisms and a builder for NEURON (docs/export.md).
    Export(export::ExportArgs),
    /// A model file of the first format (`stickleg-model/1`) in the
    /// current one: printed, or written in place with --write.
    Upgrade(upgrade::UpgradeArgs),
}

#[derive(Debug, clap::Args)]
pub struct VerifyArgs {
    /// Output folder of run, sweep, phases, convergence, replicate or export neuron.
    pub dir: PathBuf,
}

fn verify(args: &VerifyArgs) -> Result<(), CliError> {
    use crate::output::set;
    let dir = &args.dir;
    let record = set::record_of(dir).ok_or_else(|| {
        CliError::input(format!(
            "{}: no stickleg record ({}) in this folder",
            dir.display(),
            set::records().collect::<Vec<_>>().join(", ")
        ))
    })?;
    let files = set::verify(dir, record).map_err(|e| CliError::Mismatch(e.to_string()))?;
    print_stdout(&format!(
        "{}: {} files as {record} lists them (length and sha256): one run's set\n",
        dir.display(),
        files.len()
    ))
}

/// A failure, split by who can fix it: bad input (exit status 2) or a run
/// that failed (exit status 1).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    Run(#[from] anyhow::Error),
    /// A check that ran and found a difference beyond tolerance (exit status 1).
    #[error("{0}")]
    Mismatch(String),
}

impl CliError {
    pub fn input(message: impl Into<String>) -> Self {
        Self::Input(message.into())
    }

    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Input(_) => 2,
            Self::Run(_) | Self::Mismatch(_) => 1,
        }
    }
}

/// An absolute tolerance as text: the scalar, or "per component".
pub(crate) fn atol_value(atol: &AbsTol) -> String {
    match atol {
        AbsTol::Scalar(a) => format!("{a:e}"),
        AbsTol::PerComponent(_) => "per component".into(),
        AbsTol::ByUnit(map) => map
            .iter()
            .map(|(u, a)| format!("{a:e} {u}"))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

pub fn positive(flag: &str, value: f64) -> Result<f64, CliError> {
    crate::numbers::positive(flag, value).map_err(CliError::input)
}

/// Says on stderr, once per process, what reading the model took beyond
/// its text (a first-format file read into the current format).
pub(crate) fn show_note(model: &Model) {
    static SHOWN: std::sync::Once = std::sync::Once::new();
    if let Some(note) = &model.note {
        SHOWN.call_once(|| eprintln!("note: {note}"));
    }
}

/// Loads a scenario or model file as `run` takes it ([`model::load_run_input`]),
/// showing the model's note.
pub(crate) fn load_run_input(path: &Path, t_end_ms: f64) -> Result<model::Scenario, CliError> {
    let s = model::load_run_input(path, t_end_ms).map_err(|e| CliError::input(e.to_string()))?;
    show_note(&s.model);
    Ok(s)
}

/// Loads `--model PATH`, or the built-in reference model.
pub(crate) fn load_model(path: Option<&Path>) -> Result<(Model, String), CliError> {
    match path {
        Some(p) => {
            let m = model::load(p).map_err(|e| CliError::input(e.to_string()))?;
            show_note(&m);
            Ok((m, p.display().to_string()))
        }
        None => Ok((model::builtin(), "built-in models/leg.json".to_string())),
    }
}

/// Checks that `scenario`'s model has what the closed loop needs (the
/// motoneurons, the trigger and direction inputs): bad input, exit 2.
pub(crate) fn check_closed_loop(scenario: &model::Scenario, input: &Path) -> Result<(), CliError> {
    crate::sim::driver::Setup::new(scenario)
        .map(|_| ())
        .map_err(|e| input_error(&e.to_string(), input))
}

/// An error about the input file: the model's errors name their file
/// already; the input is named only when it is another file (the scenario).
pub(crate) fn input_error(text: &str, input: &Path) -> CliError {
    let shown = input.display().to_string();
    CliError::input(if text.starts_with(&shown) {
        text.to_string()
    } else {
        format!("{shown}: {text}")
    })
}

/// Creates the output folder (and parents), with an error naming the flag.
pub(crate) fn prepare_out_dir(dir: &Path) -> Result<PathBuf, CliError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        CliError::input(format!(
            "--out {}: cannot create the output folder: {e}",
            dir.display()
        ))
    })?;
    let probe = dir.join(format!(".stickleg-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .and_then(|_| std::fs::remove_file(&probe))
        .map_err(|e| {
            CliError::input(format!(
                "--out {}: output folder is not writable: {e}",
                dir.display()
            ))
        })?;
    Ok(dir.to_path_buf())
}

/// A command's input files by the flag or argument that names them, those
/// given: what its outputs must never replace.
pub(crate) fn inputs<'a>(named: &[(&'a str, Option<&'a Path>)]) -> Vec<(&'a str, &'a Path)> {
    named
        .iter()
        .filter_map(|&(flag, p)| Some((flag, p?)))
        .collect()
}

/// Begins writing the output folder `--out DIR` through a staging folder
/// (see [`crate::output::set`]) for a set marked by `record`, refusing a
/// folder of another kind (unless --replace-other-kind) and one whose set
/// holds one of `inputs` (`(flag, path)`), with an error naming the flag.
pub(crate) fn begin_out(
    dir: &Path,
    record: &'static str,
    inputs: &[(&str, &Path)],
) -> Result<crate::output::set::Staging, CliError> {
    use crate::output::set::{BeginError, Place, Staging};
    let place = Place {
        record,
        replace_other_kind: REPLACE_OTHER_KIND.get().copied().unwrap_or(false),
        inputs,
    };
    Staging::begin(dir, place).map_err(|e| {
        let flag = if matches!(e, BeginError::OtherKind { .. }) {
            " (--replace-other-kind)"
        } else {
            ""
        };
        CliError::input(format!("--out {}: {e}{flag}", dir.display()))
    })
}

/// Swaps a written output folder in.
pub(crate) fn commit_out(staging: crate::output::set::Staging) -> Result<(), CliError> {
    let target = staging.target().display().to_string();
    staging.commit().map_err(|e| {
        CliError::Run(anyhow::anyhow!(
            "{target}: cannot put the written folder in place: {e}"
        ))
    })
}

/// Writes `text` to stdout; a closed pipe (`stickleg describe | head`) is
/// not an error.
pub(crate) fn print_stdout(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Run(
            anyhow::Error::new(e).context("writing to stdout"),
        )),
        _ => Ok(()),
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    let _ = REPLACE_OTHER_KIND.set(cli.replace_other_kind);
    match cli.command {
        Command::Replicate(args) => replicate::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Describe(args) => describe::run(&args),
        Command::Calibrate(args) => calibrate::run(&args),
        Command::Run(args) => run::run(&args),
        Command::Phases(args) => phases::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Convergence(args) => convergence::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Batch(args) => batch::run(&args),
        Command::Sensitivity(args) => sensitivity::run(&args),
        Command::Verify(args) => verify(&args),
        Command::Settle(args) => settle::run(&args),
        Command::View(args) => view::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Upgrade(args) => upgrade::run(&args),
    }
}

impl sensitivity::SensitivityArgs {
    /// The models folder: `--models`, or [`models_folder`]'s default.
    pub(crate) fn models(&self) -> PathBuf {
        models_folder(self.models.as_deref())
    }
}

/// The folder of the shipped models a command reads when `--models` is not
/// given: ./models if there is one, else `../models` beside the program
/// (where an unpacked CLI archive and an installed wheel keep them), else
/// ./models (and the error then names it).
pub fn models_folder(given: Option<&Path>) -> PathBuf {
    if let Some(dir) = given {
        return dir.to_path_buf();
    }
    let here = PathBuf::from("models");
    if here.is_dir() {
        return here;
    }
    std::env::current_exe()
        .ok()
        .and_then(|exe| Some(exe.parent()?.parent()?.join("models")))
        .filter(|dir| dir.join("leg.json").is_file())
        .unwrap_or(here)
}
