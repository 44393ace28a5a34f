//! `stickleg export sbml` and `stickleg export neuron`: a scenario's model,
//! start and commands as SBML, or as NMODL mechanisms with a NEURON builder.

use std::path::{Path, PathBuf};

use crate::model::{self, Scenario};
use crate::session::{self, export::ExportError, export::Field};

use super::{check_closed_loop, CliError};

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

/// The CLI's spelling of the export settings.
fn flag(field: Field) -> &'static str {
    match field {
        Field::Out => "--out",
        Field::Omex => "--omex",
        Field::Rtol => "--rtol",
        Field::Atol => "--atol",
        Field::DtMs => "--dt-ms",
        Field::TEndMs => "--t-end-ms",
    }
}

fn exported(e: ExportError) -> CliError {
    match e {
        ExportError::Input(m) => CliError::input(m),
        ExportError::OtherKind(m) => CliError::input(format!("{m} (--replace-other-kind)")),
        ExportError::Write(m) => CliError::Run(anyhow::anyhow!(m)),
    }
}

fn sbml(args: &SbmlArgs) -> Result<(), CliError> {
    // The settings first, before the scenario is read.
    let settings = (args.rtol, args.atol, args.dt_ms, args.t_end_ms);
    session::export::check_settings(settings, &flag).map_err(exported)?;
    let scenario = load(&args.scenario, args.model.as_deref())?;
    check_closed_loop(&scenario, &args.scenario)?;
    let inputs = super::inputs(&[
        ("the scenario", Some(args.scenario.as_path())),
        ("--model", args.model.as_deref()),
    ]);
    let request = session::export::SbmlRequest {
        scenario: &scenario,
        inputs: &inputs,
        out: args.out.as_deref(),
        omex: args.omex.as_deref(),
        rtol: args.rtol,
        atol: args.atol,
        dt_ms: args.dt_ms,
        t_end_ms: args.t_end_ms,
    };
    session::export::sbml(&request, &flag).map_err(exported)
}

fn neuron(args: &NeuronArgs) -> Result<(), CliError> {
    let scenario = load(&args.scenario, args.model.as_deref())?;
    check_closed_loop(&scenario, &args.scenario)?;
    let inputs = super::inputs(&[
        ("the scenario", Some(args.scenario.as_path())),
        ("--model", args.model.as_deref()),
    ]);
    let replace = super::REPLACE_OTHER_KIND.get().copied().unwrap_or(false);
    let label = args.scenario.display().to_string();
    session::export::neuron(&scenario, &label, &args.out, &inputs, replace, &flag).map_err(exported)
}
