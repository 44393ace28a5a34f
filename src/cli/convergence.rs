//! `stickleg convergence`: the same run at tolerances from 1e-4 to 1e-9,
//! for each solver setup, each compared with one reference solve
//! (BDF + Newton + dense at rtol = atol = 1e-10).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;

use super::run::DEFAULT_T_END_MS;
use super::solver::{KindTolerances, LEGACY_RUN};
use super::{begin_out, commit_out, positive, print_stdout, CliError, SolverArgs, RUN_DEFAULTS};
use crate::cvode::{AbsTol, Method, Nonlinear, Options};
use crate::model;
use crate::output::atomic::AtomicFile;
use crate::session::records::{ConvergenceRecord, ConvergenceReference};
use crate::sim::config::RunConfig;
use crate::sim::config::{Integration, PartitionOptions};
use crate::sim::metrics::{self, Metric};
use crate::sim::setups::followers_on_erk;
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
    /// Without solver flags every setup is covered (BDF + Newton + dense,
    /// BDF + Newton + KLU, Adams + fixed point with scalar and per-kind
    /// atol, partitioned on CVODE alone, and partitioned, the run default);
    /// with them,
    /// only the setup they give. --rtol and the --atol flags are ignored: the
    /// tolerance is what this command varies.
    #[command(flatten)]
    pub solver: SolverArgs,
}

/// A setup at tolerance `tol`: rtol = tol, and atol = tol, or for per-kind
/// tolerances each kind's default scaled by tol / (its default rtol).
fn at_tolerance(base: &Options, per_kind: Option<KindTolerances>, tol: f64) -> Options {
    let atol = match per_kind {
        Some(k) => {
            let f = tol / base.rtol;
            KindTolerances {
                mv: k.mv * f,
                gate: k.gate * f,
                rad: k.rad * f,
                rad_s: k.rad_s * f,
            }
            .by_unit()
        }
        None => AbsTol::Scalar(tol),
    };
    Options {
        rtol: tol,
        atol,
        max_steps: 1_000_000,
        ..base.clone()
    }
}

/// A setup covered: name, options at their default tolerance, per-kind
/// atol, layout.
type Setup = (String, Options, Option<KindTolerances>, Layout);

/// How a covered setup integrates the leg.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Layout {
    Monolithic,
    /// Partitioned, every instance on CVODE with the setup's options.
    Partitioned,
    /// Partitioned, the motoneurons and joints on ERKStep as the run
    /// default has them.
    PartitionedErk,
}

fn setups(args: &SolverArgs) -> Result<Vec<Setup>, CliError> {
    let given = args.solver.is_some()
        || args.method.is_some()
        || args.nonlinear.is_some()
        || args.linear_solver.is_some()
        || args.jacobian.is_some();
    if given {
        let o = args.options(&RUN_DEFAULTS)?;
        let per_kind = matches!(o.atol, AbsTol::ByUnit(_))
            .then_some(RUN_DEFAULTS.per_kind)
            .flatten();
        let (layout, name) = match args.integration(&RUN_DEFAULTS)? {
            Integration::Monolithic(_) => (Layout::Monolithic, o.describe()),
            Integration::Partitioned(p) if p.motoneurons.cvode().is_none() => (
                Layout::PartitionedErk,
                format!("partitioned, network {}, ERKStep followers", o.describe()),
            ),
            Integration::Partitioned(_) => (
                Layout::Partitioned,
                format!("partitioned, {}", o.describe()),
            ),
        };
        return Ok(vec![(name, o, per_kind, layout)]);
    }
    let legacy = LEGACY_RUN.options();
    let klu = Options {
        nonlinear: Nonlinear::NEWTON_KLU,
        ..legacy.clone()
    };
    let fixed = Options {
        method: Method::Adams,
        nonlinear: Nonlinear::FixedPoint { anderson: 0 },
        ..legacy.clone()
    };
    Ok(vec![
        ("bdf-newton-dense".into(), legacy, None, Layout::Monolithic),
        ("bdf-newton-klu".into(), klu, None, Layout::Monolithic),
        ("adams-fixed-point".into(), fixed, None, Layout::Monolithic),
        (
            "adams-fixed-point-per-kind".into(),
            RUN_DEFAULTS.options(),
            RUN_DEFAULTS.per_kind,
            Layout::Monolithic,
        ),
        (
            "partitioned-cvode".into(),
            RUN_DEFAULTS.options(),
            RUN_DEFAULTS.per_kind,
            Layout::Partitioned,
        ),
        (
            "partitioned (the run default)".into(),
            RUN_DEFAULTS.options(),
            RUN_DEFAULTS.per_kind,
            Layout::PartitionedErk,
        ),
    ])
}

const TOLERANCES: [f64; 6] = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
const REFERENCE: f64 = 1e-10;
const METRICS: [Metric; 6] = [
    Metric::StepPeriodMs,
    Metric::LevatorBurstFraction,
    Metric::RetractorBurstFraction,
    Metric::RetractionFraction,
    Metric::AlphaMaxDeg,
    Metric::DepressorLeadMs,
];

