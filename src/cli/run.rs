//! `stickleg run`: a closed-loop simulation of a scenario (or of a model
//! with the default forward-walking scenario).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use serde_json::json;

use super::{begin_out, commit_out, positive, print_stdout, CliError, SolverArgs};
use crate::cvode;
use crate::model::{self, Scenario};
use crate::output::{self, trace::TraceWriter};
use crate::sim::closed_loop::{OnsetDetection, RunConfig, MOTONEURONS};
use crate::sim::metrics;
use crate::sim::switching;
use crate::system::leg::Leg;

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file (e.g. models/forward.json) or model file (run with the
    /// default scenario: forward walking from α = 28°, β = 30°).
    pub input: PathBuf,
    /// Folder for trace.csv, spikes.csv and run.json (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Length of the run [ms] (default: the scenario's t_end_ms; 14000 for a bare model).
    #[arg(long, allow_hyphen_values = true)]
    pub t_end_ms: Option<f64>,
    /// Output step of trace.csv [ms].
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub dt_ms: f64,
    /// How spike onsets are found: root finding, or the paper's check at output steps.
    #[arg(long, value_enum, default_value_t = OnsetsArg::Roots)]
    pub onsets: OnsetsArg,
    /// Skip the step metrics and targets: nothing but the events is kept in
    /// memory, so memory stays flat however long the run (for very long runs).
    #[arg(long)]
    pub no_metrics: bool,
    /// Longest run accepted [ms] (a guard against a mistyped --t-end-ms).
    #[arg(long, default_value_t = 1.0e7, allow_hyphen_values = true)]
    pub max_t_end_ms: f64,
    /// Most rows trace.csv may get, t_end / dt + 1 (about 1 kB each; the
    /// default allows some 10 GB).
    #[arg(long, default_value_t = 10_000_000)]
    pub max_rows: u64,
    #[command(flatten)]
    pub solver: SolverArgs,
}

/// `--onsets`: how spike onsets are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OnsetsArg {
    /// Upward threshold crossings located by CVODE's root finding
    Roots,
    /// The paper's scheme: an onset is recognised at the first output step at which V is above threshold and was below it one step before, and is dated to that output step
    OutputSteps,
}

impl From<OnsetsArg> for OnsetDetection {
    fn from(a: OnsetsArg) -> Self {
        match a {
            OnsetsArg::Roots => OnsetDetection::Roots,
            OnsetsArg::OutputSteps => OnsetDetection::OutputSteps,
        }
    }
}

/// Default solver setup of closed-loop runs.
pub use super::RUN_DEFAULTS;
/// Length of a run of a bare model file [ms] (the paper's typical 14 s).
pub const DEFAULT_T_END_MS: f64 = 14_000.0;

/// A failed run keeps its trace and spikes up to the failure as
/// `trace.partial.csv` and `spikes.partial.csv`, with `run.partial.json`
/// saying what failed, when and what to try; files of an earlier complete
/// run in the folder are left as they were.
fn keep_partial(
    out: &std::path::Path,
    shown: &std::path::Path,
    trace: TraceWriter,
    spikes: output::trace::SpikeWriter,
    error: &crate::sim::closed_loop::RunError,
    wall: f64,
) -> CliError {
    use crate::sim::closed_loop::RunError;
    let (t, hint) = match error {
        RunError::Solver(e) => (e.time(), e.hint().map(hint_text)),
        RunError::Stalled { t } => (Some(*t), None),
        _ => (None, None),
    };
    let kept = trace.commit_as(&out.join("trace.partial.csv")).is_ok();
    let spikes_kept = spikes.commit_as(&out.join("spikes.partial.csv")).is_ok();
    let note = json!({
        "format": "stickleg-run-partial/1",
        "status": "failed",
        "error": error.to_string(),
        "t_reached_ms": t,
        "hint": hint,
        "wall_time_s": wall,
        "partial_trace": if kept { Some("trace.partial.csv") } else { None },
        "partial_spikes": if spikes_kept { Some("spikes.partial.csv") } else { None },
    });
    let noted = output::write_json(&out.join("run.partial.json"), &note).is_ok();
    let mut msg = format!("closed-loop run failed: {error}");
    if let Some(h) = hint {
        msg.push_str(&format!("\nhint: {h}"));
    }
    if kept {
        msg.push_str(&format!(
            "\nthe trace up to the failure is in {}",
            shown.join("trace.partial.csv").display()
        ));
        if noted {
            msg.push_str(" (run.partial.json says more)");
        }
    }
    CliError::Run(anyhow::anyhow!(msg))
}

