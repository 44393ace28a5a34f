//! The body of `stickleg run`: integrate, write trace.csv and spikes.csv as
//! the run goes, then the metrics, the targets and run.json.

use std::path::Path;
use std::time::Instant;

use anyhow::Context;

use super::record::{
    ModelBlock, ModuliBlock, RunRecord, ScenarioBlock, StartBlock, TriggerSwitch, REST_RULE,
};
use super::{keep_partial, summary_text, RunDone, RunSettings};
use crate::cli::CliError;
use crate::cvode;
use crate::model::{self, Scenario};
use crate::output::{self, trace::SpikeWriter, trace::TraceWriter};
use crate::sim::closed_loop::MOTONEURONS;
use crate::sim::metrics;
use crate::sim::setups::SolverRecord;
use crate::sim::switching::{self, Recorded};
use crate::system::leg::{Leg, Moduli};

/// How the leg was integrated, in words (run.json and REPORT.md).
pub(crate) fn integration_name(partitioned: bool) -> &'static str {
    if partitioned {
        "partitioned (one CVODE instance for the 14 other cells, one per motoneuron, one per joint)"
    } else {
        "monolithic (one CVODE instance for all states)"
    }
}

/// Drops the commands at or after `t_end` (saying so) and returns how many
/// were dropped; a command at 0 ms is the start's and always kept.
fn drop_late_commands(scenario: &mut Scenario, t_end: f64) -> usize {
    let commands = &mut scenario.file.commands;
    let ignored = commands.iter().filter(|c| c.t_ms >= t_end).count();
    for c in commands.iter().filter(|c| c.t_ms >= t_end && c.t_ms > 0.0) {
        eprintln!(
            "warning: the command {:?} at {} ms falls at or after the end of this {t_end} ms run and is not applied (run.json: \"commands_after_t_end_ignored\")",
            c.direction, c.t_ms
        );
    }
    commands.retain(|c| c.t_ms < t_end || c.t_ms == 0.0);
    ignored
}

/// What the integration left: the recording, the wall time, the spike
/// counts and the moduli at the first output step.
struct Integrated {
    rec: Recorded,
    wall: f64,
    spike_counts: [usize; 4],
    k0: Option<Moduli>,
}

/// Integrates, streaming trace.csv and spikes.csv into `out`; a failure
/// keeps what was written as partial files.
fn integrate(
    scenario: &Scenario,
    settings: &RunSettings,
    (out, shown): (&Path, &Path),
    progress: &mut dyn FnMut(f64) -> std::io::Result<()>,
) -> Result<Integrated, CliError> {
    let leg = Leg::new(&scenario.model, "").map_err(|e| CliError::input(e.to_string()))?;
    let names: Vec<String> = leg.state_names().into_iter().map(|(n, _)| n).collect();
    let (trace_path, spikes_path) = (shown.join("trace.csv"), shown.join("spikes.csv"));
    let mut trace = TraceWriter::create(&out.join("trace.csv"), &names, leg.alpha_index())
        .with_context(|| format!("creating {}", trace_path.display()))?;
    let mut spikes = SpikeWriter::create(&out.join("spikes.csv"))
        .with_context(|| format!("creating {}", spikes_path.display()))?;
    let config = settings.config();
    // An I/O error (a full disk) names the file it hit.
    let named = |path: &Path| {
        let path = path.display().to_string();
        move |e: std::io::Error| std::io::Error::new(e.kind(), format!("{path}: {e}"))
    };
    let started = Instant::now();
    let mut k0 = None;
    let recorded = switching::record_run_with(scenario, &config, settings.metrics, |s| {
        progress(s.t)?;
        k0.get_or_insert(s.k);
        spikes.write(s.new_spikes).map_err(named(&spikes_path))?;
        trace.row(s).map_err(named(&trace_path))
    });
    let wall = started.elapsed().as_secs_f64();
    let rec = match recorded {
        Ok(rec) => rec,
        Err(e) => return Err(keep_partial(out, shown, trace, spikes, &e, wall)),
    };
    trace
        .commit()
        .with_context(|| format!("writing {}", trace_path.display()))?;
    let spike_counts = spikes.counts;
    spikes
        .commit()
        .with_context(|| format!("writing {}", spikes_path.display()))?;
    Ok(Integrated {
        rec,
        wall,
        spike_counts,
        k0,
    })
}

/// The scenario, model and start blocks of run.json.
fn provenance<'a>(
    scenario: &'a Scenario,
    input: &Path,
    label: String,
) -> (ScenarioBlock<'a>, ModelBlock<'a>, StartBlock<'a>) {
    let is_scenario = scenario.model_path.as_deref() != Some(input);
    let scenario_block = if is_scenario {
        ScenarioBlock::File {
            path: input.display().to_string(),
            sha256: crate::hash::sha256_hex(&scenario.scenario_text),
            file: &scenario.file,
        }
    } else {
        ScenarioBlock::Default {
            default: &scenario.file,
        }
    };
    let model_block = ModelBlock {
        path: label,
        sha256: crate::hash::sha256_hex(&scenario.model_text),
        numbers_sha256: model::numbers_sha256(&scenario.model_text),
        file: &scenario.model.file,
    };
    let start = match &scenario.file.start {
        Some(s) => StartBlock::Settled {
            procedure: &s.procedure,
        },
        None => StartBlock::Rest {
            alpha0_deg: scenario.file.alpha0_deg,
            beta0_deg: scenario.file.beta0_deg,
            rule: REST_RULE,
        },
    };
    (scenario_block, model_block, start)
}

