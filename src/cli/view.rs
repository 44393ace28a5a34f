//! `stickleg view RUN_DIR`: the run as one self-contained, animated HTML page.

use std::path::{Path, PathBuf};

use super::{print_stdout, CliError};
use crate::output::view::{self, ViewError, Window};

#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// Folder `stickleg run --out` wrote (trace.csv, spikes.csv, run.json).
    pub run_dir: PathBuf,
    /// The page to write [default: RUN_DIR/view.html].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Start of the part shown [ms] (default: the trace's start).
    #[arg(long, allow_hyphen_values = true)]
    pub from_ms: Option<f64>,
    /// End of the part shown [ms] (default: the trace's end).
    #[arg(long, allow_hyphen_values = true)]
    pub to_ms: Option<f64>,
    /// Sample interval of the page's traces [ms]; spike onsets keep 0.01 ms.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub step_ms: f64,
}

impl From<ViewError> for CliError {
    fn from(e: ViewError) -> Self {
        CliError::input(e.to_string())
    }
}

/// The window the flags ask for, checked before any file is read.
fn window(args: &ViewArgs) -> Result<Window, CliError> {
    let step_ms = super::positive("--step-ms", args.step_ms)?;
    for (flag, v) in [("--from-ms", args.from_ms), ("--to-ms", args.to_ms)] {
        if v.is_some_and(|v| !v.is_finite()) {
            return Err(CliError::input(format!("{flag}: must be finite")));
        }
    }
    if let (Some(a), Some(b)) = (args.from_ms, args.to_ms) {
        if a >= b {
            return Err(CliError::input(format!(
                "--from-ms {a} must be before --to-ms {b}"
            )));
        }
    }
    Ok(Window {
        from_ms: args.from_ms,
        to_ms: args.to_ms,
        step_ms,
    })
}

/// Writes the view of `run_dir` to `out` (atomically); returns its size [bytes].
pub fn write_view(run_dir: &Path, out: &Path, window: Window) -> Result<usize, CliError> {
    let data = view::data::read(run_dir, window)?;
    let page = view::render(&data);
    crate::output::write_file(out, page.as_bytes()).map_err(|e| {
        CliError::input(format!(
            "--out {}: cannot write the page: {e}",
            out.display()
        ))
    })?;
    Ok(page.len())
}

pub fn run(args: &ViewArgs) -> Result<(), CliError> {
    let window = window(args)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.run_dir.join("view.html"));
    let bytes = write_view(&args.run_dir, &out, window)?;
    print_stdout(&format!(
        "wrote {} ({:.0} kB, self-contained: open it in any browser, offline)\n",
        out.display(),
        bytes as f64 / 1000.0
    ))
}
