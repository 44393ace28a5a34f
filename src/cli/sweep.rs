//! `stickleg sweep`: the four constant-moduli sweeps of Fig. 5 and §5.4.

use std::path::PathBuf;

use crate::session::records::{SweepCriterion, SweepSolver, SweepSummary, SweepsRecord};
use anyhow::Context;

use super::{begin_out, commit_out, load_model, positive, CliError, SolverArgs};
use crate::cvode;
use crate::output;
use crate::sim::sweep::{self, Moduli, SweepKind, SweepResult};

#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Folder for sweep_*.csv and sweeps.json (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Output step \[ms\] (> 0, at most the shortest sweep's T_sw).
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub dt_ms: f64,
    /// Model file; the built-in models/leg.json if not given.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Override the model's mechanics.inertia_scale (1 = Eqs. 11/17 as printed, 0.001 = SI reading).
    #[arg(long, allow_hyphen_values = true)]
    pub inertia_scale: Option<f64>,
    /// Stationary moduli: as printed in the paper, or with the second one
    /// scaled to the ratio of Eqs. 19–21.
    #[arg(long, value_enum, default_value_t = ModuliArg::Printed)]
    pub moduli: ModuliArg,
    #[command(flatten)]
    pub solver: SolverArgs,
}

/// Default (rtol, atol): tight, since the sweeps check a 1 % criterion and
/// serve as a reference for other solvers.
pub use super::solver::REFERENCE_DEFAULTS as SWEEP_DEFAULTS;

pub use crate::sim::sweep::STATIONARY_PERCENT;

/// `--moduli`: which stationary moduli drive the sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModuliArg {
    /// Both moduli as printed in the paper (the default)
    Printed,
    /// The printed first modulus (k_P or k_L) and the second scaled to the ratio of Eqs. 19–21, which makes the target an exact rest point
    Equations,
}

impl From<ModuliArg> for Moduli {
    fn from(a: ModuliArg) -> Self {
        match a {
            ModuliArg::Printed => Moduli::Printed,
            ModuliArg::Equations => Moduli::Equations,
        }
    }
}

pub fn run(args: &SweepArgs) -> Result<(), CliError> {
    let (mut model, label) = load_model(args.model.as_deref())?;
    if let Some(s) = args.inertia_scale {
        // A new model from the file with the new number, checked again as
        // a file is, never an edit behind the check.
        let mut file = model.file.clone();
        file.mechanics.inertia_scale.value = positive("--inertia-scale", s)?;
        model = crate::model::from_file(file, &label)
            .map_err(|e| CliError::input(format!("--inertia-scale {s}: {e}")))?;
    }
    let options = args.solver.options(&SWEEP_DEFAULTS)?;
    let dt = positive("--dt-ms", args.dt_ms)?;
    let shortest = SweepKind::ALL
        .iter()
        .map(|&k| sweep::SweepSpec::from_model(&model, k, args.moduli.into()).t_sw_ms)
        .fold(f64::INFINITY, f64::min);
    if dt > shortest {
        return Err(CliError::input(format!(
            "--dt-ms: must not exceed the shortest sweep ({shortest} ms), got {dt}"
        )));
    }
    let longest = SweepKind::ALL
        .iter()
        .map(|&k| sweep::SweepSpec::from_model(&model, k, args.moduli.into()).t_sw_ms)
        .fold(0.0, f64::max);
    use crate::sim::limits;
    limits::check_run(longest, dt, limits::MAX_T_END_MS, limits::MAX_ROWS)
        .map_err(|e| CliError::input(format!("--dt-ms: {e}")))?;
    let inputs = super::inputs(&[("--model", args.model.as_deref())]);
    let staging = begin_out(&args.out, "sweeps.json", &inputs)?;
    let results = execute(
        &model,
        &label,
        args.moduli.into(),
        dt,
        &options,
        staging.dir(),
    )?;
    commit_out(staging)?;
    print_table(&results);
    println!("rel.err% = |angle(T_sw) - target| / target; vel/peak% = |velocity(T_sw)| / max |velocity|; moduli: {:?}", args.moduli);
    println!(
        "wrote 4 sweep CSV files and sweeps.json to {}",
        args.out.display()
    );
    Ok(())
}

/// Runs the four sweeps and writes their CSV files and sweeps.json to `out`.
pub fn execute(
    model: &crate::model::Model,
    label: &str,
    moduli: Moduli,
    dt: f64,
    options: &cvode::Options,
    out: &std::path::Path,
) -> Result<Vec<SweepResult>, CliError> {
    let mut results = Vec::new();
    for kind in SweepKind::ALL {
        let r = sweep::run(model, kind, moduli, dt, options)
            .with_context(|| format!("sweep {}", kind.name()))?;
        let path = out.join(format!("sweep_{}.csv", kind.name()));
        crate::session::sweeps::write_sweep_csv(&path, &r)
            .with_context(|| format!("writing {}", path.display()))?;
        results.push(r);
    }
    let record = SweepsRecord {
        stickleg_version: env!("CARGO_PKG_VERSION").into(),
        sundials_version: cvode::sundials_version(),
        model: label.into(),
        inertia_scale: model.mechanics.inertia_scale,
        moduli,
        solver: SweepSolver {
            method: format!("{:?}", options.method),
            rtol: options.rtol,
            atol: options.atol.clone(),
            output_step_ms: dt,
        },
        kisao: crate::solver_record::Kisao::of(options),
        criterion: SweepCriterion {
            relative_error_percent_below: STATIONARY_PERCENT,
        },
        sweeps: results
            .iter()
            .map(|r| SweepSummary::of(r, STATIONARY_PERCENT))
            .collect(),
    };
    let record = serde_json::to_value(&record).context("serialising sweeps.json")?;
    output::set::write_record(out, "sweeps.json", record).context("writing sweeps.json")?;
    Ok(results)
}

fn print_table(results: &[SweepResult]) {
    println!(
        "{:<10} {:>8} {:>8} {:>11} {:>9} {:>11} {:>9} {:>12} {:>15} {:>15}  within 1%",
        "sweep",
        "T_sw ms",
        "target°",
        "angle@Tsw°",
        "rel.err%",
        "vel@Tsw°/s",
        "vel/peak%",
        "acc@Tsw°/s²",
        "ratio printed",
        "ratio Eq.19-21"
    );
    for r in results {
        let ratio_name = if r.spec.kind.is_pr() {
            "kR/kP"
        } else {
            "kD/kL"
        };
        println!(
            "{:<10} {:>8} {:>8.3} {:>11.4} {:>9.4} {:>11.4} {:>9.4} {:>12.3} {:>15} {:>15.5}  {}",
            r.spec.kind.name(),
            r.spec.t_sw_ms,
            r.spec.target_deg,
            r.angle_at_t_sw_deg,
            r.relative_error_percent,
            r.velocity_at_t_sw_deg_per_s,
            r.velocity_residual_percent,
            r.acceleration_at_t_sw_deg_per_s2,
            format!("{ratio_name} {:.5}", r.ratio_printed),
            r.ratio_stationary,
            if r.relative_error_percent < STATIONARY_PERCENT {
                "yes"
            } else {
                "NO"
            },
        );
    }
}