/// A solver hint in terms of this command's flags.
pub(crate) fn hint_text(h: cvode::Hint) -> &'static str {
    use cvode::Hint;
    match h {
        Hint::MoreSteps => "raise --max-steps, or check for chattering events",
        Hint::LooserTolerances => {
            "loosen --rtol/--atol; the requested accuracy is below machine precision"
        }
        Hint::UnmarkedDiscontinuity => {
            "loosen --rtol/--atol, or check the model for discontinuities that are not solver events"
        }
        Hint::OutOfRange => "a parameter drives the model out of range; check the model file",
    }
}

pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let t_end_flag = args
        .t_end_ms
        .map(|t| positive("--t-end-ms", t))
        .transpose()?;
    let scenario: Scenario =
        model::load_run_input(&args.input, t_end_flag.unwrap_or(DEFAULT_T_END_MS))
            .map_err(|e| CliError::input(e.to_string()))?;
    let t_end = t_end_flag.unwrap_or(scenario.file.t_end_ms);
    let dt = positive("--dt-ms", args.dt_ms)?;
    if dt > t_end {
        return Err(CliError::input(format!(
            "--dt-ms: must not exceed the run's length ({t_end} ms), got {dt}"
        )));
    }
    let max_t_end = positive("--max-t-end-ms", args.max_t_end_ms)?;
    if t_end > max_t_end {
        return Err(CliError::input(format!(
            "--t-end-ms: {} ms is longer than --max-t-end-ms ({} ms); raise that if you mean it",
            num(t_end),
            num(max_t_end)
        )));
    }
    let rows = (t_end / dt).ceil() + 1.0;
    if rows > args.max_rows as f64 {
        return Err(CliError::input(format!(
            "--dt-ms: {} ms over {} ms gives {} rows of trace.csv, more than --max-rows ({}); raise that if you mean it",
            num(dt),
            num(t_end),
            num(rows),
            args.max_rows
        )));
    }
    let settings = RunSettings {
        t_end,
        dt,
        onsets: args.onsets.into(),
        options: args.solver.options(&RUN_DEFAULTS)?,
        partition: args.solver.partition(&RUN_DEFAULTS)?,
        metrics: !args.no_metrics,
    };
    super::check_closed_loop(&scenario, &args.input)?;
    let staging = begin_out(&args.out)?;
    let target = staging.target().to_path_buf();
    let done = match execute(
        scenario,
        &args.input,
        &settings,
        staging.dir(),
        &target,
        |_| {},
    ) {
        Ok(done) => done,
        Err(e) => {
            // Partial files go beside the earlier set; the rest is dropped.
            staging.keep_partial();
            return Err(e);
        }
    };
    commit_out(staging)?;
    print_stdout(&format!(
        "{}wrote trace.csv, spikes.csv and run.json to {}\n",
        done.text,
        args.out.display()
    ))
}

/// run.json's `solver` block: the integration, each instance kind's setup
/// and the common settings.
fn integration_name(partitioned: bool) -> &'static str {
    if partitioned {
        "partitioned (one CVODE instance for the 14 other cells, one per motoneuron, one per joint)"
    } else {
        "monolithic (one CVODE instance for all states)"
    }
}

fn solver_block(
    options: &cvode::Options,
    partition: Option<&crate::sim::closed_loop::PartitionOptions>,
) -> serde_json::Value {
    json!({
        "integration": integration_name(partition.is_some()),
        "instances": partition.map(|p| json!({
            "network": output::SolverSetup::describe(&p.network),
            "motoneurons": output::SolverSetup::describe(&p.motoneurons),
            "joints": output::SolverSetup::describe(&p.joints),
        })),
        "setup": output::SolverSetup::describe(options),
        "method": options.method,
        "nonlinear_solver": options.nonlinear,
        "linear_solver": output::SolverSetup::of(options).linear_solver,
        "jacobian": output::SolverSetup::of(options).jacobian,
        "rtol": options.rtol,
        "atol": options.atol,
        "max_steps_per_output": options.max_steps,
        "suits": output::SolverSetup::suits(options),
    })
}

