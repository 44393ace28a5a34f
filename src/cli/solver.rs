//! The solver flags every simulating command shares, and each command's defaults.

use clap::ValueEnum;

use super::CliError;
use crate::cvode::{JacobianSource, LinearSolverKind, Method, Options};
use crate::sim::config::{Follower, Integration, DEFAULT_LEAD_MS};
use crate::sim::request::{Flags, SetupError, SolverRequest};
pub use crate::sim::setups::{
    Iteration, SolverDefaults, MONOLITHIC_RUN, REFERENCE_DEFAULTS, RUN_DEFAULTS,
};

/// Solver settings shared by the commands; a flag not given takes the
/// command's default ([`SolverDefaults`]).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SolverArgs {
    /// How the leg is integrated: one CVODE instance for all 48 states
    /// (monolithic), or one for the 14 non-motoneuron cells, one per
    /// motoneuron and one per joint (partitioned) [default: the command's].
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// With --solver partitioned: the setup of one kind of instance,
    /// KIND=METHOD+ITERATION[+LINEAR] with KIND network, motoneurons or
    /// joints, e.g. `--instance joints=bdf+newton+dense`, or, for the
    /// motoneurons and the joints, KIND=erk\[ORDER\] for ARKODE's explicit
    /// Runge-Kutta of order 2, 3, 4, 5 (the default), 6 or 8, e.g.
    /// `--instance motoneurons=erk5@30` (repeatable; instances not named
    /// take the other solver flags). `@FACTOR` scales that kind's
    /// tolerances against the common ones. Default: network=adams@0.01,
    /// motoneurons=erk5@30 (never looser than rtol 1e-4), joints=erk5; with
    /// --method, --nonlinear, --anderson, --linear-solver or --jacobian every
    /// kind runs CVODE with them (the network still @0.01).
    #[arg(long, value_name = "KIND=SETUP")]
    pub instance: Vec<String>,
    /// With --solver partitioned: how far the network runs ahead of the
    /// motoneurons and joints before they follow \[ms\].
    #[arg(long, default_value_t = DEFAULT_LEAD_MS, allow_hyphen_values = true)]
    pub lead_ms: f64,
    /// With --solver partitioned: only stop the joints at their muscles'
    /// spike onsets instead of restarting them there (CVodeReInit); for
    /// measurement: it is less accurate.
    #[arg(long)]
    pub no_joint_restart: bool,
    /// CVODE's linear multistep method [default: the command's; run: adams
    /// for the network, the motoneurons and joints on ERKStep]. Given, it
    /// puts every partitioned instance on CVODE. Without --nonlinear,
    /// run-like commands pair Adams with fixed-point iteration and BDF with
    /// Newton.
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Nonlinear solver of each step: Newton iteration (with --linear-solver),
    /// or fixed-point iteration, which needs no Jacobian but must not be used
    /// where the mechanics are stiff (--inertia-scale 0.001) [default: the command's].
    #[arg(long, value_enum)]
    pub nonlinear: Option<NonlinearArg>,
    /// Anderson acceleration depth of the fixed-point iteration (0: none).
    #[arg(long, default_value_t = 0)]
    pub anderson: usize,
    /// Linear solver of the Newton iteration: dense LU, or KLU sparse LU on
    /// the analytic Jacobian's pattern [default: klu for run-like commands,
    /// dense for sweep].
    #[arg(long, value_enum)]
    pub linear_solver: Option<LinearSolverArg>,
    /// Jacobian of the Newton iteration [default: analytic with klu,
    /// finite differences with dense].
    #[arg(long, value_enum)]
    pub jacobian: Option<JacobianArg>,
    /// Relative tolerance of CVODE (> 0) [default: the command's; run: 1e-7].
    #[arg(long, allow_hyphen_values = true)]
    pub rtol: Option<f64>,
    /// One absolute tolerance for every state (> 0), overriding the per-kind
    /// values below.
    #[arg(long, allow_hyphen_values = true)]
    pub atol: Option<f64>,
    /// Absolute tolerance of the membrane voltages \[mV\].
    #[arg(long, allow_hyphen_values = true)]
    pub atol_mv: Option<f64>,
    /// Absolute tolerance of the gating variables \[1\].
    #[arg(long, allow_hyphen_values = true)]
    pub atol_gate: Option<f64>,
    /// Absolute tolerance of the joint angles \[rad\].
    #[arg(long, allow_hyphen_values = true)]
    pub atol_rad: Option<f64>,
    /// Absolute tolerance of the angular velocities [rad/s].
    #[arg(long, allow_hyphen_values = true)]
    pub atol_rad_s: Option<f64>,
    /// Most internal steps CVODE may take between two output times.
    #[arg(long, default_value_t = 100_000, allow_hyphen_values = true)]
    pub max_steps: i64,
    /// The solver setup recorded in a run.json (its `solver` block), to run
    /// exactly that setup again; no other solver flag may be given with it.
    #[arg(long, value_name = "RUN_JSON")]
    pub setup_from: Option<std::path::PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// One CVODE instance for the whole leg (the paper's setup).
    Monolithic,
    /// One instance per cell group, coupled exactly at events (D12): the
    /// network on CVODE, the motoneurons and joints on ERKStep by default.
    Partitioned,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    Bdf,
    Adams,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NonlinearArg {
    Newton,
    FixedPoint,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LinearSolverArg {
    Dense,
    Klu,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum JacobianArg {
    Analytic,
    FiniteDifference,
}

impl SolverArgs {
    /// No solver flag given (other than --max-steps).
    pub fn is_default(&self) -> bool {
        let d = Self::default();
        self.solver.is_none()
            && self.instance.is_empty()
            && self.lead_ms == DEFAULT_LEAD_MS
            && !self.no_joint_restart
            && self.method.is_none()
            && self.nonlinear.is_none()
            && self.anderson == d.anderson
            && self.linear_solver.is_none()
            && self.jacobian.is_none()
            && self.rtol.is_none()
            && self.atol.is_none()
            && [self.atol_mv, self.atol_gate, self.atol_rad, self.atol_rad_s]
                .iter()
                .all(Option::is_none)
            && self.setup_from.is_none()
    }

    /// The setup recorded in `--setup-from`'s run.json, if the flag is
    /// given (and no other solver flag with it).
    fn recorded(&self) -> Result<Option<Integration>, CliError> {
        let Some(path) = &self.setup_from else {
            return Ok(None);
        };
        let flag = format!("--setup-from {}", path.display());
        let others = SolverArgs {
            setup_from: None,
            max_steps: Self::default_for_options().max_steps,
            ..self.clone()
        };
        if !others.is_default() {
            return Err(CliError::input(format!(
                "{flag}: the recorded setup is the whole setup; drop the other solver flags"
            )));
        }
        #[derive(serde::Deserialize)]
        struct Recorded {
            solver: crate::sim::setups::SolverRecord,
        }
        let text = crate::files::read_text_bounded(path, crate::model::MAX_INPUT_BYTES)
            .map_err(|e| CliError::input(format!("{flag}: cannot read: {e}")))?;
        let r: Recorded = serde_json::from_str(&text).map_err(|e| {
            CliError::input(format!("{flag}: not a run.json with a solver block: {e}"))
        })?;
        let setup = r
            .solver
            .setup()
            .map_err(|e| CliError::input(format!("{flag}: {e}")))?;
        let instances = match &setup {
            Integration::Monolithic(o) => vec![Follower::Cvode(o.clone())],
            Integration::Partitioned(p) => vec![
                Follower::Cvode(p.network.clone()),
                p.motoneurons.clone(),
                p.joints.clone(),
            ],
        };
        for f in instances {
            // Checked as far as a setup can be without its problem: the
            // per-component tolerances and the root functions come with it.
            let checked = match &f {
                Follower::Cvode(o) => o.validate(1, 0),
                Follower::Erk(e) => e.validate(e.root_directions.as_ref().map_or(0, Vec::len)),
            };
            checked
                .or_else(|e| match e {
                    crate::cvode::CvodeError::InvalidOption { name: "atol", .. } => Ok(()),
                    e => Err(e),
                })
                .map_err(|e| CliError::input(format!("{flag}: {e}")))?;
        }
        Ok(Some(setup))
    }

    fn default_for_options() -> Self {
        SolverArgs {
            max_steps: 100_000,
            lead_ms: DEFAULT_LEAD_MS,
            ..Default::default()
        }
    }

    /// The flags as the library's request (`--setup-from` aside).
    pub fn request(&self) -> SolverRequest {
        SolverRequest {
            partitioned: self.solver.map(|s| s == SolverArg::Partitioned),
            instance: self.instance.clone(),
            lead_ms: self.lead_ms,
            joint_restart: !self.no_joint_restart,
            method: self.method.map(|m| match m {
                MethodArg::Bdf => Method::Bdf,
                MethodArg::Adams => Method::Adams,
            }),
            nonlinear: self.nonlinear.map(|n| match n {
                NonlinearArg::Newton => Iteration::Newton,
                NonlinearArg::FixedPoint => Iteration::FixedPoint,
            }),
            anderson: self.anderson,
            linear_solver: self.linear_solver.map(|l| match l {
                LinearSolverArg::Dense => LinearSolverKind::Dense,
                LinearSolverArg::Klu => LinearSolverKind::Klu,
            }),
            jacobian: self.jacobian.map(|j| match j {
                JacobianArg::Analytic => JacobianSource::Analytic,
                JacobianArg::FiniteDifference => JacobianSource::FiniteDifference,
            }),
            rtol: self.rtol,
            atol: self.atol,
            atol_mv: self.atol_mv,
            atol_gate: self.atol_gate,
            atol_rad: self.atol_rad,
            atol_rad_s: self.atol_rad_s,
            max_steps: self.max_steps,
        }
    }

    /// How the leg is integrated: the recorded setup, else the flags
    /// resolved against `defaults`.
    pub fn integration(&self, defaults: &SolverDefaults) -> Result<Integration, CliError> {
        if let Some(integration) = self.recorded()? {
            return Ok(integration);
        }
        self.request().integration(defaults, &Flags).map_err(input)
    }

    /// The options: each flag given, else `defaults`.
    pub fn options(&self, defaults: &SolverDefaults) -> Result<Options, CliError> {
        // A recorded partitioned setup lends its common options to the
        // one-instance runs of a command (sweeps).
        if let Some(recorded) = self.recorded()? {
            return Ok(recorded.common_options().clone());
        }
        self.request().options(defaults, &Flags).map_err(input)
    }
}

/// A request the library refused, as bad input.
fn input(e: SetupError) -> CliError {
    CliError::input(e.message)
}
