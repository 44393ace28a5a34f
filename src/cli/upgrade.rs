//! `stickleg upgrade`: a model file of the first format written in the
//! current one (the paper's PR and LD joints as the first two `joints`
//! entries), every number with its unit, provenance and source as it was.

use std::path::PathBuf;

use crate::model;

use super::{print_stdout, CliError};

#[derive(Debug, clap::Args)]
pub struct UpgradeArgs {
    /// A model file of the first format (`stickleg-model/1`).
    pub model: PathBuf,
    /// Replace the file with its upgraded text (atomically; without this
    /// flag the text goes to stdout).
    #[arg(long)]
    pub write: bool,
}

pub fn run(args: &UpgradeArgs) -> Result<(), CliError> {
    let path = &args.model;
    let label = path.display().to_string();
    let text = crate::files::read_text_bounded(path, model::MAX_INPUT_BYTES)
        .map_err(|e| CliError::input(format!("{label}: cannot read: {e}")))?;
    let (file, first_format) =
        model::file_from_text(&text, &label).map_err(|e| CliError::input(e.to_string()))?;
    if !first_format {
        return Err(CliError::input(format!(
            "{label}: `format`: is \"{}\" already; upgrade reads a \"{}\" file",
            file.format,
            model::v1::FORMAT
        )));
    }
    // The upgraded file must be a model this stickleg reads, before it is
    // written anywhere.
    let mut upgraded = serde_json::to_string_pretty(&file).map_err(|e| CliError::Run(e.into()))?;
    upgraded.push('\n');
    model::parse(&upgraded, &label).map_err(|e| CliError::input(e.to_string()))?;
    if args.write {
        crate::output::atomic::check_writable(path)
            .map_err(|e| CliError::input(format!("--write {label}: {e}")))?;
        crate::output::write_file(path, upgraded.as_bytes())
            .map_err(|e| CliError::Run(anyhow::anyhow!("writing {label}: {e}")))?;
        print_stdout(&format!(
            "{label}: written as {} ({} joints)\n",
            model::FORMAT,
            file.joints.len()
        ))
    } else {
        print_stdout(&upgraded)
    }
}