/// What `stickleg run` prints: the headline, the targets (when a complete
/// cycle was measured) and the main fractions. `m`: the metrics, `None`
/// with --no-metrics.
fn summary_text(
    headline: &str,
    t_end: f64,
    m: Option<&std::collections::BTreeMap<&'static str, metrics::Stat>>,
    targets: &[crate::sim::target::Row],
) -> String {
    let with_metrics = m.is_some();
    let empty = Default::default();
    let m = m.unwrap_or(&empty);
    let mut text = format!(
        "{headline}\n\ntargets (means over the cycles after {} ms):\n",
        metrics::SKIP_MS
    );
    // The step metrics average whole cycles after SKIP_MS: a shorter run has
    // none, and its targets would read NaN. Say so instead of judging.
    let cycles = m.get("step_period_ms").map_or(0, |s| s.n);
    let judged = with_metrics && cycles > 0;
    if with_metrics && !judged {
        eprintln!(
            "warning: no complete step cycle after {} ms in this {t_end} ms run: the step metrics and targets are not judged (run.json: \"targets_judged\": false)",
            metrics::SKIP_MS
        );
        text.push_str(&format!(
            "(no complete step cycle after {} ms: targets not judged)\n",
            metrics::SKIP_MS
        ));
    }
    for r in targets.iter().filter(|_| judged) {
        text.push_str(&format!(
            "{}  {:<60} {:<34} [{}]\n",
            r.verdict.label(),
            r.target,
            r.value,
            r.requirement
        ));
    }
    let g = |k: &str| m.get(k).map_or(f64::NAN, |s| s.mean);
    if judged {
        text.push_str(&format!(
            "trigger on (beta < 38 deg) for {:.4} of the period; retractor burst {:.4}, retraction {:.4}\n",
            g("trigger_on_fraction"),
            g("retractor_burst_fraction"),
            g("retraction_fraction")
        ));
    } else if !with_metrics {
        text.push_str("(metrics and targets skipped: --no-metrics)\n");
    }
    text
}

/// A number for a message: plain in the usual range, else in e-notation
/// (1e308 rather than 309 digits).
fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// What a run is asked to do, flags already checked.
#[derive(Debug, Clone)]
pub struct RunSettings {
    pub t_end: f64,
    pub dt: f64,
    pub onsets: OnsetDetection,
    pub options: cvode::Options,
    /// The partitioned solver's settings, if it is the one used.
    pub partition: Option<crate::sim::closed_loop::PartitionOptions>,
    /// Compute the step metrics and targets (keeps every sample in memory).
    pub metrics: bool,
}

/// A finished run, typed: the target rows, the printed summary and what the
/// replication report needs (run.json holds all of it and more).
pub struct RunDone {
    pub targets: Vec<crate::sim::target::Row>,
    pub wall_s: f64,
    pub text: String,
    /// The model file's path (or "built-in") and sha256.
    pub model_label: String,
    pub model_sha256: String,
    /// How the leg was integrated, in words.
    pub integration: &'static str,
    pub stats: cvode::Stats,
    /// Onsets per motoneuron, in the order of `MOTONEURONS`.
    pub spike_counts: [usize; 4],
    pub t_end_ms: f64,
    /// The step metrics (empty with --no-metrics).
    pub metrics: std::collections::BTreeMap<&'static str, metrics::Stat>,
}

