//! The phase study: the switch commanded at several phases of the step, each run from a common settled start.

use super::{
    bursts, record_run, report, switch_scenario, CommandSpec, Direction, RunConfig, RunError,
    Scenario, SwitchReport,
};

/// One row of the phase study.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhaseRow {
    pub from: Direction,
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub phase_requested: f64,
    pub report: SwitchReport,
}

/// Where a phase study sends its commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhasePlan {
    /// Number of evenly spaced phases of one step cycle.
    pub phases: usize,
    /// Time before the cycle the commands fall in \[ms\].
    pub settle_ms: f64,
    /// How long each run goes on past its command \[ms\].
    pub after_ms: f64,
}

/// Sends the command `from → to` at `plan.phases` evenly spaced phases of
/// one step cycle after `plan.settle_ms`, running `plan.after_ms` past each
/// command.
pub fn phase_study(
    base: &Scenario,
    from: Direction,
    to: Direction,
    plan: PhasePlan,
    config: &RunConfig,
    mut progress: impl FnMut(&PhaseRow),
) -> Result<Vec<PhaseRow>, RunError> {
    base.model.refuse_body("the phase study")?;
    let PhasePlan {
        phases: n,
        settle_ms: settle,
        after_ms: after,
    } = plan;
    // Where the cycles fall: levator onsets of the unswitched run.
    let mut reference = base.clone();
    reference.file.commands = vec![CommandSpec {
        t_ms: 0.0,
        direction: from,
        legs: Vec::new(),
    }];
    reference.file.t_end_ms = settle + 600.0;
    let cfg = RunConfig {
        t_end: settle + 600.0,
        ..config.clone()
    };
    let rec = record_run(&reference, &cfg)?;
    let onsets: Vec<f64> = bursts(&rec.record.spikes[2]).iter().map(|b| b[0]).collect();
    // The first levator onset in the last step period before `settle`.
    let start = onsets
        .iter()
        .copied()
        .find(|&t| t >= settle - 500.0)
        .unwrap_or(settle);
    let next = onsets
        .iter()
        .copied()
        .find(|&t| t > start + 100.0)
        .unwrap_or(start + 500.0);
    let period = next - start;
    let mut rows = Vec::new();
    for k in 0..n {
        // Mid-bin phases, so that no command falls on a levator onset.
        let phase = (k as f64 + 0.5) / n as f64;
        let t_c = start + phase * period;
        let s = switch_scenario(base, from, to, t_c, t_c + after);
        let cfg = RunConfig {
            t_end: t_c + after,
            ..config.clone()
        };
        let r = record_run(&s, &cfg)?;
        let row = PhaseRow {
            from,
            phase_requested: phase,
            report: report(&r.record, cfg.dt, t_c, to, &r.in2_release),
        };
        progress(&row);
        rows.push(row);
    }
    Ok(rows)
}
