//! `stickleg export sbml` and `stickleg export neuron`: a scenario's model,
//! start and commands as SBML, or as NMODL mechanisms with a NEURON builder.

use std::path::{Path, PathBuf};

use crate::export;
use crate::model::{self, Scenario};
use crate::output::atomic;

use super::{check_closed_loop, positive, CliError};

#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    pub format: Format,
}

#[derive(Debug, clap::Subcommand)]
pub enum Format {
    /// SBML Level 3 Version 1 core: every state and parameter with its
    /// unit, the moduli in closed form, the closed loop's events.
    Sbml(SbmlArgs),
    /// NEURON: NMODL mechanisms generated from the model (one per neuron
    /// kind, synapses, drives, the leg), the lowered model as model.json
    /// and build.py, which runs it in NEURON's global CVODE and writes
    /// stickleg's trace.csv and spikes.csv.
    Neuron(NeuronArgs),
}

#[derive(Debug, clap::Args)]
pub struct NeuronArgs {
    /// Scenario file (its model, start and commands are exported).
    pub scenario: PathBuf,
    /// Model file to use instead of the one the scenario names.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// The folder to write (replaced whole; files and folders of your own
    /// in it, hidden ones too, are kept, NEURON's compiled mechanisms are
    /// not; a folder of another stickleg kind is refused without
    /// --replace-other-kind).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

#[derive(Debug, clap::Args)]
pub struct SbmlArgs {
    /// Scenario file (its model, start and commands are exported).
    pub scenario: PathBuf,
    /// Model file to use instead of the one the scenario names.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// The SBML file to write (replaced atomically).
    #[arg(long, value_name = "FILE.xml", required_unless_present = "omex")]
    pub out: Option<PathBuf>,
    /// A COMBINE archive to write: the SBML, a SED-ML (L1V4) of the
    /// scenario's simulation and the manifest.
    #[arg(long, value_name = "FILE.omex")]
    pub omex: Option<PathBuf>,
    /// Relative tolerance the SED-ML asks for (stickleg's tight reference).
    #[arg(long, default_value_t = 1e-10)]
    pub rtol: f64,
    /// Absolute tolerance the SED-ML asks for, one for every state.
    #[arg(long, default_value_t = 1e-10)]
    pub atol: f64,
    /// Output step of the SED-ML's time course \[ms\].
    #[arg(long, default_value_t = 0.5)]
    pub dt_ms: f64,
    /// End of the SED-ML's time course \[ms\] (default: the scenario's t_end_ms).
    #[arg(long)]
    pub t_end_ms: Option<f64>,
}

pub fn run(args: &ExportArgs) -> Result<(), CliError> {
    match &args.format {
        Format::Sbml(a) => sbml(a),
        Format::Neuron(a) => neuron(a),
    }
}

/// The scenario, with its model replaced by `--model` if given.
fn load(scenario: &Path, model_file: Option<&Path>) -> Result<Scenario, CliError> {
    let input = |e: model::ModelError| CliError::input(e.to_string());
    let loaded = super::load_run_input(scenario, 1.0)?;
    let Some(path) = model_file else {
        return Ok(loaded);
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("--model {}: {e}", path.display())))?;
    model::scenario_from_texts(
        &loaded.scenario_text,
        &scenario.display().to_string(),
        text,
        path.to_path_buf(),
    )
    .map_err(input)
}

