//! `stickleg phases`: the direction command at several phases of the step
//! cycle, in both directions (the phase study, docs/replication.md).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;

use super::run::DEFAULT_T_END_MS;
use super::RUN_DEFAULTS;
use super::{begin_out, commit_out, positive, print_stdout, CliError, SolverArgs};
use crate::model::{self, Direction};
use crate::output;
use crate::sim::config::RunConfig;
use crate::sim::switching::{self, PhaseRow};

#[derive(Debug, clap::Args)]
pub struct PhasesArgs {
    /// Scenario or model file whose model is used (default: models/forward.json's model, built in).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Folder for phases.csv and phases.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of command phases per direction, evenly spaced over one step cycle.
    #[arg(long, default_value_t = 8)]
    pub phases: usize,
    /// Walking in the first direction before the cycle the commands fall in \[ms\].
    #[arg(long, default_value_t = SETTLE_MS, allow_hyphen_values = true)]
    pub settle_ms: f64,
    /// Simulated time after each command \[ms\].
    #[arg(long, default_value_t = AFTER_MS, allow_hyphen_values = true)]
    pub after_ms: f64,
    #[command(flatten)]
    pub solver: SolverArgs,
}

pub(crate) use crate::sim::switching::{PHASE_AFTER_MS as AFTER_MS, PHASE_SETTLE_MS as SETTLE_MS};

const HEADER: &str = "from,to,phase_requested,phase,t_command_ms,in_stance,transition_ms,transition_periods,protractor_spikes_in_transient,retractor_spikes_in_transient,protractor_spikes_rest_of_phase,retractor_spikes_rest_of_phase,protractor_spikes_before_in_phase,retractor_spikes_before_in_phase,retractor_pause_periods,protractor_pause_periods,in2_min_release,period_before_ms,period_after_ms";

/// The scenario the study switches: `--model`'s, or the built-in model's
/// default, checked for the closed loop.
fn base_scenario(args: &PhasesArgs) -> Result<model::Scenario, CliError> {
    let base = match &args.model {
        Some(p) => super::load_run_input(p, DEFAULT_T_END_MS)?,
        None => model::Scenario::default_for(
            model::builtin(),
            None,
            model::BUILTIN_LEG.to_string(),
            DEFAULT_T_END_MS,
        ),
    };
    (base.model.refuse_body("the phase study")).map_err(|e| CliError::input(e.to_string()))?;
    super::check_closed_loop(
        &base,
        args.model
            .as_deref()
            .unwrap_or(std::path::Path::new("built-in models/leg.json")),
    )?;
    Ok(base)
}

pub fn run(args: &PhasesArgs) -> Result<(), CliError> {
    if args.phases == 0 {
        return Err(CliError::input("--phases: must be at least 1, got 0"));
    }
    let settle = positive("--settle-ms", args.settle_ms)?;
    let after = positive("--after-ms", args.after_ms)?;
    // The longest run of the study: the settling run, a command at most a
    // step period (< 1100 ms) after it, and --after-ms beyond that.
    use crate::sim::limits;
    limits::check_run(
        settle + 1100.0 + after,
        0.5,
        limits::MAX_T_END_MS,
        limits::MAX_ROWS,
    )
    .map_err(|e| CliError::input(format!("--settle-ms, --after-ms: {e}")))?;
    let integration = args.solver.integration(&RUN_DEFAULTS)?;
    let base = base_scenario(args)?;
    let inputs = super::inputs(&[("--model", args.model.as_deref())]);
    let staging = begin_out(&args.out, "phases.json", &inputs)?;
    let out = staging.dir().to_path_buf();
    let config = RunConfig::new(0.0, integration);
    let mut rows: Vec<PhaseRow> = Vec::new();
    print_stdout("from      to        phase  stance  transition        pro/ret spikes in transient  ret pause  IN2 min release\n")?;
    for (from, to) in [
        (Direction::Forward, Direction::Backward),
        (Direction::Backward, Direction::Forward),
    ] {
        let r = switching::phase_study(&base, from, to, switching::PhasePlan { phases: args.phases, settle_ms: settle, after_ms: after }, &config, |row| {
            let x = &row.report;
            let _ = print_stdout(&format!(
                "{:<9} {:<9} {:.3}  {:<6}  {:>6.1} ms ({:.2} T)  {:>3} / {:<3}                    {:.2} T     {:.3}\n",
                format!("{from:?}"),
                format!("{to:?}"),
                x.phase,
                if x.in_stance { "stance" } else { "swing" },
                x.transition_ms,
                x.transition_periods,
                x.protractor_spikes_in_transient,
                x.retractor_spikes_in_transient,
                x.retractor_pause_periods,
                x.in2_min_release
            ));
        })
        .context("phase study run failed")?;
        // Without a complete cycle before the command's, the phase and the
        // periods are undefined: refuse rather than write NaN.
        if let Some(x) = r.iter().map(|row| &row.report).find(|x| {
            !(x.phase.is_finite()
                && x.period_before_ms.is_finite()
                && x.transition_periods.is_finite())
        }) {
            return Err(CliError::input(format!(
                "--settle-ms: {settle} ms of walking {from:?} gave no complete step cycle before the command at {:.1} ms, so its phase and the step periods are undefined; settle longer (default 2000 ms); nothing was written",
                x.t_command_ms
            )));
        }
        rows.extend(r);
    }
    write_files(&out, &rows, settle, after)?;
    commit_out(staging)?;
    let worst = rows
        .iter()
        .map(|r| r.report.transition_periods)
        .fold(0.0, f64::max);
    print_stdout(&format!(
        "longest transition: {worst:.3} step periods; wrote phases.csv and phases.json to {}\n",
        args.out.display()
    ))
}

/// Writes phases.csv and phases.json to `out`.
pub(crate) fn write_files(
    out: &std::path::Path,
    rows: &[PhaseRow],
    settle: f64,
    after: f64,
) -> Result<(), CliError> {
    let mut csv = output::atomic::AtomicFile::create(&out.join("phases.csv"))
        .context("creating phases.csv")?;
    writeln!(csv, "# format stickleg-phases/1\n{HEADER}").context("writing phases.csv")?;
    for row in rows {
        let x = &row.report;
        writeln!(
            csv,
            "{:?},{:?},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            row.from,
            x.to,
            row.phase_requested,
            x.phase,
            x.t_command_ms,
            u8::from(x.in_stance),
            x.transition_ms,
            x.transition_periods,
            x.protractor_spikes_in_transient,
            x.retractor_spikes_in_transient,
            x.protractor_spikes_rest_of_phase,
            x.retractor_spikes_rest_of_phase,
            x.protractor_spikes_before_in_phase,
            x.retractor_spikes_before_in_phase,
            x.retractor_pause_periods,
            x.protractor_pause_periods,
            x.in2_min_release,
            x.period_before_ms,
            x.period_after_ms
        )
        .context("writing phases.csv")?;
    }
    csv.commit().context("writing phases.csv")?;
    output::set::write_record(
        out,
        "phases.json",
        serde_json::to_value(crate::session::records::PhasesRecord {
            settle_ms: settle,
            after_ms: after,
            rows: rows.to_vec(),
        })
        .context("serialising phases.json")?,
    )
    .context("writing phases.json")?;
    Ok(())
}
