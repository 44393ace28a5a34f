//! `stickleg replicate`: the paper reproduced in one command. Runs the
//! Fig. 5 sweeps and the four walking scenarios, draws Figs. 5, 6, 7, 10
//! and 11 from the files the runs wrote, and writes REPORT.md with every
//! target checked.

use std::path::{Path, PathBuf};

use crate::output::figures::Chart as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::phases::{AFTER_MS, SETTLE_MS};
use super::run::{execute, RunDone};
use super::sweep::{STATIONARY_PERCENT, SWEEP_DEFAULTS};
use super::RUN_DEFAULTS;
use super::{begin_out, commit_out, prepare_out_dir, print_stdout, CliError, SolverArgs};
use crate::cvode;
use crate::model::Direction;
use crate::model::{self, Scenario};
use crate::output::{self, figures::Figure, paper, table::Table};
use crate::session::run::RunRequest;
use crate::sim::config::{Integration, RunConfig};
use crate::sim::outcome::RunError;
use crate::sim::sweep::{Moduli, SweepKind, SweepResult};
use crate::sim::switching::{self, PhaseRow};
use crate::sim::target::{target, Target, Verdict};

mod lines;
use lines::{add_readings_to_findings, cpg_lines, phase_lines, target_lines};

mod report;
mod runs;
use runs::{command_time, load_scenarios, phase_study, progress_bar, run_scenarios};

