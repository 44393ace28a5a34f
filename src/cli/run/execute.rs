//! The body of `stickleg run`: the library's run with trace.csv and
//! spikes.csv as its sinks, then run.json and the printed summary.

use std::path::Path;

use anyhow::Context;

use super::{keep_partial, summary_text, RunDone};
use crate::cli::CliError;
use crate::model::roles::MOTONEURONS;
use crate::model::Scenario;
use crate::output::{self, trace::SpikeWriter, trace::TraceWriter};
use crate::session::run::{self, RunSettings};

/// Runs `scenario` (read from `input`, and checked by
/// [`crate::cli::check_closed_loop`]) and writes trace.csv, spikes.csv and
/// run.json (last, with the others' sha256) to `out`, a staging folder that
/// will appear as `shown` (the name messages use); `progress` sees the
/// simulated time of every output step, and stops the run by returning an
/// error (a caller's interrupt). A failure keeps what was written as
/// partial files.
pub fn execute(
    scenario: Scenario,
    input: &Path,
    settings: &RunSettings,
    out: &Path,
    shown: &Path,
    mut progress: impl FnMut(f64) -> std::io::Result<()>,
) -> Result<RunDone, CliError> {
    let run::Columns { names, alpha, .. } =
        run::columns(&scenario).map_err(|e| CliError::input(e.to_string()))?;
    let (trace_path, spikes_path) = (shown.join("trace.csv"), shown.join("spikes.csv"));
    let mut trace = TraceWriter::create(&out.join("trace.csv"), &trace_path, &names, alpha)
        .with_context(|| format!("creating {}", trace_path.display()))?;
    let mut spikes = SpikeWriter::create(&out.join("spikes.csv"), &spikes_path, &MOTONEURONS)
        .with_context(|| format!("creating {}", spikes_path.display()))?;
    let done = run::run(
        scenario,
        settings,
        &mut [&mut trace, &mut spikes],
        &mut progress,
    );
    let done = match done {
        Ok(done) => done,
        Err(f) => return Err(keep_partial(out, shown, trace, spikes, &f.error, f.wall_s)),
    };
    for w in &done.warnings {
        eprintln!("warning: {w}");
    }
    trace
        .commit()
        .with_context(|| format!("writing {}", trace_path.display()))?;
    spikes
        .commit()
        .with_context(|| format!("writing {}", spikes_path.display()))?;
    let value = serde_json::to_value(done.record(input)).context("serialising run.json")?;
    output::set::write_record(out, "run.json", value)
        .with_context(|| format!("writing {}", shown.join("run.json").display()))?;

    let stats = done.recorded.outcome.stats;
    let text = summary_text(
        &format!(
            "{} ms of {} in {:.2} s wall time ({} steps, {} spikes, {} trigger switches)",
            settings.t_end,
            done.scenario.file.name,
            done.wall_s,
            stats.steps,
            done.spike_counts.iter().sum::<usize>(),
            done.recorded.outcome.trigger_switch_count
        ),
        settings.t_end,
        settings.metrics.then_some(&done.measured.metrics),
        &done.measured.targets,
    );
    Ok(RunDone {
        model_sha256: crate::hash::sha256_hex(&done.scenario.model_text),
        model_label: done.model_label(),
        integration: settings.integration.describe(),
        wall_s: done.wall_s,
        text,
        stats,
        spike_counts: done.spike_counts,
        t_end_ms: settings.t_end,
        targets: done.measured.targets,
        metrics: done.measured.metrics,
    })
}
