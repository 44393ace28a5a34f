//! `stickleg bench`: the cost of a closed-loop run, per simulated second.

use std::path::PathBuf;

use anyhow::Context;

use super::run::DEFAULT_T_END_MS;
use super::solver::{LEGACY_RUN, MONOLITHIC_RUN};
use super::RUN_DEFAULTS;
use super::{print_stdout, CliError, SolverArgs};
use crate::cvode::Options;
use crate::model;
use crate::output::trace::{Sink, TraceWriter};
use crate::sim::closed_loop;
use crate::sim::config::RunConfig;
use crate::sim::config::{Integration, PartitionOptions};
use crate::system::leg::Leg;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Scenario to time (default: models/switch_fb.json, forward then backward).
    #[arg(default_value = "models/switch_fb.json")]
    pub input: PathBuf,
    /// Length of the run [ms] (default: the scenario's, 14 s).
    #[arg(long, allow_hyphen_values = true)]
    pub t_end_ms: Option<f64>,
    /// Repetitions; the table shows the fastest.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Time the solve alone, without writing trace.csv.
    #[arg(long)]
    pub no_output: bool,
    /// CVODE's relative change of γ that triggers a linear-solver setup
    /// (default: CVODE's 0.3).
    #[arg(long, allow_hyphen_values = true)]
    pub delta_gamma_max: Option<f64>,
    /// Time several solver setups side by side in this one invocation: the
    /// setup before the solver choice (BDF + Newton + dense, 1e-7), dense
    /// with the analytic Jacobian, KLU, Adams + fixed point, and the setup
    /// the other flags give (by default the run default).
    #[arg(long)]
    pub compare: bool,
    /// Multiply the joints' inertia (1: as printed; 0.001: the SI reading,
    /// where the mechanics are stiff).
    #[arg(long, allow_hyphen_values = true)]
    pub inertia_scale: Option<f64>,
    #[command(flatten)]
    pub solver: SolverArgs,
}

