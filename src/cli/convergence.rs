//! `stickleg convergence`: the study of [`crate::session::convergence`],
//! printed and written as convergence.csv and convergence.json.

use std::path::PathBuf;

use anyhow::Context;

use super::run::DEFAULT_T_END_MS;
use super::{begin_out, commit_out, positive, print_stdout, CliError, SolverArgs, RUN_DEFAULTS};
use crate::session::convergence::{self as study, Row, Setup, StudyError, METRICS};
use crate::session::records::{ConvergenceRecord, ConvergenceReference};

#[derive(Debug, clap::Args)]
pub struct ConvergenceArgs {
    /// Scenario to run (default: models/forward.json).
    #[arg(default_value = "models/forward.json")]
    pub input: PathBuf,
    /// Folder for convergence.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// Length of each run \[ms\].
    #[arg(long, default_value_t = 3000.0, allow_hyphen_values = true)]
    pub t_end_ms: f64,
    /// Without solver flags every setup is covered (BDF + Newton + dense,
    /// BDF + Newton + KLU, Adams + fixed point with scalar and per-kind
    /// atol, partitioned on CVODE alone, and partitioned, the run default);
    /// with them,
    /// only the setup they give. --rtol and the --atol flags are ignored: the
    /// tolerance is what this command varies.
    #[command(flatten)]
    pub solver: SolverArgs,
}

fn setups(args: &SolverArgs) -> Result<Vec<Setup>, CliError> {
    let given = args.solver.is_some()
        || args.method.is_some()
        || args.nonlinear.is_some()
        || args.linear_solver.is_some()
        || args.jacobian.is_some();
    if !given {
        return Ok(study::default_setups());
    }
    let options = args.options(&RUN_DEFAULTS)?;
    Ok(vec![Setup::of(&args.integration(&RUN_DEFAULTS)?, options)])
}

/// A row as the table prints it: rtol, wall time, steps, onsets, angles and
/// the metrics' differences to the reference.
fn line(r: &Row) -> String {
    let deltas: Vec<String> = r
        .metric_deltas
        .iter()
        .map(|d| format!("{d:+.2e}"))
        .collect();
    format!(
        "{:<7.0e} {:>7.2} {:>8} {:>8} {:>11.2e} {:>12.2e} {:>11.2e}  {}\n",
        r.rtol,
        r.wall_s,
        r.steps,
        r.spike_count_diff,
        r.spike_dt_max_ms,
        r.spike_dt_mean_ms,
        r.angle_dev_max_deg,
        deltas.join("  ")
    )
}

pub fn run(args: &ConvergenceArgs) -> Result<(), CliError> {
    let t_end = positive("--t-end-ms", args.t_end_ms)?;
    study::check_length(t_end).map_err(|e| CliError::input(format!("--t-end-ms: {e}")))?;
    let scenario = super::load_run_input(&args.input, DEFAULT_T_END_MS)?;
    super::check_closed_loop(&scenario, &args.input)?;
    let setups = setups(&args.solver)?;
    let inputs = [("the scenario", args.input.as_path())];
    let staging = begin_out(&args.out, "convergence.json", &inputs)?;
    let out = staging.dir().to_path_buf();
    let header = format!(
        "rtol    wall s    steps    spikes±  max|Δt| ms  mean|Δt| ms  max|Δθ| deg  {}\n",
        METRICS
            .iter()
            .map(|m| format!("Δ{}", m.name()))
            .collect::<Vec<_>>()
            .join("  ")
    );
    let mut table = String::new();
    let mut last = String::new();
    let result = study::run(&scenario, t_end, &setups, |r| {
        if r.setup != last {
            table.push_str(&format!("\n{}\n{header}", r.setup));
            last = r.setup.clone();
        }
        table.push_str(&line(r));
    })
    .map_err(|e| match e {
        StudyError::Length(e) => CliError::input(format!("--t-end-ms: {e}")),
        e => CliError::Run(anyhow::Error::new(e)),
    })?;
    let text = format!(
        "{} for {t_end} ms, comparing {} motoneurons' onsets and {} joint angles; reference: BDF + Newton + dense, rtol = atol = {:e} ({} steps, {:.2} s)\n\
         per-kind tolerances scale with rtol; wall times include metrics, on a shared machine\n{table}",
        scenario.file.name,
        result.motoneurons,
        result.joints,
        study::REFERENCE,
        result.reference_steps,
        result.reference_wall_s,
    );
    study::write_csv(&out.join("convergence.csv"), &result).context("writing convergence.csv")?;
    crate::output::set::write_record(
        &out,
        "convergence.json",
        serde_json::to_value(ConvergenceRecord {
            stickleg_version: env!("CARGO_PKG_VERSION").into(),
            command: "convergence".into(),
            scenario: args.input.display().to_string(),
            t_end_ms: t_end,
            reference: ConvergenceReference {
                setup: "BDF, Newton iteration, dense".into(),
                rtol: study::REFERENCE,
                atol: study::REFERENCE,
            },
            tolerances: study::TOLERANCES.to_vec(),
            setups: setups.iter().map(|s| s.name.clone()).collect(),
        })
        .context("serialising convergence.json")?,
    )
    .context("writing convergence.json")?;
    commit_out(staging)?;
    print_stdout(&format!(
        "{text}wrote convergence.csv and convergence.json to {}\n",
        args.out.display()
    ))
}
