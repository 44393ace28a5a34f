//! `stickleg replicate`: the paper reproduced in one command. Runs the
//! Fig. 5 sweeps and the four walking scenarios, draws Figs. 5, 6, 7, 10
//! and 11 from the files the runs wrote, and writes REPORT.md with every
//! target checked.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::phases::{AFTER_MS, SETTLE_MS};
use super::run::{execute, RunDone, RunSettings};
use super::sweep::{STATIONARY_PERCENT, SWEEP_DEFAULTS};
use super::RUN_DEFAULTS;
use super::{begin_out, commit_out, prepare_out_dir, print_stdout, CliError, SolverArgs};
use crate::cvode;
use crate::model::Direction;
use crate::model::{self, Scenario};
use crate::output::{self, figures::Figure, paper, table::Table};
use crate::sim::closed_loop::{OnsetDetection, RunConfig, RunError};
use crate::sim::sweep::{Moduli, SweepKind, SweepResult};
use crate::sim::switching::{self, PhaseRow};
use crate::sim::target::{target, Target, Verdict};

#[derive(Debug, clap::Args)]
pub struct ReplicateArgs {
    /// Folder for the figures, REPORT.md and the data of every run.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Folder holding leg.json and the scenario files.
    #[arg(long, default_value = "models")]
    pub models: PathBuf,
    /// Scenarios run at the same time (each on one core).
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Command phases per direction in the phase study (0: skip it).
    #[arg(long, default_value_t = 8)]
    pub phases: usize,
    /// No progress bar (it is also hidden when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub solver: SolverArgs,
}

/// The scenarios, in the order of the report: (file, what the paper shows).
const SCENARIOS: [(&str, &str); 4] = [
    ("forward", "Figs. 6 and 7: forward walking"),
    ("backward", "Fig. 9: backward walking"),
    ("switch_fb", "Fig. 10: forward, then backward"),
    ("switch_bf", "Fig. 11: backward, then forward"),
];

/// The figure a scenario's rows belong to in the report's target table.
fn figure_label(scenario: &str) -> &'static str {
    match scenario {
        "forward" => "Figs. 6, 7",
        "backward" => "backward (Fig. 9)",
        "switch_fb" => "Fig. 10",
        _ => "Fig. 11",
    }
}

/// Output step of the scenario traces [ms].
const TRACE_DT_MS: f64 = 0.5;
/// Output step of the sweeps [ms].
const SWEEP_DT_MS: f64 = 0.5;
/// Window of Figs. 6 and 7 [ms]: three steps after the first 4 s.
const WALK_WINDOW_MS: (f64, f64) = (4000.0, 5500.0);
/// Half-width of the windows of Figs. 10 and 11 around the command [ms].
const SWITCH_HALF_WINDOW_MS: f64 = 1000.0;
/// The paper's cost of a 14 s simulation (C and CVODE, p. 3270) [s].
const PAPER_WALL_S: f64 = 10.7;

/// A line of the replication table: a [`Target`] whose `paper` names the
/// figure or scenario it belongs to.
type Line = Target;