fn sbml(args: &SbmlArgs) -> Result<(), CliError> {
    let sim = export::sedml::Simulation {
        rtol: positive("--rtol", args.rtol)?,
        atol: positive("--atol", args.atol)?,
        dt_ms: positive("--dt-ms", args.dt_ms)?,
        t_end_ms: 0.0,
    };
    let t_end = args
        .t_end_ms
        .map(|t| positive("--t-end-ms", t))
        .transpose()?;
    crate::sim::config::check_scalar_tolerances(sim.rtol, sim.atol)
        .map_err(|e| CliError::input(format!("--{}: {}", e.what, e.rule)))?;
    let scenario = load(&args.scenario, args.model.as_deref())?;
    check_closed_loop(&scenario, &args.scenario)?;
    let inputs = super::inputs(&[
        ("the scenario", Some(args.scenario.as_path())),
        ("--model", args.model.as_deref()),
    ]);
    if let (Some(out), Some(omex)) = (&args.out, &args.omex) {
        if out == omex || crate::files::same_file(out, omex) {
            return Err(CliError::input(format!(
                "--omex {}: is the file --out names too; give the SBML and the archive two names",
                omex.display()
            )));
        }
    }
    let outputs = [("--out", &args.out), ("--omex", &args.omex)];
    for (flag, path) in outputs {
        if let Some(p) = path {
            let refused = |e: String| CliError::input(format!("{flag} {}: {e}", p.display()));
            crate::output::set::check_file_target(p, &inputs)
                .map_err(|e| refused(e.to_string()))?;
            atomic::check_writable(p).map_err(|e| refused(e.to_string()))?;
        }
    }
    let doc = export::document(&scenario).map_err(|e| CliError::input(e.to_string()))?;
    let sbml = export::sbml::write(&doc);
    let sim = export::sedml::Simulation {
        t_end_ms: t_end.unwrap_or(scenario.file.t_end_ms),
        ..sim
    };
    // The time course's length and steps meet the limits of a run.
    use crate::sim::limits::{self, LimitError};
    limits::check_run(
        sim.t_end_ms,
        sim.dt_ms,
        limits::MAX_T_END_MS,
        limits::MAX_ROWS,
    )
    .map_err(|e| {
        let flag = match e {
            LimitError::TooLong { .. } => "--t-end-ms",
            _ => "--dt-ms",
        };
        CliError::input(format!("{flag}: {e} (the SED-ML time course)"))
    })?;
    let write = |flag: &str, p: &Path, bytes: &[u8]| {
        atomic::write_file(p, bytes)
            .map_err(|e| CliError::Run(anyhow::anyhow!("{flag} {}: {e}", p.display())))
    };
    if let Some(p) = &args.omex {
        let archive = export::sedml::omex(&sbml, &export::sedml::write(&doc, &sim))
            .map_err(|e| CliError::Run(anyhow::anyhow!("--omex {}: {e}", p.display())))?;
        write("--omex", p, &archive)?;
    }
    if let Some(p) = &args.out {
        write("--out", p, sbml.as_bytes())?;
    }
    Ok(())
}

fn neuron(args: &NeuronArgs) -> Result<(), CliError> {
    let scenario = load(&args.scenario, args.model.as_deref())?;
    check_closed_loop(&scenario, &args.scenario)?;
    let files = export::neuron::folder(&scenario).map_err(|e| CliError::input(e.to_string()))?;
    let inputs = super::inputs(&[
        ("the scenario", Some(args.scenario.as_path())),
        ("--model", args.model.as_deref()),
    ]);
    let staging = super::begin_out(&args.out, "export.json", &inputs)?;
    let failed =
        |e: std::io::Error| CliError::Run(anyhow::anyhow!("--out {}: {e}", args.out.display()));
    for (name, text) in &files {
        std::fs::write(staging.dir().join(name), text).map_err(failed)?;
    }
    let record = serde_json::json!({
        "stickleg": env!("CARGO_PKG_VERSION"),
        "export": "neuron",
        "scenario": args.scenario.display().to_string(),
        "model": scenario.model.file.name,
    });
    crate::output::set::write_record(staging.dir(), "export.json", record).map_err(failed)?;
    staging.commit_dropping(&is_compiled).map_err(failed)
}

/// A folder nrnivmodl made (it holds the compiled mechanisms).
fn is_compiled(path: &Path) -> bool {
    path.is_dir()
        && ["special", "libnrnmech.so", ".libs/libnrnmech.so"]
            .iter()
            .any(|f| path.join(f).exists())
}