#[derive(Debug, clap::Args)]
pub struct ReplicateArgs {
    /// Folder for the figures, REPORT.md and the data of every run.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Folder holding leg.json and the scenario files.
    /// Default: ./models if there is one, else the models folder shipped
    /// beside the program (an unpacked archive's, an installed wheel's).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Scenarios run at the same time (each on one core).
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Command phases per direction in the phase study (0: skip it).
    #[arg(long, default_value_t = 8)]
    pub phases: usize,
    /// No progress bar (it is also hidden when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// Also move every calibrated or guessed parameter by ±10 % (as
    /// `stickleg sensitivity`, into sensitivity/) and add the result to
    /// REPORT.md (some 10 minutes more on two cores).
    #[arg(long)]
    pub sensitivity: bool,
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

/// Output step of the scenario traces \[ms\].
const TRACE_DT_MS: f64 = 0.5;
/// Output step of the sweeps \[ms\].
const SWEEP_DT_MS: f64 = 0.5;
/// Window of Figs. 6 and 7 \[ms\]: three steps after the first 4 s.
const WALK_WINDOW_MS: (f64, f64) = (4000.0, 5500.0);
/// Half-width of the windows of Figs. 10 and 11 around the command \[ms\].
const SWITCH_HALF_WINDOW_MS: f64 = 1000.0;
/// The paper's cost of a 14 s simulation (C and CVODE, p. 3270) \[s\].
const PAPER_WALL_S: f64 = 10.7;

/// A line of the replication table: a [`Target`] whose `paper` names the
/// figure or scenario it belongs to.
type Line = Target;

struct ScenarioRun {
    name: &'static str,
    what: &'static str,
    scenario: Scenario,
    done: RunDone,
}

/// Where a replication writes and how it integrates.
struct Job {
    /// The staging folder, and the name messages give it.
    out: PathBuf,
    shown: PathBuf,
    integration: Integration,
    sweep_options: cvode::Options,
    bar: ProgressBar,
}

pub fn run(args: &ReplicateArgs) -> Result<(), CliError> {
    let started = Instant::now();
    if args.jobs == 0 {
        return Err(CliError::input("--jobs: must be >= 1, got 0"));
    }
    let integration = args.solver.integration(&RUN_DEFAULTS)?;
    let sweep_options = args.solver.options(&SWEEP_DEFAULTS)?;
    let models = super::models_folder(args.models.as_deref());
    let scenarios = load_scenarios(&models)?;
    let staging = begin_out(&args.out, "replicate.json", &[])?;
    // The phase study's runs: a reference run and one per phase, each
    // direction (their length is known only roughly before they start).
    let phase_ms = 2.0 * (SETTLE_MS + 600.0 + args.phases as f64 * (SETTLE_MS + 250.0 + AFTER_MS));
    let total_ms: f64 = scenarios.iter().map(|s| s.2.file.t_end_ms).sum::<f64>()
        + if args.phases > 0 { phase_ms } else { 0.0 };
    let job = Job {
        out: staging.dir().to_path_buf(),
        shown: args.out.clone(),
        integration,
        sweep_options,
        bar: progress_bar(args.quiet, total_ms),
    };

    // Fig. 5 and its LD counterpart.
    let leg_model = scenarios[0].2.model.clone();
    let sweeps = sweeps(&job, &scenarios[0].2)?;
    // The scenarios, `--jobs` at a time; each reports its simulated time.
    // Each scenario at its own length, through run's preflight.
    let settings = RunRequest::new(None, TRACE_DT_MS, job.integration.clone());
    let runs = run_scenarios(
        scenarios, &settings, args.jobs, &job.out, &job.shown, &job.bar,
    )?;
    let phase_rows = phases(&job, &runs[0].scenario, args.phases)?;
    job.bar.set_position(total_ms as u64);

    job.bar.set_message("figures");
    let (traces, figures) = figures(&job, &runs)?;
    job.bar.set_message("views");
    let views = report::write_views(&job, &runs)?;
    job.bar.finish_and_clear();

    let mut lines = target_lines(&sweeps, &runs);
    add_readings_to_findings(&mut lines, &sweeps, &leg_model, &job.sweep_options)?;
    lines.extend(cpg_lines(&traces, &runs));
    lines.extend(phase_lines(&phase_rows));
    let sensitivity = args
        .sensitivity
        .then(|| sensitivity(&job, args))
        .transpose()?;
    let pages = report::Pages {
        figures: &figures,
        views: &views,
        sensitivity,
    };
    report::write_report(&job, &lines, &sweeps, &runs, &pages, started)?;
    write_record(&job, args.phases, &runs, &lines, started)?;
    commit_out(staging)?;
    let text = summary(
        &lines,
        &figures,
        &job.shown,
        started.elapsed().as_secs_f64(),
    );
    print_stdout(&text)?;
    let fail = crate::session::report::Tally::of(&lines).fail;
    if fail > 0 {
        return Err(CliError::Mismatch(format!(
            "{fail} target{} fail (REPORT.md lists them)",
            if fail == 1 { "" } else { "s" }
        )));
    }
    Ok(())
}

/// replicate.json, after checking that each scenario folder holds one
/// run's set (each run.json lists its siblings' sha256).
fn write_record(
    job: &Job,
    phases: usize,
    runs: &[ScenarioRun],
    lines: &[Target],
    started: Instant,
) -> Result<(), CliError> {
    // Before the whole is swapped in.
    for r in runs {
        output::set::verify(&job.out.join(r.name), "run.json")
            .map_err(|e| CliError::Run(anyhow::anyhow!("checking scenario {}: {e}", r.name)))?;
    }
    output::set::write_record(
        &job.out,
        "replicate.json",
        serde_json::to_value(crate::session::records::ReplicateRecord {
            stickleg_version: env!("CARGO_PKG_VERSION").into(),
            command: "replicate".into(),
            scenarios: runs.iter().map(|r| r.name.to_string()).collect(),
            phases,
            wall_time_s: started.elapsed().as_secs_f64(),
            targets: lines.to_vec(),
        })
        .context("serialising replicate.json")?,
    )
    .with_context(|| format!("writing {}", job.shown.join("replicate.json").display()))?;
    Ok(())
}

/// The stationary sweeps (Fig. 5 and its LD counterpart) of the model of
/// `first`, into sweeps/.
fn sweeps(job: &Job, first: &Scenario) -> Result<Vec<SweepResult>, CliError> {
    job.bar.set_message("sweeps");
    let sweep_dir = prepare_out_dir(&job.out.join("sweeps"))?;
    let label = first
        .model_path
        .as_ref()
        .map_or("built-in".into(), |p| p.display().to_string());
    super::sweep::execute(
        &first.model,
        &label,
        Moduli::Printed,
        SWEEP_DT_MS,
        &job.sweep_options,
        &sweep_dir,
    )
}

/// The phase study (one direction per thread) into phases/, if asked for.
fn phases(job: &Job, forward: &Scenario, n: usize) -> Result<Vec<PhaseRow>, CliError> {
    if n == 0 {
        return Ok(Vec::new());
    }
    job.bar.set_message("phase study");
    let config = RunConfig {
        dt: TRACE_DT_MS,
        ..RunConfig::new(0.0, job.integration.clone())
    };
    let rows = phase_study(forward, n, &config, &job.bar)?;
    let dir = prepare_out_dir(&job.out.join("phases"))?;
    super::phases::write_files(&dir, &rows, SETTLE_MS, AFTER_MS)?;
    Ok(rows)
}

/// The scenarios' traces read back, and (figure, caption) of each figure.
type Drawn = (Vec<Table>, Vec<(String, String)>);

/// Reads the traces and sweeps back and draws the figures: (the scenarios'
/// traces, (figure, caption) of each figure).
fn figures(job: &Job, runs: &[ScenarioRun]) -> Result<Drawn, CliError> {
    let read = |p: PathBuf| {
        Table::read(&p)
            .map_err(|e| CliError::Run(anyhow::anyhow!("reading back {}: {e}", p.display())))
    };
    let traces: Vec<Table> = runs
        .iter()
        .map(|r| read(job.out.join(r.name).join("trace.csv")))
        .collect::<Result<_, _>>()?;
    let sweep_tables: Vec<Table> = SweepKind::ALL
        .iter()
        .map(|k| {
            read(
                job.out
                    .join("sweeps")
                    .join(format!("sweep_{}.csv", k.name())),
            )
        })
        .collect::<Result<_, _>>()?;
    let figures = draw_figures(&job.out, &sweep_tables, &traces, runs)?;
    Ok((traces, figures))
}

/// `stickleg sensitivity` into sensitivity/, and its summary for REPORT.md
/// (its headings one level down).
fn sensitivity(job: &Job, args: &ReplicateArgs) -> Result<String, CliError> {
    job.bar.set_message("sensitivity");
    let out = job.out.join("sensitivity");
    super::sensitivity::run(&super::sensitivity::SensitivityArgs {
        out: out.clone(),
        percent: 10.0,
        models: args.models.clone(),
        t_end_ms: 8800.0,
        only: None,
        jobs: args.jobs,
        quiet: true,
        solver: args.solver.clone(),
    })?;
    let md = std::fs::read_to_string(out.join("SENSITIVITY.md"))
        .map_err(|e| CliError::Run(anyhow::anyhow!("reading SENSITIVITY.md: {e}")))?;
    let body: Vec<String> = md
        .lines()
        .skip(1)
        .map(|l| {
            if l.starts_with("## ") {
                format!("#{l}")
            } else {
                l.to_string()
            }
        })
        .collect();
    Ok(format!(
        "{}\nThe whole table is `sensitivity/sensitivity.csv`; the figure `sensitivity/sensitivity_tornado.png`.\n",
        body.join("\n")
    ))
}

/// What the command prints at the end: the tally, the failures and
/// findings, and where the files are.
fn summary(lines: &[Line], figures: &[(String, String)], shown: &Path, wall_s: f64) -> String {
    let mut text = format!(
        "replicated in {:.1} s: {}\n",
        wall_s,
        crate::session::report::Tally::of(lines).sentence()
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
        "report: {}\nfigures: {}\nviews: {}/views/<scenario>.html (open in a browser)\ndata: {}/sweeps and {}/<scenario>/ (trace.csv, spikes.csv, run.json)\n",
        shown.join("REPORT.md").display(),
        figures.iter().map(|(f, _)| format!("{f}.png")).collect::<Vec<_>>().join(", "),
        shown.display(),
        shown.display(),
        shown.display()
    ));
    text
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