/// The step metrics, the targets and the switch reports of a run (empty
/// with --no-metrics), and whether any complete step was measured.
pub(crate) struct Measured {
    pub metrics: metrics::Metrics,
    pub targets: Vec<crate::sim::target::Target>,
    pub switches: Vec<crate::sim::switching::SwitchReport>,
    pub judged: bool,
}

pub(crate) fn measure(scenario: &Scenario, rec: &Recorded, settings: &RunSettings) -> Measured {
    let dt = settings.dt;
    let (metrics, (targets, switches)) = if settings.metrics {
        (
            metrics::compute(&rec.record, dt),
            switching::scenario_targets(scenario, rec, dt),
        )
    } else {
        (Default::default(), (Vec::new(), Vec::new()))
    };
    // Without a complete cycle there is nothing to judge (no NaN rows).
    let judged = settings.metrics && metrics.cycles() > 0;
    Measured {
        metrics,
        targets,
        switches,
        judged,
    }
}

/// run.json's contents. `source`: the input path and the model's label.
fn run_record<'a>(
    scenario: &'a Scenario,
    (input, label): (&Path, String),
    settings: &RunSettings,
    run: &'a Integrated,
    ignored: usize,
    measured: &'a Measured,
) -> RunRecord<'a> {
    let (t_end, dt) = (settings.t_end, settings.dt);
    let outcome = &run.rec.outcome;
    let (scenario_block, model_block, start) = provenance(scenario, input, label);
    RunRecord {
        stickleg_version: env!("CARGO_PKG_VERSION"),
        sundials_version: cvode::sundials_version(),
        scenario: scenario_block,
        model: model_block,
        t_end_ms: t_end,
        start,
        initial_moduli: run.k0.map(ModuliBlock::from),
        commands: &scenario.file.commands,
        commands_after_t_end_ignored: ignored,
        trigger_switch_count: outcome.trigger_switch_count,
        trigger_switches: outcome
            .trigger_changes
            .iter()
            .map(|&(t_ms, on)| TriggerSwitch { t_ms, on })
            .collect(),
        switches: &measured.switches,
        output_step_ms: dt,
        spike_onsets: settings.onsets,
        solver: SolverRecord::of(&settings.options, settings.partition.as_ref()),
        solver_stats: outcome.stats,
        solver_stats_per_instance: &outcome.instances,
        solver_warnings: outcome.warning_count,
        solver_warnings_first: &outcome.warnings,
        wall_time_s: run.wall,
        timing: outcome.timing,
        spike_counts: MOTONEURONS.into_iter().zip(run.spike_counts).collect(),
        metrics_after_ms: metrics::SKIP_MS,
        metrics: &measured.metrics,
        targets: if measured.judged {
            &measured.targets
        } else {
            &[]
        },
        targets_judged: measured.judged,
    }
}

/// Runs `scenario` (read from `input`, and checked by
/// [`crate::cli::check_closed_loop`]) and writes trace.csv, spikes.csv and
/// run.json (last, with the others' sha256) to `out`, a staging folder that
/// will appear as `shown` (the name messages use); `progress` sees the
/// simulated time of every output step, and stops the run by returning an
/// error (a caller's interrupt).
pub fn execute(
    mut scenario: Scenario,
    input: &Path,
    settings: &RunSettings,
    out: &Path,
    shown: &Path,
    mut progress: impl FnMut(f64) -> std::io::Result<()>,
) -> Result<RunDone, CliError> {
    let t_end = settings.t_end;
    let label = scenario
        .model_path
        .as_ref()
        .map_or("built-in".into(), |p| p.display().to_string());
    scenario.file.t_end_ms = t_end;
    let ignored = drop_late_commands(&mut scenario, t_end);
    let run = integrate(&scenario, settings, (out, shown), &mut progress)?;
    let outcome = &run.rec.outcome;
    let measured = measure(&scenario, &run.rec, settings);
    let model_sha256 = crate::hash::sha256_hex(&scenario.model_text);
    let record = run_record(
        &scenario,
        (input, label.clone()),
        settings,
        &run,
        ignored,
        &measured,
    );
    let value = serde_json::to_value(&record).context("serialising run.json")?;
    output::set::write_record(out, "run.json", value)
        .with_context(|| format!("writing {}", shown.join("run.json").display()))?;

    let text = summary_text(
        &format!(
            "{} ms of {} in {:.2} s wall time ({} steps, {} spikes, {} trigger switches)",
            t_end,
            scenario.file.name,
            run.wall,
            outcome.stats.steps,
            run.spike_counts.iter().sum::<usize>(),
            outcome.trigger_switch_count
        ),
        t_end,
        settings.metrics.then_some(&measured.metrics),
        &measured.targets,
    );
    Ok(RunDone {
        targets: measured.targets,
        wall_s: run.wall,
        text,
        model_sha256,
        model_label: label,
        integration: integration_name(settings.partition.is_some()),
        stats: outcome.stats,
        spike_counts: run.spike_counts,
        t_end_ms: t_end,
        metrics: measured.metrics,
    })
}
