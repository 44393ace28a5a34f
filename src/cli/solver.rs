//! The solver flags every simulating command shares, and each command's defaults.

use clap::ValueEnum;

use super::{positive, CliError};
use crate::cvode::{AbsTol, JacobianSource, LinearSolverKind, Method, Nonlinear, Options};
use crate::sim::closed_loop::PartitionOptions;
use crate::sim::partitioned::DEFAULT_LEAD_MS;

mod defaults;
pub use crate::sim::setups::*;
#[allow(unused_imports)]
pub use defaults::*;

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
    /// joints, e.g. `--instance joints=bdf+newton+dense` (repeatable;
    /// instances not named take the other solver flags).
    /// `@FACTOR` scales that kind's tolerances against the common ones
    /// (default: network@0.01, the others @1).
    #[arg(long, value_name = "KIND=SETUP")]
    pub instance: Vec<String>,
    /// With --solver partitioned: how far the network runs ahead of the
    /// motoneurons and joints before they follow [ms].
    #[arg(long, default_value_t = DEFAULT_LEAD_MS, allow_hyphen_values = true)]
    pub lead_ms: f64,
    /// With --solver partitioned: only stop the joints at their muscles'
    /// spike onsets instead of restarting them there (CVodeReInit); for
    /// measurement: it is less accurate.
    #[arg(long)]
    pub no_joint_restart: bool,
    /// Linear multistep method [default: the command's; run: adams].
    /// Without --nonlinear, run-like commands pair Adams with fixed-point
    /// iteration and BDF with Newton.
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
    /// Absolute tolerance of the membrane voltages [mV].
    #[arg(long, allow_hyphen_values = true)]
    pub atol_mv: Option<f64>,
    /// Absolute tolerance of the gating variables [1].
    #[arg(long, allow_hyphen_values = true)]
    pub atol_gate: Option<f64>,
    /// Absolute tolerance of the joint angles [rad].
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
    /// One CVODE instance per cell group, coupled exactly at events (D12).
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
    fn recorded(&self) -> Result<Option<(Options, Option<PartitionOptions>)>, CliError> {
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
        let (o, p) = &setup;
        for o in std::iter::once(o).chain(
            p.iter()
                .flat_map(|p| [&p.network, &p.motoneurons, &p.joints]),
        ) {
            o.validate(1, 0)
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

    /// The partitioned solver's settings per kind of instance, if it is the
    /// one chosen: the other flags' options for every instance, with
    /// `--instance` overriding one kind.
    pub fn partition(
        &self,
        defaults: &SolverDefaults,
    ) -> Result<Option<PartitionOptions>, CliError> {
        if let Some((_, partition)) = self.recorded()? {
            return Ok(partition);
        }
        let partitioned = match self.solver {
            Some(SolverArg::Partitioned) => true,
            Some(SolverArg::Monolithic) => false,
            None => defaults.partitioned,
        };
        if !partitioned {
            if let Some(i) = self.instance.first() {
                return Err(CliError::input(format!(
                    "--instance {i}: applies to --solver partitioned only"
                )));
            }
            return Ok(None);
        }
        let base = self.options(defaults)?;
        let mut p = PartitionOptions::from_base(&base);
        p.lead_ms = positive("--lead-ms", self.lead_ms)?;
        p.restart_joints_at_onsets = !self.no_joint_restart;
        for spec in &self.instance {
            let bad = |rule: &str| CliError::input(format!("--instance {spec}: {rule}"));
            let (kind, setup, factor) = parse_instance(spec, self.anderson)?;
            let target = match kind {
                "network" => &mut p.network,
                "motoneurons" => &mut p.motoneurons,
                "joints" => &mut p.joints,
                _ => return Err(bad("KIND must be network, motoneurons or joints")),
            };
            let tolerances = match factor {
                Some(f) => base.scaled(f),
                None => target.clone(),
            };
            *target = Options {
                method: setup.method,
                nonlinear: setup.nonlinear,
                linear_solver: setup.linear_solver,
                jacobian: setup.jacobian,
                ..tolerances
            };
        }
        Ok(Some(p))
    }

    /// The options: each flag given, else `defaults`.
    pub fn options(&self, defaults: &SolverDefaults) -> Result<Options, CliError> {
        if let Some((options, _)) = self.recorded()? {
            return Ok(options);
        }
        let rtol = positive("--rtol", self.rtol.unwrap_or(defaults.rtol))?;
        if rtol >= 1.0 {
            return Err(CliError::input(format!(
                "--rtol: must be < 1 (a relative error of 100 % controls nothing), got {rtol}"
            )));
        }
        if self.max_steps <= 0 {
            return Err(CliError::input(format!(
                "--max-steps: must be > 0, got {}",
                self.max_steps
            )));
        }
        let atol = self.atol_for(defaults)?;
        let method = match self.method {
            Some(MethodArg::Bdf) => Method::Bdf,
            Some(MethodArg::Adams) => Method::Adams,
            None => defaults.method,
        };
        let nonlinear = self.nonlinear_for(defaults, method)?;
        let linear_solver = match self.linear_solver {
            Some(LinearSolverArg::Dense) => LinearSolverKind::Dense,
            Some(LinearSolverArg::Klu) => LinearSolverKind::Klu,
            None => defaults.linear_solver,
        };
        let jacobian = match (self.jacobian, linear_solver) {
            (Some(JacobianArg::FiniteDifference), LinearSolverKind::Klu) => {
                return Err(CliError::input("--jacobian: finite-difference needs --linear-solver dense (KLU works on the analytic Jacobian's pattern)"));
            }
            (Some(JacobianArg::Analytic), _) | (None, LinearSolverKind::Klu) => {
                JacobianSource::Analytic
            }
            (Some(JacobianArg::FiniteDifference), _) | (None, LinearSolverKind::Dense) => {
                JacobianSource::FiniteDifference
            }
        };
        Ok(Options {
            method,
            rtol,
            atol,
            max_steps: self.max_steps,
            nonlinear,
            linear_solver,
            jacobian,
            ..Options::default()
        })
    }
}

impl SolverArgs {
    /// The absolute tolerance: --atol for every state, or per kind of
    /// state (--atol-mv and the like), else the defaults'.
    fn atol_for(&self, defaults: &SolverDefaults) -> Result<AbsTol, CliError> {
        let kind_flags = [self.atol_mv, self.atol_gate, self.atol_rad, self.atol_rad_s];
        Ok(match (self.atol, defaults.per_kind) {
            (Some(a), _) => {
                if let Some(flag) = kind_flags.iter().position(Option::is_some) {
                    let name = ["--atol-mv", "--atol-gate", "--atol-rad", "--atol-rad-s"][flag];
                    return Err(CliError::input(format!(
                        "--atol: sets every state's tolerance and cannot be combined with {name}"
                    )));
                }
                let a = positive("--atol", a)?;
                if a >= 1.0 {
                    return Err(CliError::input(format!(
                        "--atol: must be < 1 (it applies to the gating variables too, which lie in [0, 1]: a tolerance of 1 controls nothing there), got {}; loosen the voltages alone with --atol-mv",
                        crate::sim::limits::num(a)
                    )));
                }
                AbsTol::Scalar(a)
            }
            (None, per_kind) if per_kind.is_some() || kind_flags.iter().any(Option::is_some) => {
                let base = per_kind.unwrap_or(KindTolerances {
                    mv: defaults.atol,
                    gate: defaults.atol,
                    rad: defaults.atol,
                    rad_s: defaults.atol,
                });
                KindTolerances {
                    mv: positive("--atol-mv", self.atol_mv.unwrap_or(base.mv))?,
                    gate: match positive("--atol-gate", self.atol_gate.unwrap_or(base.gate))? {
                        g if g >= 1.0 => {
                            return Err(CliError::input(format!(
                            "--atol-gate: must be < 1 (the gating variables lie in [0, 1]), got {}",
                            crate::sim::limits::num(g)
                        )))
                        }
                        g => g,
                    },
                    rad: positive("--atol-rad", self.atol_rad.unwrap_or(base.rad))?,
                    rad_s: positive("--atol-rad-s", self.atol_rad_s.unwrap_or(base.rad_s))?,
                }
                .by_unit()
            }
            (None, _) => AbsTol::Scalar(positive("--atol", defaults.atol)?),
        })
    }

    /// The nonlinear iteration: --nonlinear, else Newton when a linear
    /// solver or Jacobian is named, else the defaults' for `method`;
    /// --anderson and the linear-solver flags checked against it.
    fn nonlinear_for(
        &self,
        defaults: &SolverDefaults,
        method: Method,
    ) -> Result<Nonlinear, CliError> {
        let nonlinear = match self.nonlinear {
            Some(NonlinearArg::Newton) => Nonlinear::Newton,
            Some(NonlinearArg::FixedPoint) => Nonlinear::FixedPoint {
                anderson: self.anderson,
            },
            // A linear solver named on its own asks for Newton iteration.
            None if self.linear_solver.is_some() || self.jacobian.is_some() => Nonlinear::Newton,
            None => match (defaults.nonlinear)(method) {
                Nonlinear::FixedPoint { .. } => Nonlinear::FixedPoint {
                    anderson: self.anderson,
                },
                n => n,
            },
        };
        if nonlinear == Nonlinear::Newton && self.anderson > 0 {
            return Err(CliError::input(format!(
                "--anderson: applies to --nonlinear fixed-point only, got {} with Newton iteration",
                self.anderson
            )));
        }
        if matches!(nonlinear, Nonlinear::FixedPoint { .. })
            && (self.linear_solver.is_some() || self.jacobian.is_some())
        {
            let flag = if self.linear_solver.is_some() {
                "--linear-solver"
            } else {
                "--jacobian"
            };
            return Err(CliError::input(format!("{flag}: fixed-point iteration uses no linear solver or Jacobian; drop the flag or use --nonlinear newton")));
        }
        Ok(nonlinear)
    }
}
