//! The replication's own target lines: the sweeps, the scenarios' targets, the retraction share, the wall time, the CPG identity and the phase study.

use super::{
    cvode, figure_label, model, target, CliError, Direction, Line, Moduli, PhaseRow, ScenarioRun,
    SweepResult, Table, Target, Verdict, PAPER_WALL_S, STATIONARY_PERCENT, SWEEP_DT_MS,
};
use anyhow::Context;

/// A replication line: `id` unique in replicate.json, `figure` the figure
/// or scenario, `name` the claim, `requirement` what the paper says.
pub(super) fn line(
    id: String,
    figure: String,
    name: String,
    requirement: String,
    shown: String,
    verdict: Verdict,
) -> Target {
    target(id, name, shown, requirement, false)
        .in_paper(figure)
        .with_verdict(verdict)
}

/// A finding states the reading that would meet the claim: the same sweep
/// with the second modulus at the ratio of Eqs. 19–21.
pub(super) fn add_readings_to_findings(
    lines: &mut [Line],
    sweeps: &[SweepResult],
    model: &model::Model,
    options: &cvode::Options,
) -> Result<(), CliError> {
    for (line, r) in lines.iter_mut().zip(sweeps) {
        if line.verdict == Verdict::Finding {
            let eq =
                crate::sim::sweep::run(model, r.spec.kind, Moduli::Equations, SWEEP_DT_MS, options)
                    .with_context(|| {
                        format!("sweep {} with --moduli equations", r.spec.kind.name())
                    })?;
            line.shown.push_str(&format!(
                "; with the ratio of Eqs. 19–21 (--moduli equations): {:.3} deg ({:.3} %)",
                eq.angle_at_t_sw_deg, eq.relative_error_percent
            ));
        }
    }
    Ok(())
}

pub(super) fn target_lines(sweeps: &[SweepResult], runs: &[ScenarioRun]) -> Vec<Line> {
    let mut lines = Vec::new();
    for r in sweeps {
        let fig = if r.spec.kind.is_pr() {
            "Fig. 5"
        } else {
            "Fig. 5 (LD)"
        };
        lines.push(line(
            format!("{}_sweep", r.spec.kind.name()),
            fig.into(),
            format!(
                "{} sweep: angle at T_sw = {} ms",
                r.spec.kind.name(),
                r.spec.t_sw_ms
            ),
            format!(
                "{:.1} deg, relative error < {STATIONARY_PERCENT} %",
                r.spec.target_deg
            ),
            format!(
                "{:.3} deg ({:.3} %)",
                r.angle_at_t_sw_deg, r.relative_error_percent
            ),
            if r.relative_error_percent < STATIONARY_PERCENT {
                Verdict::Pass
            } else {
                Verdict::Finding
            },
        ));
    }
    for run in runs {
        let fig = figure_label(run.name);
        for r in &run.done.targets {
            lines.push(Target {
                id: format!("{}.{}", run.name, r.id),
                paper: fig.into(),
                ..r.clone()
            });
        }
        if run.name == "forward" {
            let retraction = run
                .done
                .metrics
                .mean(crate::sim::metrics::Metric::RetractionFraction);
            lines.push(line(
                "forward.retraction_share".to_string(),
                fig.into(),
                "retraction share of the step (α rising)".into(),
                "3/4 assumed for the Fig. 5 calibration (literature value, not a model claim)"
                    .into(),
                format!("{retraction:.4}"),
                Verdict::Reported,
            ));
            // A wall time depends on the machine and its load: shown beside
            // the paper's figure, never judged.
            let steps = run.done.stats.steps;
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            lines.push(line(
                "performance.wall_time".to_string(),
                "performance".into(),
                format!(
                    "wall time of {} ms of forward walking",
                    run.scenario.file.t_end_ms
                ),
                format!(
                    "{PAPER_WALL_S} s on the authors' machine (C + CVODE, p. 3270); not judged"
                ),
                format!(
                    "{:.2} s on {cores} cores ({steps} steps; shared the machine with another run)",
                    run.done.wall_s
                ),
                Verdict::Reported,
            ));
        }
    }
    lines
}

/// Largest allowed difference of the CPG voltages between two scenarios
/// \[mV\]: the CPGs get no input that depends on the direction, so only the
/// solver's error separates them (tolerance 1e-7 gives ~1e-3 mV).
pub(super) const CPG_SAME_MV: f64 = 0.05;

/// The paper's claim that a direction change leaves the CPGs alone: C1–C4
/// of every other scenario against forward walking, sample by sample.
pub(super) fn cpg_lines(traces: &[Table], runs: &[ScenarioRun]) -> Vec<Line> {
    let forward = &traces[0];
    let mut lines = Vec::new();
    for (t, run) in traces.iter().zip(runs).skip(1) {
        let mut worst: f64 = 0.0;
        let mut missing = false;
        for c in ["C1.V", "C2.V", "C3.V", "C4.V"] {
            match (forward.column(c), t.column(c)) {
                (Some(a), Some(b)) => {
                    worst = a
                        .iter()
                        .zip(b)
                        .fold(worst, |w, (x, y)| w.max((x - y).abs()))
                }
                _ => missing = true,
            }
        }
        lines.push(line(
            format!("{}.cpg_unchanged", run.name),
            figure_label(run.name).into(),
            format!(
                "C1–C4 the same as in forward walking, over all {} ms",
                run.scenario.file.t_end_ms
            ),
            format!("CPG activity unchanged (max |ΔV| < {CPG_SAME_MV} mV)"),
            if missing {
                "C1–C4 columns missing".into()
            } else {
                format!("max |ΔV| = {worst:.2e} mV")
            },
            Verdict::of(!missing && t.rows() == forward.rows() && worst < CPG_SAME_MV),
        ));
    }
    lines
}

/// The paper's claim that a switch takes effect within a step at whatever
/// phase the command comes: per direction, the longest time to the new
/// pattern over the phases, and each phase's time.
pub(super) fn phase_lines(rows: &[PhaseRow]) -> Vec<Line> {
    let mut lines = Vec::new();
    for (from, to, fig) in [
        (Direction::Forward, Direction::Backward, "Fig. 10"),
        (Direction::Backward, Direction::Forward, "Fig. 11"),
    ] {
        let mine: Vec<&PhaseRow> = rows.iter().filter(|r| r.from == from).collect();
        if mine.is_empty() {
            continue;
        }
        let worst = mine
            .iter()
            .map(|r| r.report.transition_periods)
            .fold(0.0, f64::max);
        let each: Vec<String> = mine
            .iter()
            .map(|r| format!("{:.2}: {:.0} ms", r.report.phase, r.report.transition_ms))
            .collect();
        lines.push(line(
                format!("phase_study.{from:?}_to_{to:?}").to_lowercase(),
                format!("{fig}, phase study"),
                format!("{from:?} → {to:?} at {} phases of the step: longest time to the new pattern [periods]", mine.len()),
                "within one step at any phase (no multi-cycle transient)".into(),
                format!("{worst:.3} (phase: time = {})", each.join(", ")),
                Verdict::of(worst <= 1.0),
            ));
    }
    lines
}
