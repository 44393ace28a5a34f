//! `stickleg convergence`: the same run at rtol = atol from 1e-4 to 1e-9,
//! each compared with a reference solve at 1e-10.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;

use super::run::DEFAULT_T_END_MS;
use super::{positive, prepare_out_dir, print_stdout, CliError};
use crate::cvode::{AbsTol, Options};
use crate::model;
use crate::output::atomic::AtomicFile;
use crate::sim::closed_loop::{OnsetDetection, RunConfig};
use crate::sim::metrics;
use crate::sim::switching::{record_run, Recorded};

#[derive(Debug, clap::Args)]
pub struct ConvergenceArgs {
    /// Scenario to run (default: models/forward.json).
    #[arg(default_value = "models/forward.json")]
    pub input: PathBuf,
    /// Folder for convergence.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// Length of each run [ms].
    #[arg(long, default_value_t = 3000.0, allow_hyphen_values = true)]
    pub t_end_ms: f64,
}

const TOLERANCES: [f64; 6] = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
const REFERENCE: f64 = 1e-10;
const METRICS: [&str; 6] = ["step_period_ms", "levator_burst_fraction", "retractor_burst_fraction", "retraction_fraction", "alpha_max_deg", "depressor_lead_ms"];

fn solve(scenario: &model::Scenario, t_end: f64, tol: f64) -> Result<(Recorded, f64), CliError> {
    let options = Options { rtol: tol, atol: AbsTol::Scalar(tol), max_steps: 1_000_000, ..Options::default() };
    let config = RunConfig { t_end, dt: 0.5, onsets: OnsetDetection::Roots, options, keep_events: true, profile: false };
    let started = std::time::Instant::now();
    let rec = record_run(scenario, &config).with_context(|| format!("run at rtol {tol:e}"))?;
    Ok((rec, started.elapsed().as_secs_f64()))
}

/// Spike-time differences to the reference, MN by MN in order: (count
/// difference, largest and mean |Δt| over the spikes both have) [ms].
fn spike_deviation(a: &Recorded, reference: &Recorded) -> (i64, f64, f64) {
    let (mut count_diff, mut worst, mut sum, mut n) = (0i64, 0.0f64, 0.0, 0usize);
    for i in 0..4 {
        let (x, r) = (&a.record.spikes[i], &reference.record.spikes[i]);
        count_diff += x.len() as i64 - r.len() as i64;
        for (s, t) in x.iter().zip(r) {
            worst = worst.max((s - t).abs());
            sum += (s - t).abs();
            n += 1;
        }
    }
    (count_diff, worst, sum / n.max(1) as f64)
}

pub fn run(args: &ConvergenceArgs) -> Result<(), CliError> {
    let t_end = positive("--t-end-ms", args.t_end_ms)?;
    let mut scenario = model::load_run_input(&args.input, DEFAULT_T_END_MS).map_err(|e| CliError::input(e.to_string()))?;
    scenario.file.t_end_ms = t_end;
    let out = prepare_out_dir(&args.out)?;
    let (reference, ref_wall) = solve(&scenario, t_end, REFERENCE)?;
    let ref_m = metrics::compute(&reference.record, 0.5);
    let mut csv = AtomicFile::create(&out.join("convergence.csv")).context("creating convergence.csv")?;
    writeln!(csv, "rtol,wall_s,steps,spike_count_diff,spike_dt_max_ms,spike_dt_mean_ms,{}", METRICS.join(",")).context("writing")?;
    let mut text = format!(
        "{} for {t_end} ms; reference rtol = atol = {REFERENCE:e} ({} steps, {ref_wall:.2} s)\n\
         rtol    wall s    steps    spikes±  max|Δt| ms  mean|Δt| ms  {}\n",
        scenario.file.name,
        reference.outcome.stats.steps,
        METRICS.iter().map(|m| format!("Δ{m}")).collect::<Vec<_>>().join("  ")
    );
    for tol in TOLERANCES.iter().copied().chain([REFERENCE]) {
        let (rec, wall) = if tol == REFERENCE { (reference.clone_light(), ref_wall) } else { solve(&scenario, t_end, tol)? };
        let m = metrics::compute(&rec.record, 0.5);
        let (cd, worst, mean) = spike_deviation(&rec, &reference);
        let values: Vec<f64> = METRICS.iter().map(|k| m.get(k).map_or(f64::NAN, |s| s.mean)).collect();
        let deltas: Vec<String> = METRICS.iter().zip(&values).map(|(k, v)| format!("{:+.2e}", v - ref_m.get(k).map_or(f64::NAN, |s| s.mean))).collect();
        writeln!(csv, "{tol:e},{wall},{},{cd},{worst},{mean},{}", rec.outcome.stats.steps, values.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",")).context("writing")?;
        text.push_str(&format!("{tol:<7.0e} {wall:>7.2} {:>8} {cd:>8} {worst:>11.2e} {mean:>12.2e}  {}\n", rec.outcome.stats.steps, deltas.join("  ")));
    }
    csv.commit().context("writing convergence.csv")?;
    text.push_str(&format!("wrote {}\n", out.join("convergence.csv").display()));
    print_stdout(&text)
}
