//! The switch between walking directions (Figs. 9–11): what a direction
//! command does to the PR motoneurons, and the phase study that sends the
//! command at several phases of the step cycle.
//!
//! A PR motoneuron burst is placed in stance or swing by the trigger state
//! (β below or above 38°) at its midpoint. Forward walking puts retractor
//! bursts in stance and protractor bursts in swing; backward walking the
//! reverse. After a command, the new pattern counts as established at the
//! onset of the first PR burst from which every later one is where the new
//! direction puts it.

use crate::model::{CommandSpec, Direction, Scenario};

use crate::sim::analysis::bursts;
use crate::sim::closed_loop;
use crate::sim::config::RunConfig;
use crate::sim::metrics::{self, trigger_at, Record};
use crate::sim::outcome::RunError;
use crate::sim::target::{target, Target};

mod targets;
pub use targets::{scenario_targets, switch_targets};

mod phases;
pub use phases::{phase_study, PhasePlan, PhaseRow};

/// The phase study's default walk before the cycle the commands fall in \[ms\].
pub const PHASE_SETTLE_MS: f64 = 2000.0;
/// The phase study's default simulated time after each command \[ms\].
pub const PHASE_AFTER_MS: f64 = 1500.0;

/// What a command did.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SwitchReport {
    pub to: Direction,
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub t_command_ms: f64,
    /// Phase of the command in the step cycle: time since the last levator
    /// burst onset over the step period.
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub phase: f64,
    /// Was the leg in stance (β < 38°) at the command?
    pub in_stance: bool,
    /// Command to the onset of the first burst of the new pattern \[ms\].
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub transition_ms: f64,
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub transition_periods: f64,
    /// PR spikes between the command and the new pattern.
    pub protractor_spikes_in_transient: usize,
    pub retractor_spikes_in_transient: usize,
    /// PR spikes from the command to the end of the stance or swing it fell in.
    pub protractor_spikes_rest_of_phase: usize,
    pub retractor_spikes_rest_of_phase: usize,
    /// PR spikes in the stance or swing of the command, before it.
    pub protractor_spikes_before_in_phase: usize,
    pub retractor_spikes_before_in_phase: usize,
    /// PR spikes in the same phase (stance or swing) one step earlier.
    pub protractor_spikes_previous_phase: usize,
    pub retractor_spikes_previous_phase: usize,
    /// Protractor spikes from the command to the first retractor burst that
    /// starts after the command's stance or swing.
    pub protractor_spikes_until_next_retractor_burst: usize,
    /// Longest retractor pause containing the command, over the period.
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub retractor_pause_periods: f64,
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub protractor_pause_periods: f64,
    /// Smallest IN2 → MN_ret release from the command to the end of the
    /// phase after the command's (IN2 "stays active" if it stays above 0.5).
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub in2_min_release: f64,
    /// Step period: the last cycle before the command, and the mean over
    /// the complete cycles after it \[ms\].
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub period_before_ms: f64,
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub period_after_ms: f64,
}

/// Where the trigger state changes next after t (end of the stance or
/// swing t falls in), and where the current one began.
fn phase_bounds(r: &Record, t: f64) -> (f64, f64) {
    let start = r
        .trigger_changes
        .iter()
        .rev()
        .find(|c| c.0 <= t)
        .map_or(0.0, |c| c.0);
    let end = r
        .trigger_changes
        .iter()
        .find(|c| c.0 > t)
        .map_or(f64::INFINITY, |c| c.0);
    (start, end)
}

fn count(spikes: &[f64], a: f64, b: f64) -> usize {
    spikes.iter().filter(|&&t| t >= a && t < b).count()
}

/// The longest gap between consecutive spikes that contains t \[ms\].
fn pause_around(spikes: &[f64], t: f64) -> f64 {
    let before = spikes.iter().copied().rev().find(|&s| s < t);
    let after = spikes.iter().copied().find(|&s| s >= t);
    match (before, after) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    }
}

