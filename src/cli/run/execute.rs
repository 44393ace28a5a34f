//! The body of `stickleg run`: the library's run with trace.csv and
//! spikes.csv as its sinks, then run.json and the printed summary.

use std::path::Path;

use super::{hint_text, summary_text, RunDone};
use crate::cli::CliError;
use crate::model::Scenario;
use crate::session::folder::{self, FolderError, Partial};
use crate::session::run::RunSettings;
use crate::sim::outcome::RunError;

/// Runs `scenario` (read from `input`, and checked by
/// `check_closed_loop`) and writes trace.csv, spikes.csv and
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
    let done = folder::write_run(
        scenario,
        input,
        settings,
        (out, shown),
        None,
        &mut progress,
        hint_text,
    )
    .map_err(|e| match e {
        FolderError::Model(e) => CliError::input(e.to_string()),
        FolderError::Io { .. } | FolderError::NotARun(_) => CliError::Run(e.into()),
        FolderError::Run { error, partial } => failure(&error, &partial),
    })?;
    for w in &done.warnings {
        eprintln!("warning: {w}");
    }
    let stats = done.recorded.outcome.stats;
    let headline = format!(
        "{} ms of {} in {:.2} s wall time ({} steps, {} spikes, {} trigger switches)",
        settings.t_end,
        done.scenario.file.name,
        done.wall_s,
        stats.steps,
        done.spike_counts.iter().sum::<usize>(),
        done.recorded.outcome.trigger_switch_count
    );
    // A body has no paper targets (they are a leg's): its legs' steps instead.
    let text = match done.scenario.model.is_body() {
        true => format!("{headline}\n\n") + &body_text(done.measured.body.as_ref()),
        false => {
            summary_text(
                &headline,
                settings.metrics.then_some(&done.measured.metrics),
                &done.measured.targets,
            ) + &further_joints_text(&done.measured.joint_metrics)
        }
    };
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

/// A body's lines: each leg's steps, then each leg's touch-down phase in
/// the reference leg's cycle.
fn body_text(body: Option<&crate::sim::metrics::legs::BodySteps>) -> String {
    let Some(b) = body else {
        return String::new();
    };
    let mut text = format!(
        "legs (cycles touch-down to touch-down after {} ms):\n",
        b.settle_ms
    );
    for l in &b.legs {
        text.push_str(&format!(
            "leg {:<8} {:>3} steps, period {:.1} ms, stance {:.1} ms, swing {:.1} ms, duty factor {:.3}\n",
            l.leg, l.steps, l.period_ms, l.stance_ms, l.swing_ms, l.duty_factor
        ));
    }
    for p in &b.phases {
        text.push_str(&format!(
            "phase of {} touch-downs in {}'s cycle: mean {:.3}, R {:.3} (n = {})\n",
            p.leg, p.reference, p.mean_phase, p.vector_strength, p.touchdowns
        ));
    }
    text
}

/// A line per joint after the paper's two: its angle's range per step and
/// each muscle's onsets per step, share in stance and burst onset phase.
fn further_joints_text(joints: &[crate::sim::metrics::joints::JointMetrics]) -> String {
    let mut text = String::new();
    for j in joints.iter().skip(2) {
        text.push_str(&format!(
            "joint {} ({}): {:.1}-{:.1} deg per step over {} steps",
            j.joint, j.angle, j.angle_min_deg.mean, j.angle_max_deg.mean, j.steps
        ));
        for m in &j.muscles {
            text.push_str(&format!(
                "; {} ({}) {:.1} onsets per step, {:.0}% in stance, burst from phase {:.3}",
                m.muscle,
                m.motoneuron,
                m.onsets_per_step.mean,
                100.0 * m.share_in_stance,
                m.burst_onset_phase.mean
            ));
        }
        text.push('\n');
    }
    text
}

/// A failed run's message: the error, the hint, where the partial trace is.
fn failure(error: &RunError, partial: &Partial) -> CliError {
    let mut msg = format!("closed-loop run failed: {error}");
    if let Some(h) = partial.hint {
        msg.push_str(&format!("\nhint: {h}"));
    }
    if let Some(trace) = &partial.trace {
        msg.push_str(&format!(
            "\nthe trace up to the failure is in {}",
            trace.display()
        ));
        if partial.noted {
            msg.push_str(" (run.partial.json says more)");
        }
    }
    CliError::Run(anyhow::anyhow!(msg))
}