/// The fastest of `repeat` runs of `scenario` with `options` (with the RHS
/// and root timers on when `profile`).
fn time_setup(
    scenario: &model::Scenario,
    t_end: f64,
    setup: &Setup,
    repeat: usize,
    no_output: bool,
    profile: bool,
) -> anyhow::Result<crate::sim::outcome::Outcome> {
    let config = RunConfig {
        profile,
        ..RunConfig::new(t_end, setup.clone())
    };
    let leg = Leg::new(&scenario.model)?;
    let layout = crate::session::run::layout(&leg);
    let dir = std::env::temp_dir().join(format!("stickleg-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).context("creating a scratch folder")?;
    let mut best: Option<crate::sim::outcome::Outcome> = None;
    for _ in 0..repeat {
        let mut trace = if no_output {
            None
        } else {
            Some(
                TraceWriter::create(&dir.join("trace.csv"), &dir.join("trace.csv"), &layout)
                    .context("scratch trace")?,
            )
        };
        let outcome = closed_loop::run(scenario, &config, |s| {
            trace
                .as_mut()
                .map_or(Ok(()), |w| w.step(&crate::session::run::row(s)))
        });
        let outcome = match outcome {
            Ok(o) => o,
            Err(e) => {
                let _ = std::fs::remove_dir_all(&dir);
                return Err(anyhow::Error::new(e).context("benchmark run failed"));
            }
        };
        if let Some(w) = trace {
            w.commit().context("scratch trace")?;
        }
        if best
            .as_ref()
            .is_none_or(|b| outcome.timing.total_s < b.timing.total_s)
        {
            best = Some(outcome);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(best.expect("at least one repetition"))
}

/// A solver setup.
type Setup = Integration;

/// The setups `--compare` times, by name, before the one the flags give.
fn compared_setups() -> Vec<(&'static str, Setup)> {
    use crate::cvode::{JacobianSource, Linear, Method, Nonlinear};
    let legacy = LEGACY_RUN.options();
    let mono = Integration::Monolithic;
    let monolithic_default = MONOLITHIC_RUN.options();
    vec![
        (
            "BDF + Newton + dense, FD Jacobian (before)",
            mono(legacy.clone()),
        ),
        (
            "BDF + Newton + dense, analytic Jacobian",
            mono(Options {
                nonlinear: Nonlinear::Newton(Linear::Dense {
                    jacobian: JacobianSource::Analytic,
                }),
                ..legacy.clone()
            }),
        ),
        (
            "BDF + Newton + KLU",
            mono(Options {
                nonlinear: Nonlinear::NEWTON_KLU,
                ..legacy.clone()
            }),
        ),
        (
            "Adams + Newton + KLU",
            mono(Options {
                method: Method::Adams,
                nonlinear: Nonlinear::NEWTON_KLU,
                ..legacy.clone()
            }),
        ),
        (
            "Adams + fixed point",
            mono(Options {
                method: Method::Adams,
                nonlinear: Nonlinear::FixedPoint { anderson: 0 },
                ..legacy
            }),
        ),
        (
            "Adams + fixed point, per-kind atol",
            mono(monolithic_default.clone()),
        ),
        (
            "partitioned, CVODE Adams + fixed point per instance (the default before ERKStep)",
            Integration::Partitioned(PartitionOptions::from_base(&monolithic_default)),
        ),
    ]
}

fn compare(
    args: &BenchArgs,
    scenario: &model::Scenario,
    t_end: f64,
    setup: &Setup,
) -> Result<(), CliError> {
    let mut setups = compared_setups();
    setups.push((
        if args.solver.is_default() {
            "the run default"
        } else {
            "these flags"
        },
        setup.clone(),
    ));
    let mut text = format!(
        "{} for {t_end} ms ({}), inertia x {}, fastest of {} per setup\n\n\
         | setup | rtol / atol | wall [s] | steps (per instance) | RHS evals | Jacobian evals | ReInits | speed-up |\n|---|---|---|---|---|---|---|---|\n",
        scenario.file.name,
        if args.no_output { "no output" } else { "writing trace.csv" },
        scenario.model.mechanics.inertia_scale,
        args.repeat,
    );
    let mut baseline = None;
    for (name, setup) in &setups {
        let (rtol, atol) = setup.common_tolerances();
        eprintln!("timing {name} ...");
        match time_setup(scenario, t_end, setup, args.repeat, args.no_output, false) {
            Ok(o) => {
                let wall = o.timing.total_s;
                let base = *baseline.get_or_insert(wall);
                let st = &o.stats;
                text.push_str(&format!(
                    "| {name} | {:e} / {} | {wall:.3} | {} | {} | {} | {} | {:.2}x |\n",
                    rtol,
                    super::atol_value(atol),
                    steps_per_instance(&o),
                    st.rhs_evals + st.rhs_evals_jacobian,
                    st.jac_evals,
                    st.reinits,
                    base / wall
                ));
            }
            Err(e) => text.push_str(&format!(
                "| {name} | {:e} / {} | failed: {} | | | | | |\n",
                rtol,
                super::atol_value(atol),
                e.root_cause()
            )),
        }
    }
    text.push_str("\nspeed-up: against the first row, in this same invocation; partitioned rows: the network at 1/100 of the tolerances shown\n");
    print_stdout(&text)
}

/// "N" for one instance; "N (network a, MN_pro b, …)" for several.
fn steps_per_instance(o: &crate::sim::outcome::Outcome) -> String {
    if o.instances.len() <= 1 {
        return o.stats.steps.to_string();
    }
    let each: Vec<String> = o
        .instances
        .iter()
        .map(|i| format!("{} {}", i.name, i.stats.steps))
        .collect();
    format!("{} ({})", o.stats.steps, each.join(", "))
}

/// The scenario (with --inertia-scale, as a new model checked again) and
/// the run's length, each checked before any work.
fn load(args: &BenchArgs) -> Result<(crate::model::Scenario, f64), CliError> {
    let mut scenario = super::load_run_input(&args.input, DEFAULT_T_END_MS)?;
    if let Some(s) = args.inertia_scale {
        // A new model, checked again, never an edit behind the check.
        use crate::sim::studies::batch::{overridden, OverrideError};
        let s = super::positive("--inertia-scale", s)?;
        let label = format!("{} (--inertia-scale {s})", args.input.display());
        let with = [("mechanics.inertia_scale".to_string(), s)];
        scenario = overridden(&scenario, &with, &label).map_err(|e| match e {
            OverrideError::Path { rule, .. } => CliError::input(format!("--inertia-scale: {rule}")),
            OverrideError::Model { error, .. } => {
                CliError::input(format!("--inertia-scale {s}: {error}"))
            }
        })?;
    }
    super::check_closed_loop(&scenario, &args.input)?;
    let t_end = match args.t_end_ms {
        Some(t) => super::positive("--t-end-ms", t)?,
        None => scenario.file.t_end_ms,
    };
    crate::sim::limits::check_run(
        t_end,
        0.5,
        crate::sim::limits::MAX_T_END_MS,
        crate::sim::limits::MAX_ROWS,
    )
    .map_err(|e| CliError::input(format!("--t-end-ms: {e}")))?;
    Ok((scenario, t_end))
}

pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    let (scenario, t_end) = load(args)?;
    if args.repeat == 0 {
        return Err(CliError::input("--repeat: must be at least 1, got 0"));
    }
    let mut setup = args.solver.integration(&RUN_DEFAULTS)?;
    if let Some(d) = args.delta_gamma_max {
        let d = Some(super::positive("--delta-gamma-max", d)?);
        match &mut setup {
            Integration::Monolithic(o) => o.delta_gamma_max_lsetup = d,
            Integration::Partitioned(p) => {
                // An explicit Runge–Kutta follower has no linear solver.
                p.network.delta_gamma_max_lsetup = d;
                for o in [p.motoneurons.cvode_mut(), p.joints.cvode_mut()]
                    .into_iter()
                    .flatten()
                {
                    o.delta_gamma_max_lsetup = d;
                }
            }
        }
    }
    Leg::new(&scenario.model).map_err(|e| CliError::input(e.to_string()))?;
    if args.compare {
        return compare(args, &scenario, t_end, &setup);
    }
    let o = time_setup(&scenario, t_end, &setup, args.repeat, args.no_output, true)?;
    let (st, tm) = (&o.stats, &o.timing);
    let per_s = |x: i64| x as f64 / (t_end / 1000.0);
    let share = |x: f64| 100.0 * x / tm.total_s;
    print_stdout(&format!(
        "{} for {t_end} ms ({}), fastest of {}\n\
         solver               {}\n\
         wall time            {:>10.3} s   ({:.3} s per simulated second; the paper: 10.7 s for 14 s)\n\
         steps                {:>10} ({:.0} per simulated second){}\n\
         RHS evaluations      {:>10} ({:.0} /s), of which {} for finite-difference Jacobians\n\
         Jacobian evaluations {:>10} ({:.0} /s)\n\
         root evaluations     {:>10} ({:.0} /s)\n\
         ReInits              {:>10} ({:.0} /s)\n\
         time in RHS          {:>9.1} %\n\
         time in roots        {:>9.1} %\n\
         events and output    {:>9.1} %\n\
         CVODE itself         {:>9.1} %\n",
        scenario.file.name,
        if args.no_output { "no output" } else { "writing trace.csv" },
        args.repeat,
        match &setup {
            Integration::Monolithic(options) => format!("monolithic, {}", options.describe()),
            Integration::Partitioned(p) => format!(
                "partitioned; network: {}, rtol {:e}; motoneurons: {}; joints: {}",
                p.network.describe(),
                p.network.rtol,
                p.motoneurons.describe(),
                p.joints.describe()
            ),
        },
        tm.total_s,
        tm.total_s / (t_end / 1000.0),
        st.steps,
        per_s(st.steps),
        if o.instances.len() > 1 { format!("; per instance: {}", steps_per_instance(&o)) } else { String::new() },
        st.rhs_evals + st.rhs_evals_jacobian,
        per_s(st.rhs_evals + st.rhs_evals_jacobian),
        st.rhs_evals_jacobian,
        st.jac_evals,
        per_s(st.jac_evals),
        st.root_evals,
        per_s(st.root_evals),
        st.reinits,
        per_s(st.reinits),
        share(tm.rhs_s),
        share(tm.roots_s),
        share(tm.output_and_events_s),
        share(tm.cvode_s()),
    ))
}
