//! `stickleg export sbml`: a scenario's model, start and commands as SBML.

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
    /// Output step of the SED-ML's time course [ms].
    #[arg(long, default_value_t = 0.5)]
    pub dt_ms: f64,
    /// End of the SED-ML's time course [ms] (default: the scenario's t_end_ms).
    #[arg(long)]
    pub t_end_ms: Option<f64>,
}

pub fn run(args: &ExportArgs) -> Result<(), CliError> {
    match &args.format {
        Format::Sbml(a) => sbml(a),
    }
}

/// The scenario, with its model replaced by `--model` if given.
fn load(scenario: &Path, model_file: Option<&Path>) -> Result<Scenario, CliError> {
    let input = |e: model::ModelError| CliError::input(e.to_string());
    let loaded = model::load_run_input(scenario, 1.0).map_err(input)?;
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
    let scenario = load(&args.scenario, args.model.as_deref())?;
    check_closed_loop(&scenario, &args.scenario)?;
    let outputs = [("--out", &args.out), ("--omex", &args.omex)];
    for (flag, path) in outputs {
        if let Some(p) = path {
            atomic::check_writable(p)
                .map_err(|e| CliError::input(format!("{flag} {}: {e}", p.display())))?;
        }
    }
    let doc = export::document(&scenario).map_err(|e| CliError::input(e.to_string()))?;
    let sbml = export::sbml::write(&doc);
    let sim = export::sedml::Simulation {
        t_end_ms: t_end.unwrap_or(scenario.file.t_end_ms),
        ..sim
    };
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