/// Analyses the command at `t_c` to direction `to`. `in2_release` is the
/// IN2 → MN_ret release at each output step of `r`.
pub fn report(r: &Record, dt: f64, t_c: f64, to: Direction, in2_release: &[f64]) -> SwitchReport {
    // The step before the command: its last two levator onsets.
    let lev_onsets: Vec<f64> = bursts(&r.spikes[2]).iter().map(|b| b[0]).collect();
    let prior: Vec<f64> = lev_onsets.iter().copied().filter(|&t| t <= t_c).collect();
    let (last_lev, period_before) = match prior.as_slice() {
        [.., a, b] => (*b, b - a),
        _ => (f64::NAN, f64::NAN),
    };
    let after = metrics::compute_window(r, dt, (t_c, f64::INFINITY));
    let period_after = after.mean(metrics::Metric::StepPeriodMs);
    let phase = (t_c - last_lev) / period_before;

    // PR bursts starting after the command, each placed in stance or swing.
    let (pro, ret) = (&r.spikes[0], &r.spikes[1]);
    let mut pr_bursts: Vec<(f64, bool)> = Vec::new(); // (onset, where the new direction wants it)
    for (spikes, is_ret) in [(pro, false), (ret, true)] {
        for b in bursts(spikes).into_iter().filter(|b| b[0] >= t_c) {
            let mid = 0.5 * (b[0] + b[b.len() - 1]);
            let in_stance = trigger_at(r, mid);
            let wanted_in_stance = match to {
                Direction::Forward => is_ret,
                Direction::Backward => !is_ret,
            };
            pr_bursts.push((b[0], in_stance == wanted_in_stance));
        }
    }
    pr_bursts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let established = pr_bursts
        .iter()
        .enumerate()
        .find(|(i, _)| pr_bursts[*i..].iter().all(|b| b.1))
        .map_or(f64::NAN, |(_, b)| b.0);
    let transition = established - t_c;

    let (phase_start, phase_end) = phase_bounds(r, t_c);
    let next_ret_burst = bursts(ret)
        .into_iter()
        .find(|b| b[0] >= phase_end)
        .map_or(f64::INFINITY, |b| b[0]);
    let (prev_start, prev_end) = (
        phase_start - period_before,
        phase_bounds(r, phase_start - period_before + 1.0).1,
    );
    // IN2 "stays active across the switch" (Fig. 11): from the command
    // through the next phase, where the other CPG neuron takes it over,
    // up to the onset of the phase after that.
    let next_phase_end = phase_bounds(r, phase_end + 1.0).1;
    let in2_min =
        r.t.iter()
            .zip(in2_release)
            .filter(|(t, _)| **t >= t_c && **t < next_phase_end)
            .map(|(_, v)| *v)
            .fold(f64::INFINITY, f64::min);
    SwitchReport {
        to,
        t_command_ms: t_c,
        phase,
        in_stance: trigger_at(r, t_c),
        transition_ms: transition,
        transition_periods: transition / period_before,
        protractor_spikes_in_transient: count(pro, t_c, established),
        retractor_spikes_in_transient: count(ret, t_c, established),
        protractor_spikes_rest_of_phase: count(pro, t_c, phase_end),
        retractor_spikes_rest_of_phase: count(ret, t_c, phase_end),
        protractor_spikes_before_in_phase: count(pro, phase_start, t_c),
        retractor_spikes_before_in_phase: count(ret, phase_start, t_c),
        protractor_spikes_previous_phase: count(pro, prev_start, prev_end),
        retractor_spikes_previous_phase: count(ret, prev_start, prev_end),
        protractor_spikes_until_next_retractor_burst: count(pro, t_c, next_ret_burst),
        retractor_pause_periods: pause_around(ret, t_c) / period_before,
        protractor_pause_periods: pause_around(pro, t_c) / period_before,
        in2_min_release: in2_min,
        period_before_ms: period_before,
        period_after_ms: period_after,
    }
}

/// A run with its record and the IN2 release at each output step.
pub struct Recorded {
    pub record: Record,
    /// Empty when the model has no IN2 -> MN_ret synapse (or no samples
    /// were kept).
    pub in2_release: Vec<f64>,
    pub outcome: crate::sim::outcome::Outcome,
    /// C1–C4 voltages at each output step \[mV\]; empty when the model lacks
    /// the paper's cells.
    pub cpg_v: Vec<[f64; 4]>,
}

impl Recorded {
    /// A copy of the record and outcome (the per-step extras are dropped).
    pub fn clone_light(&self) -> Recorded {
        Recorded {
            record: self.record.clone(),
            in2_release: Vec::new(),
            outcome: self.outcome.clone(),
            cpg_v: Vec::new(),
        }
    }
}

/// Runs `scenario` and keeps what the switch analysis needs.
pub fn record_run(scenario: &Scenario, config: &RunConfig) -> Result<Recorded, RunError> {
    record_run_with(scenario, config, true, |_| Ok(()))
}

/// As [`record_run`], also handing every output step to `sink`. With
/// `keep_samples` false only the events are kept, so memory does not grow
/// with the simulated time (the sink still sees every step).
pub fn record_run_with(
    scenario: &Scenario,
    config: &RunConfig,
    keep_samples: bool,
    mut sink: impl FnMut(&crate::sim::outcome::Sample<'_>) -> std::io::Result<()>,
) -> Result<Recorded, RunError> {
    let leg = crate::system::leg::Leg::new(&scenario.model)?;
    let net = &leg.network;
    // The switch analysis needs the paper's cells (IN2 and its synapse
    // onto MN_ret, C1-C4); a model without them runs and is recorded
    // without it, and its IN2 target is left out.
    let paper = scenario.model.paper_cells().ok().copied();
    let mn_ret = scenario.model.closed_loop()?.motoneurons[1];
    let syn = paper.and_then(|p| {
        net.synapses
            .iter()
            .find(|s| s.pre == p.in2 && s.post == mn_ret)
            .copied()
    });
    let cpg = paper.map(|p| p.cpg.map(|i| net.offsets[i]));
    let mut record = Record::default();
    let mut in2_release = Vec::new();
    let mut cpg_v = Vec::new();
    let a = leg.alpha_index();
    let outcome = closed_loop::run(scenario, config, |s| {
        if keep_samples {
            record.push(s, a);
            if let Some(syn) = &syn {
                in2_release.push(syn.activation(net, s.y));
            }
            if let Some(c) = cpg {
                cpg_v.push(c.map(|i| s.y[i]));
            }
        }
        sink(s)
    })?;
    record.add_events(&outcome);
    Ok(Recorded {
        record,
        in2_release,
        outcome,
        cpg_v,
    })
}

/// The scenario `base` with the commands [(0, from), (t_c, to)] and length t_end.
pub fn switch_scenario(
    base: &Scenario,
    from: Direction,
    to: Direction,
    t_c: f64,
    t_end: f64,
) -> Scenario {
    let mut s = base.clone();
    s.file.name = format!("{:?} -> {:?} at {t_c:.1} ms", from, to).to_lowercase();
    s.file.t_end_ms = t_end;
    s.file.commands = vec![
        CommandSpec {
            t_ms: 0.0,
            direction: from,
            legs: Vec::new(),
        },
        CommandSpec {
            t_ms: t_c,
            direction: to,
            legs: Vec::new(),
        },
    ];
    s
}