/// Runs `scenario` (read from `input`, and checked by
/// [`super::check_closed_loop`]) and writes trace.csv, spikes.csv and
/// run.json (last, with the others' sha256) to `out`, a staging folder that
/// will appear as `shown` (the name messages use); `progress` sees the
/// simulated time of every output step.
pub fn execute(
    mut scenario: Scenario,
    input: &std::path::Path,
    settings: &RunSettings,
    out: &std::path::Path,
    shown: &std::path::Path,
    mut progress: impl FnMut(f64),
) -> Result<RunDone, CliError> {
    let RunSettings {
        t_end,
        dt,
        onsets,
        ref options,
        ref partition,
        metrics: with_metrics,
    } = *settings;
    let label = scenario
        .model_path
        .as_ref()
        .map_or("built-in".into(), |p| p.display().to_string());
    let leg = Leg::new(&scenario.model, &label).map_err(|e| CliError::input(e.to_string()))?;
    let names: Vec<String> = leg.state_names().into_iter().map(|(n, _)| n).collect();

    let trace_path = shown.join("trace.csv");
    let mut trace = TraceWriter::create(&out.join("trace.csv"), &names, leg.alpha_index())
        .with_context(|| format!("creating {}", trace_path.display()))?;
    let config = RunConfig {
        dt,
        onsets,
        keep_events: with_metrics,
        ..RunConfig::new(t_end, options.clone(), partition.clone())
    };
    scenario.file.t_end_ms = t_end;
    let ignored = scenario
        .file
        .commands
        .iter()
        .filter(|c| c.t_ms >= t_end)
        .count();
    for c in scenario
        .file
        .commands
        .iter()
        .filter(|c| c.t_ms >= t_end && c.t_ms > 0.0)
    {
        eprintln!(
            "warning: the command {:?} at {} ms falls at or after the end of this {t_end} ms run and is not applied (run.json: \"commands_after_t_end_ignored\")",
            c.direction, c.t_ms
        );
    }
    scenario
        .file
        .commands
        .retain(|c| c.t_ms < t_end || c.t_ms == 0.0);
    let started = Instant::now();
    let spikes_path = shown.join("spikes.csv");
    let mut spikes = output::trace::SpikeWriter::create(&out.join("spikes.csv"))
        .with_context(|| format!("creating {}", spikes_path.display()))?;
    // An I/O error (a full disk) names the file it hit.
    let named = |path: &std::path::Path| {
        let path = path.display().to_string();
        move |e: std::io::Error| std::io::Error::new(e.kind(), format!("{path}: {e}"))
    };
    let mut k0 = None;
    let rec = match switching::record_run_with(&scenario, &config, with_metrics, |s| {
        progress(s.t);
        k0.get_or_insert(s.k);
        spikes.write(s.new_spikes).map_err(named(&spikes_path))?;
        trace.row(s).map_err(named(&trace_path))
    }) {
        Ok(rec) => rec,
        Err(e) => {
            return Err(keep_partial(
                out,
                shown,
                trace,
                spikes,
                &e,
                started.elapsed().as_secs_f64(),
            ))
        }
    };
    let wall = started.elapsed().as_secs_f64();
    trace
        .commit()
        .with_context(|| format!("writing {}", trace_path.display()))?;
    let outcome = &rec.outcome;
    let spike_counts = spikes.counts;
    spikes
        .commit()
        .with_context(|| format!("writing {}", spikes_path.display()))?;
    let record = &rec.record;
    let (m, (targets, switches)) = if with_metrics {
        (
            metrics::compute(record, dt),
            switching::scenario_targets(&scenario, &rec, dt),
        )
    } else {
        (Default::default(), (Vec::new(), Vec::new()))
    };

    let model_sha256 = output::sha256_hex(&scenario.model_text);
    let is_scenario = scenario.model_path.as_deref() != Some(input);
    let run_json = json!({
        "stickleg_version": env!("CARGO_PKG_VERSION"),
        "sundials_version": cvode::sundials_version(),
        "scenario": if is_scenario {
            json!({"path": input.display().to_string(), "sha256": output::sha256_hex(&scenario.scenario_text), "file": scenario.file})
        } else {
            json!({"default": scenario.file})
        },
        "model": {
            "path": label,
            "sha256": model_sha256,
            "numbers_sha256": model::numbers_sha256(&scenario.model_text),
            "file": scenario.model.file,
        },
        "t_end_ms": t_end,
        "start": match &scenario.file.start {
            Some(s) => json!({"kind": "settled", "procedure": s.procedure}),
            None => json!({"kind": "rest", "alpha0_deg": scenario.file.alpha0_deg, "beta0_deg": scenario.file.beta0_deg,
                "rule": "every neuron at its leak reversal with steady gates, the leg at rest; each pair's moduli at the stationary pair of the nearer end position"}),
        },
        "initial_moduli_mN_per_mm2": k0.map(|k| json!({"k_pro": k.k_protractor, "k_ret": k.k_retractor, "k_lev": k.k_levator, "k_dep": k.k_depressor})),
        "commands": scenario.file.commands,
        "commands_after_t_end_ignored": ignored,
        "trigger_switch_count": outcome.trigger_switch_count,
        "trigger_switches": outcome.trigger_changes.iter().map(|&(t, on)| json!({"t_ms": t, "on": on})).collect::<Vec<_>>(),
        "switches": switches,
        "output_step_ms": dt,
        "spike_onsets": onsets,
        "solver": solver_block(options, partition.as_ref()),
        "kisao": output::kisao(options),
        "solver_stats": outcome.stats,
        "solver_stats_per_instance": outcome.instances,
        "solver_warnings": outcome.warning_count,
        "solver_warnings_first": outcome.warnings,
        "wall_time_s": wall,
        "timing": outcome.timing,
        "spike_counts": MOTONEURONS.iter().enumerate().map(|(i, n)| (n.to_string(), spike_counts[i])).collect::<std::collections::BTreeMap<_, _>>(),
        "metrics_after_ms": metrics::SKIP_MS,
        "metrics": m,
        // Without a complete cycle there is nothing to judge (no NaN rows).
        "targets": if m.get("step_period_ms").is_some_and(|s| s.n > 0) { json!(targets) } else { json!([]) },
        "targets_judged": with_metrics && m.get("step_period_ms").is_some_and(|s| s.n > 0),
    });
    output::set::write_record(out, "run.json", run_json)
        .with_context(|| format!("writing {}", shown.join("run.json").display()))?;

    let text = summary_text(
        &format!(
            "{} ms of {} in {wall:.2} s wall time ({} steps, {} spikes, {} trigger switches)",
            t_end,
            scenario.file.name,
            outcome.stats.steps,
            spike_counts.iter().sum::<usize>(),
            outcome.trigger_switch_count
        ),
        t_end,
        with_metrics.then_some(&m),
        &targets,
    );
    Ok(RunDone {
        targets,
        wall_s: wall,
        text,
        model_sha256,
        model_label: label,
        integration: integration_name(partition.is_some()),
        stats: outcome.stats,
        spike_counts,
        t_end_ms: t_end,
        metrics: m,
    })
}