/// A replication line: `id` unique in replicate.json, `figure` the figure
/// or scenario, `name` the claim, `requirement` what the paper says.
fn line(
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

struct ScenarioRun {
    name: &'static str,
    what: &'static str,
    scenario: Scenario,
    done: RunDone,
}

pub fn run(args: &ReplicateArgs) -> Result<(), CliError> {
    let started = Instant::now();
    if args.jobs == 0 {
        return Err(CliError::input("--jobs: must be >= 1, got 0"));
    }
    let run_options = args.solver.options(&RUN_DEFAULTS)?;
    let partition = args.solver.partition(&RUN_DEFAULTS)?;
    let sweep_options = args.solver.options(&SWEEP_DEFAULTS)?;
    let scenarios = load_scenarios(&args.models)?;
    let staging = begin_out(&args.out)?;
    let out = staging.dir().to_path_buf();
    let shown = args.out.clone();

    // The phase study's runs: a reference run and one per phase, each
    // direction (their length is known only roughly before they start).
    let phase_ms = 2.0 * (SETTLE_MS + 600.0 + args.phases as f64 * (SETTLE_MS + 250.0 + AFTER_MS));
    let total_ms: f64 = scenarios.iter().map(|s| s.2.file.t_end_ms).sum::<f64>()
        + if args.phases > 0 { phase_ms } else { 0.0 };
    let bar = progress_bar(args.quiet, total_ms);

    // Fig. 5 and its LD counterpart.
    bar.set_message("sweeps");
    let sweep_dir = prepare_out_dir(&out.join("sweeps"))?;
    let (leg_model, leg_label) = {
        let p = &scenarios[0].2;
        (
            p.model.clone(),
            p.model_path
                .as_ref()
                .map_or("built-in".into(), |p| p.display().to_string()),
        )
    };
    let sweeps = super::sweep::execute(
        &leg_model,
        &leg_label,
        Moduli::Printed,
        SWEEP_DT_MS,
        &sweep_options,
        &sweep_dir,
    )?;

    // The scenarios, `--jobs` at a time; each reports its simulated time.
    let settings = RunSettings {
        t_end: 0.0,
        dt: TRACE_DT_MS,
        onsets: OnsetDetection::Roots,
        options: run_options.clone(),
        partition: partition.clone(),
        metrics: true,
    };
    let runs = run_scenarios(scenarios, &settings, args.jobs, &out, &shown, &bar)?;

    // The phase study, one direction per thread.
    let mut phase_rows = Vec::new();
    if args.phases > 0 {
        bar.set_message("phase study");
        let config = RunConfig {
            dt: TRACE_DT_MS,
            ..RunConfig::new(0.0, run_options.clone(), partition.clone())
        };
        phase_rows = phase_study(&runs[0].scenario, args.phases, &config, &bar)?;
        let dir = prepare_out_dir(&out.join("phases"))?;
        super::phases::write_files(&dir, &phase_rows, SETTLE_MS, AFTER_MS)?;
    }
    bar.set_position(total_ms as u64);

    bar.set_message("figures");
    let read = |p: PathBuf| {
        Table::read(&p)
            .map_err(|e| CliError::Run(anyhow::anyhow!("reading back {}: {e}", p.display())))
    };
    let traces: Vec<Table> = runs
        .iter()
        .map(|r| read(out.join(r.name).join("trace.csv")))
        .collect::<Result<_, _>>()?;
    let sweep_tables: Vec<Table> = SweepKind::ALL
        .iter()
        .map(|k| read(sweep_dir.join(format!("sweep_{}.csv", k.name()))))
        .collect::<Result<_, _>>()?;
    let figures = draw_figures(&out, &sweep_tables, &traces, &runs)?;
    bar.finish_and_clear();

    let mut lines = target_lines(&sweeps, &runs);
    add_readings_to_findings(&mut lines, &sweeps, &leg_model, &sweep_options)?;
    lines.extend(cpg_lines(&traces, &runs));
    lines.extend(phase_lines(&phase_rows));
    let solver_words = |o: &cvode::Options| {
        format!(
            "{}; rtol {:e}, atol {}",
            output::SolverSetup::describe(o),
            o.rtol,
            crate::cli::atol_value(&o.atol)
        )
    };
    let first = &runs[0];
    let report = output::report::render(&output::report::Report {
        targets: &lines,
        sweeps: &sweeps,
        runs: runs
            .iter()
            .map(|r| output::report::ReportRun {
                name: r.name,
                what: r.what,
                t_end_ms: r.done.t_end_ms,
                wall_s: r.done.wall_s,
                stats: r.done.stats,
                spike_counts: r.done.spike_counts,
            })
            .collect(),
        figures: &figures,
        model_label: &first.done.model_label,
        model_sha256: &first.done.model_sha256,
        model_text: &first.scenario.model_text,
        integration: first.done.integration,
        run_solver: solver_words(&run_options),
        sweep_solver: solver_words(&sweep_options),
        trace_dt_ms: TRACE_DT_MS,
        sweep_dt_ms: SWEEP_DT_MS,
        total_s: started.elapsed().as_secs_f64(),
    });
    output::write_file(&out.join("REPORT.md"), report.as_bytes())
        .with_context(|| format!("writing {}", shown.join("REPORT.md").display()))?;
    // The scenario folders' sets must hold together before the whole is
    // swapped in (each run.json lists its siblings' sha256).
    for r in &runs {
        output::set::verify(&out.join(r.name), "run.json")
            .map_err(|e| CliError::Run(anyhow::anyhow!("checking scenario {}: {e}", r.name)))?;
    }
    output::set::write_record(
        &out,
        "replicate.json",
        serde_json::json!({
            "stickleg_version": env!("CARGO_PKG_VERSION"),
            "command": "replicate",
            "scenarios": runs.iter().map(|r| r.name).collect::<Vec<_>>(),
            "phases": args.phases,
            "wall_time_s": started.elapsed().as_secs_f64(),
            "targets": &lines,
        }),
    )
    .with_context(|| format!("writing {}", shown.join("replicate.json").display()))?;
    commit_out(staging)?;
    let text = summary(&lines, &figures, &shown, started.elapsed().as_secs_f64());
    print_stdout(&text)?;
    let fail = output::report::Tally::of(&lines).fail;
    if fail > 0 {
        return Err(CliError::Mismatch(format!(
            "{fail} target{} fail (REPORT.md lists them)",
            if fail == 1 { "" } else { "s" }
        )));
    }
    Ok(())
}

/// A finding states the reading that would meet the claim: the same sweep
/// with the second modulus at the ratio of Eqs. 19–21.
fn add_readings_to_findings(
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

/// What the command prints at the end: the tally, the failures and
/// findings, and where the files are.
fn summary(lines: &[Line], figures: &[(String, String)], shown: &Path, wall_s: f64) -> String {
    let mut text = format!(
        "replicated in {:.1} s: {}\n",
        wall_s,
        output::report::Tally::of(lines).sentence()
    );
    for l in lines
        .iter()
        .filter(|l| matches!(l.verdict, Verdict::Fail | Verdict::Finding))
    {
        text.push_str(&format!(
            "  {:<7} {}: {}: {} (paper: {})\n",
            l.verdict.label(),
            l.paper,
            l.name,
            l.shown,
            l.requirement
        ));
    }
    text.push_str(&format!(
        "report: {}\nfigures: {}\ndata: {}/sweeps and {}/<scenario>/ (trace.csv, spikes.csv, run.json)\n",
        shown.join("REPORT.md").display(),
        figures.iter().map(|(f, _)| format!("{f}.png")).collect::<Vec<_>>().join(", "),
        shown.display(),
        shown.display()
    ));
    text
}

/// A scenario of [`SCENARIOS`]: name, what it shows, the loaded file, its path.
type ScenarioFileRef = (&'static str, &'static str, Scenario, PathBuf);

/// The four scenario files under `--models`, checked before anything runs.
fn load_scenarios(models: &Path) -> Result<Vec<ScenarioFileRef>, CliError> {
    SCENARIOS
        .iter()
        .map(|&(name, what)| {
            let path = models.join(format!("{name}.json"));
            if !path.is_file() {
                return Err(CliError::input(format!(
                    "--models {}: no scenario file {name}.json there",
                    models.display()
                )));
            }
            let s = model::load_run_input(&path, super::run::DEFAULT_T_END_MS)
                .map_err(|e| CliError::input(e.to_string()))?;
            super::check_closed_loop(&s, &path)?;
            Ok((name, what, s, path))
        })
        .collect()
}

/// The progress bar over simulated milliseconds (hidden with `--quiet`).
fn progress_bar(quiet: bool, total_ms: f64) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(total_ms as u64), ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} simulated ms, {elapsed} elapsed, about {eta} left  {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix("replicate");
    bar
}

/// Runs the scenarios, `jobs` at a time, each into `out/<name>`; each
/// reports its simulated time to `bar`.
fn run_scenarios(
    scenarios: Vec<ScenarioFileRef>,
    settings: &RunSettings,
    jobs: usize,
    out: &Path,
    shown: &Path,
    bar: &ProgressBar,
) -> Result<Vec<ScenarioRun>, CliError> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<RunDone, CliError>>>> =
        Mutex::new((0..scenarios.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(scenarios.len()) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some((name, _, scenario, path)) = scenarios.get(i) else {
                    break;
                };
                bar.set_message(format!("running {name}"));
                let settings = RunSettings {
                    t_end: scenario.file.t_end_ms,
                    ..settings.clone()
                };
                let mut last = 0.0;
                let done = prepare_out_dir(&out.join(name)).and_then(|dir| {
                    execute(
                        scenario.clone(),
                        path,
                        &settings,
                        &dir,
                        &shown.join(name),
                        |t| {
                            if t - last >= 50.0 {
                                bar.inc((t - last) as u64);
                                last = t;
                            }
                        },
                    )
                });
                results.lock().expect("no panic while holding the lock")[i] = Some(done);
            });
        }
    });
    let mut runs = Vec::new();
    for ((name, what, scenario, _), r) in scenarios
        .into_iter()
        .zip(results.into_inner().expect("threads done"))
    {
        let done = r.expect("every scenario ran").map_err(|e| match e {
            CliError::Run(err) => CliError::Run(err.context(format!("scenario {name}"))),
            other => other,
        })?;
        runs.push(ScenarioRun {
            name,
            what,
            scenario,
            done,
        });
    }

    Ok(runs)
}

