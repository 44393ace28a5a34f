//! `stickleg bench`: the cost of a closed-loop run, per simulated second.

use std::path::PathBuf;

use super::run::DEFAULT_T_END_MS;
use super::RUN_DEFAULTS;
use super::{print_stdout, CliError, SolverArgs};
use crate::model;
use crate::session::bench;
use crate::sim::config::Integration;
use crate::system::leg::Leg;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Scenario to time (default: models/switch_fb.json, forward then backward).
    #[arg(default_value = "models/switch_fb.json")]
    pub input: PathBuf,
    /// Length of the run \[ms\] (default: the scenario's, 14 s).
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

/// The fastest of `repeat` runs of `scenario` with `setup` (with the RHS
/// and root timers on when `profile`), through the library's bench.
fn time_setup(
    scenario: &model::Scenario,
    t_end: f64,
    setup: &Setup,
    repeat: usize,
    no_output: bool,
    profile: bool,
) -> Result<crate::sim::outcome::Outcome, bench::BenchError> {
    bench::time(
        scenario,
        &bench::Timing {
            t_end,
            integration: setup.clone(),
            repeat,
            write_trace: !no_output,
            profile,
        },
    )
}

/// A solver setup.
type Setup = Integration;

fn compare(
    args: &BenchArgs,
    scenario: &model::Scenario,
    t_end: f64,
    setup: &Setup,
) -> Result<(), CliError> {
    let mut setups = bench::compared_setups();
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
                match &e {
                    bench::BenchError::Run(r) => r.to_string(),
                    e => e.to_string(),
                }
            )),
        }
    }
    text.push_str("\nspeed-up: against the first row, in this same invocation; partitioned rows: the network at 1/100 of the tolerances shown\n");
    print_stdout(&text)
}

/// A body timed against its first leg alone, in this one invocation, each
/// the fastest of `--repeat` runs with the same setup.
fn body_against_leg(
    args: &BenchArgs,
    (body, leg): (&model::Scenario, &model::Scenario),
    t_end: f64,
    setup: &Setup,
) -> Result<(), CliError> {
    let legs = body.model.body.as_ref().map_or(1, |b| b.legs.len());
    let mut text = format!(
        "{} for {t_end} ms ({}), fastest of {} each\n\n\
         | run | wall [s] | steps (per instance) | RHS evals | ReInits | wall / the leg's |\n|---|---|---|---|---|---|\n",
        body.file.name,
        if args.no_output { "no output" } else { "writing trace.csv" },
        args.repeat,
    );
    let mut leg_wall = None;
    for (name, s) in [
        (format!("the first leg alone ({})", leg.file.name), leg),
        (format!("the body of {legs} legs"), body),
    ] {
        eprintln!("timing {name} ...");
        let o = time_setup(s, t_end, setup, args.repeat, args.no_output, false)
            .map_err(|e| CliError::Run(anyhow::Error::new(e)))?;
        let wall = o.timing.total_s;
        let base = *leg_wall.get_or_insert(wall);
        let st = &o.stats;
        text.push_str(&format!(
            "| {name} | {wall:.3} | {} | {} | {} | {:.2}x |\n",
            steps_per_instance(&o),
            st.rhs_evals + st.rhs_evals_jacobian,
            st.reinits,
            wall / base
        ));
    }
    text.push_str(&format!(
        "\nsolver: {}; the ratio is of wall times in this same invocation\n",
        setup.describe()
    ));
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
    if let Some(leg) = scenario.leg_alone(0) {
        return body_against_leg(args, (&scenario, &leg), t_end, &setup);
    }
    let o = time_setup(&scenario, t_end, &setup, args.repeat, args.no_output, true)
        .map_err(|e| CliError::Run(anyhow::Error::new(e)))?;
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
