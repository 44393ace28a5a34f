//! Run a scenario into a result folder: trace.csv, spikes.csv and run.json
//! (last, listing the others' sha256), the folder `stickleg run --out` and
//! `stickleg.run(..., out=DIR)` write. A failed run keeps what it wrote as
//! trace.partial.csv and spikes.partial.csv, with run.partial.json saying
//! why.

use std::io;
use std::path::{Path, PathBuf};

use crate::cvode::Hint;
use crate::model::{ModelError, Scenario};
use crate::output::trace::{Sink, SpikeWriter, TraceWriter};
use crate::output::{self, set};
use crate::session::run::{self, Run, RunSettings};
use crate::sim::outcome::RunError;

mod held;
pub use held::{write_held, Held};

/// Why a folder was not written.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Data held in memory that are no run's (columns that do not fit).
    #[error("not a stickleg run: {0}")]
    NotARun(String),
    /// A file could not be created or written.
    #[error("{what}: {error}")]
    Io { what: String, error: io::Error },
    /// The run failed; what it wrote up to there is kept (see [`Partial`]).
    #[error("closed-loop run failed: {error}")]
    Run {
        error: Box<RunError>,
        partial: Partial,
    },
}

/// What a failed run left in its folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Partial {
    /// The time the solver reached \[ms\], where known.
    pub t_reached_ms: Option<f64>,
    /// The face's hint for the failure, if it has one.
    pub hint: Option<&'static str>,
    /// trace.partial.csv was written (and its path as messages show it).
    pub trace: Option<PathBuf>,
    /// run.partial.json was written.
    pub noted: bool,
}

fn io_error(what: &Path) -> impl FnOnce(io::Error) -> FolderError + '_ {
    move |error| FolderError::Io {
        what: format!("writing {}", what.display()),
        error,
    }
}

/// Runs `scenario` (read from `input`) and writes its folder into `out`,
/// which messages call `shown`; an `extra` sink sees every output step too
/// (the Python binding keeps its arrays this way), and `progress` every
/// output time \[ms\] (an error stops the run). `hint` words a solver hint
/// in the face's terms, for run.partial.json and the message.
pub fn write_run(
    scenario: Scenario,
    input: &Path,
    settings: &RunSettings,
    (out, shown): (&Path, &Path),
    extra: Option<&mut dyn Sink>,
    progress: &mut dyn FnMut(f64) -> io::Result<()>,
    hint: fn(Hint) -> &'static str,
) -> Result<Run, FolderError> {
    let run::Columns {
        layout,
        motoneurons,
        ..
    } = run::columns(&scenario)?;
    let (trace_path, spikes_path) = (shown.join("trace.csv"), shown.join("spikes.csv"));
    let mut trace = TraceWriter::create(&out.join("trace.csv"), &trace_path, &layout)
        .map_err(io_error(&trace_path))?;
    let mut spikes = SpikeWriter::create(&out.join("spikes.csv"), &spikes_path, &motoneurons)
        .map_err(io_error(&spikes_path))?;
    let done = match extra {
        None => run::run(scenario, settings, &mut [&mut trace, &mut spikes], progress),
        Some(x) => run::run(
            scenario,
            settings,
            &mut [&mut trace, &mut spikes, x],
            progress,
        ),
    };
    let done = match done {
        Ok(done) => done,
        Err(f) => {
            let partial = keep_partial((out, shown), trace, spikes, &f.error, f.wall_s, hint);
            return Err(FolderError::Run {
                error: Box::new(f.error),
                partial,
            });
        }
    };
    trace.commit().map_err(io_error(&trace_path))?;
    spikes.commit().map_err(io_error(&spikes_path))?;
    let record = shown.join("run.json");
    let value = serde_json::to_value(done.record(input)).map_err(|e| FolderError::Io {
        what: format!("serialising {}", record.display()),
        error: io::Error::other(e),
    })?;
    set::write_record(out, "run.json", value).map_err(io_error(&record))?;
    Ok(done)
}

/// Keeps what a failed run wrote as partial files, with a note of why.
fn keep_partial(
    (out, shown): (&Path, &Path),
    trace: TraceWriter,
    spikes: SpikeWriter,
    error: &RunError,
    wall: f64,
    hint: fn(Hint) -> &'static str,
) -> Partial {
    let (t, h) = match (error, error.solver()) {
        (_, Some(e)) => (e.time(), e.hint().map(hint)),
        (
            RunError::Stalled { t } | RunError::Stiff { t, .. } | RunError::EndedEarly { t, .. },
            _,
        ) => (Some(*t), None),
        _ => (None, None),
    };
    let kept = trace.commit_as(&out.join("trace.partial.csv")).is_ok();
    let spikes_kept = spikes.commit_as(&out.join("spikes.partial.csv")).is_ok();
    let note = serde_json::json!({
        "format": "stickleg-run-partial/1",
        "status": "failed",
        "error": error.to_string(),
        "t_reached_ms": t,
        "hint": h,
        "wall_time_s": wall,
        "partial_trace": if kept { Some("trace.partial.csv") } else { None },
        "partial_spikes": if spikes_kept { Some("spikes.partial.csv") } else { None },
    });
    let noted = output::write_json(&out.join("run.partial.json"), &note).is_ok();
    Partial {
        t_reached_ms: t,
        hint: h,
        trace: kept.then(|| shown.join("trace.partial.csv")),
        noted,
    }
}
