//! `stickleg export sbml`: a scenario's model, start and commands as SBML.

use std::path::{Path, PathBuf};

use crate::export;
use crate::model::{self, Scenario};
use crate::output::atomic;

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
}

#[derive(Debug, clap::Args)]
pub struct SbmlArgs {
    /// Scenario file (its model, start and commands are exported).
    pub scenario: PathBuf,
    /// Model file to use instead of the one the scenario names.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// The SBML file to write (replaced atomically).
    #[arg(long, value_name = "FILE.xml")]
    pub out: PathBuf,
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
    let scenario = load(&args.scenario, args.model.as_deref())?;
    check_closed_loop(&scenario, &args.scenario)?;
    atomic::check_writable(&args.out)
        .map_err(|e| CliError::input(format!("--out {}: {e}", args.out.display())))?;
    let doc = export::document(&scenario).map_err(|e| CliError::input(e.to_string()))?;
    atomic::write_file(&args.out, export::sbml::write(&doc).as_bytes())
        .map_err(|e| CliError::Run(anyhow::anyhow!("--out {}: {e}", args.out.display())))?;
    Ok(())
}