/// One run against the reference: the text line (steps, spike deviations,
/// metric differences) and the CSV fields after setup, rtol and wall time.
fn compare_to_reference(
    rec: &Recorded,
    reference: &Recorded,
    ref_m: &metrics::Metrics,
) -> (String, String) {
    let m = metrics::compute(&rec.record, 0.5);
    let (cd, worst, mean) = spike_deviation(rec, reference);
    let values: Vec<f64> = METRICS.iter().map(|&k| m.mean(k)).collect();
    let deltas: Vec<String> = METRICS
        .iter()
        .zip(&values)
        .map(|(k, v)| format!("{:+.2e}", v - ref_m.mean(*k)))
        .collect();
    let steps = rec.outcome.stats.steps;
    let row = format!(
        "{steps},{cd},{worst},{mean},{}",
        values
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    let line = format!(
        "{steps:>8} {cd:>8} {worst:>11.2e} {mean:>12.2e}  {}",
        deltas.join("  ")
    );
    (line, row)
}

/// convergence.csv with its format line and header.
fn create_csv(out: &std::path::Path) -> Result<AtomicFile, CliError> {
    let mut csv =
        AtomicFile::create(&out.join("convergence.csv")).context("creating convergence.csv")?;
    writeln!(
        csv,
        "# format stickleg-convergence/1\nsetup,rtol,wall_s,steps,spike_count_diff,spike_dt_max_ms,spike_dt_mean_ms,{}",
        METRICS.map(Metric::name).join(",")
    )
    .context("writing")?;
    Ok(csv)
}

fn solve(
    scenario: &model::Scenario,
    t_end: f64,
    options: Options,
    layout: Layout,
) -> Result<(Recorded, f64), CliError> {
    let tol = options.rtol;
    let integration = match layout {
        Layout::Monolithic => Integration::Monolithic(options),
        Layout::Partitioned => Integration::Partitioned(PartitionOptions::from_base(&options)),
        Layout::PartitionedErk => {
            let mut p = PartitionOptions::from_base(&options);
            followers_on_erk(&mut p, &options);
            Integration::Partitioned(p)
        }
    };
    let config = RunConfig::new(t_end, integration);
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
    let mut scenario = super::load_run_input(&args.input, DEFAULT_T_END_MS)?;
    super::check_closed_loop(&scenario, &args.input)?;
    scenario.file.t_end_ms = t_end;
    let setups = setups(&args.solver)?;
    let inputs = [("the scenario", args.input.as_path())];
    let staging = begin_out(&args.out, "convergence.json", &inputs)?;
    let out = staging.dir().to_path_buf();
    let (reference, ref_wall) = solve(
        &scenario,
        t_end,
        at_tolerance(&LEGACY_RUN.options(), None, REFERENCE),
        Layout::Monolithic,
    )?;
    let ref_m = metrics::compute(&reference.record, 0.5);
    let mut csv = create_csv(&out)?;
    let mut text = format!(
        "{} for {t_end} ms; reference: BDF + Newton + dense, rtol = atol = {REFERENCE:e} ({} steps, {ref_wall:.2} s)\n\
         per-kind tolerances scale with rtol; wall times include metrics, on a shared machine\n",
        scenario.file.name,
        reference.outcome.stats.steps,
    );
    let runs = setups.iter().flat_map(|(name, o, k, p)| {
        TOLERANCES
            .iter()
            .map(move |&tol| (name.clone(), Some((at_tolerance(o, *k, tol), *p))))
    });
    for (name, setup) in runs.chain([("reference".to_string(), None)]) {
        let options = setup.as_ref().map(|s| &s.0);
        if name != "reference" && options.is_some_and(|o| o.rtol == TOLERANCES[0]) {
            text.push_str(&format!(
                "\n{name}\nrtol    wall s    steps    spikes±  max|Δt| ms  mean|Δt| ms  {}\n",
                METRICS
                    .iter()
                    .map(|m| format!("Δ{}", m.name()))
                    .collect::<Vec<_>>()
                    .join("  ")
            ));
        }
        let tol = options.map_or(REFERENCE, |o| o.rtol);
        if options.is_none() {
            text.push('\n');
        }
        let (rec, wall) = match setup {
            None => (reference.clone_light(), ref_wall),
            Some((o, p)) => solve(&scenario, t_end, o, p)?,
        };
        let (line, row) = compare_to_reference(&rec, &reference, &ref_m);
        writeln!(csv, "{name},{tol:e},{wall},{row}").context("writing")?;
        text.push_str(&format!("{tol:<7.0e} {wall:>7.2} {line}\n"));
    }
    csv.commit().context("writing convergence.csv")?;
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
                rtol: REFERENCE,
                atol: REFERENCE,
            },
            tolerances: TOLERANCES.to_vec(),
            setups: setups.iter().map(|s| s.0.clone()).collect(),
        })
        .context("serialising convergence.json")?,
    )
    .context("writing convergence.json")?;
    commit_out(staging)?;
    text.push_str(&format!(
        "wrote convergence.csv and convergence.json to {}\n",
        args.out.display()
    ));
    print_stdout(&text)
}