/// The phase study, one direction per thread.
fn phase_study(
    base: &Scenario,
    phases: usize,
    config: &RunConfig,
    bar: &ProgressBar,
) -> Result<Vec<PhaseRow>, CliError> {
    let studies: Vec<Result<Vec<PhaseRow>, RunError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = [
            (Direction::Forward, Direction::Backward),
            (Direction::Backward, Direction::Forward),
        ]
        .into_iter()
        .map(|(from, to)| {
            scope.spawn(move || {
                switching::phase_study(
                    base,
                    from,
                    to,
                    switching::PhasePlan {
                        phases,
                        settle_ms: SETTLE_MS,
                        after_ms: AFTER_MS,
                    },
                    config,
                    |row| bar.inc((row.report.t_command_ms + AFTER_MS) as u64),
                )
            })
        })
        .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("phase study thread"))
            .collect()
    });
    let mut rows = Vec::new();
    for s in studies {
        rows.extend(s.context("phase study run failed")?);
    }
    Ok(rows)
}

fn command_time(s: &Scenario) -> f64 {
    s.file
        .commands
        .get(1)
        .map_or(s.file.t_end_ms / 2.0, |c| c.t_ms)
}

/// Draws every figure from the files on disk; returns (name, caption).
/// `sweeps` in the order of [`SweepKind::ALL`], `traces` in that of [`SCENARIOS`].
fn draw_figures(
    out: &Path,
    sweeps: &[Table],
    traces: &[Table],
    runs: &[ScenarioRun],
) -> Result<Vec<(String, String)>, CliError> {
    let [st, sw, up, down] = sweeps else {
        unreachable!("four sweeps")
    };
    let [forward, _, fb, bf] = traces else {
        unreachable!("four scenarios")
    };
    let t_fb = command_time(&runs[2].scenario);
    let t_bf = command_time(&runs[3].scenario);
    let around = |t: f64| (t - SWITCH_HALF_WINDOW_MS, t + SWITCH_HALF_WINDOW_MS);
    let missing = |e: paper::MissingColumn| CliError::Run(e.into());
    let figures: Vec<(Figure, String)> = vec![
        (
            paper::fig5(
                "fig5",
                "Fig. 5  PR sweeps with constant stationary moduli: 28 -> 128 deg (A, B) and back (C, D); dashed: target",
                "alpha",
                &[("stance 28 -> 128 deg".into(), 128.0, st), ("swing 128 -> 28 deg".into(), 28.0, sw)],
            )
            .map_err(missing)?,
            "PR sweeps (Fig. 5)".into(),
        ),
        (
            paper::fig5(
                "fig5_ld",
                "LD sweeps (the paper's Fig. 5 counterpart, not shown there): 30 -> 60 deg (A, B) and back (C, D)",
                "beta",
                &[("levation 30 -> 60 deg".into(), 60.0, up), ("depression 60 -> 30 deg".into(), 30.0, down)],
            )
            .map_err(missing)?,
            "LD sweeps (Fig. 5 counterpart)".into(),
        ),
        (paper::fig6(forward, WALK_WINDOW_MS).map_err(missing)?, "forward walking, PR and LD (Fig. 6)".into()),
        (paper::fig7(forward, (WALK_WINDOW_MS.0, WALK_WINDOW_MS.0 + 1000.0)).map_err(missing)?, "LD forces and moduli (Fig. 7)".into()),
        (paper::fig10(fb, t_fb, around(t_fb)).map_err(missing)?, "switch forward -> backward (Fig. 10B)".into()),
        (paper::fig11(bf, t_bf, around(t_bf)).map_err(missing)?, "switch backward -> forward (Fig. 11)".into()),
    ];
    let mut drawn = Vec::new();
    for (fig, caption) in figures {
        fig.render(out).map_err(|e| CliError::Run(e.into()))?;
        drawn.push((fig.name, caption));
    }
    Ok(drawn)
}

fn target_lines(sweeps: &[SweepResult], runs: &[ScenarioRun]) -> Vec<Line> {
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
            let steps = run.done.stats.steps;
            lines.push(line(
                "performance.wall_time".to_string(),
                "performance".into(),
                format!(
                    "wall time of {} ms of forward walking",
                    run.scenario.file.t_end_ms
                ),
                format!("{PAPER_WALL_S} s (C + CVODE, p. 3270)"),
                format!(
                    "{:.2} s ({steps} steps; shared the machine with another run)",
                    run.done.wall_s
                ),
                Verdict::of(run.done.wall_s <= PAPER_WALL_S),
            ));
        }
    }
    lines
}

/// Largest allowed difference of the CPG voltages between two scenarios
/// [mV]: the CPGs get no input that depends on the direction, so only the
/// solver's error separates them (tolerance 1e-7 gives ~1e-3 mV).
const CPG_SAME_MV: f64 = 0.05;

/// The paper's claim that a direction change leaves the CPGs alone: C1–C4
/// of every other scenario against forward walking, sample by sample.
fn cpg_lines(traces: &[Table], runs: &[ScenarioRun]) -> Vec<Line> {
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
fn phase_lines(rows: &[PhaseRow]) -> Vec<Line> {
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
