//! The solver flags every simulating command shares, and each command's defaults.

use std::collections::BTreeMap;

use clap::ValueEnum;

use super::{positive, CliError};
use crate::cvode::{AbsTol, JacobianSource, LinearSolverKind, Method, Nonlinear, Options};

/// Solver settings shared by the commands; a flag not given takes the
/// command's default ([`SolverDefaults`]).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SolverArgs {
    /// How the leg is integrated: one CVODE instance for all 48 states.
    #[arg(long, value_enum, default_value_t = SolverArg::Monolithic)]
    pub solver: SolverArg,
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
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// One CVODE instance for the whole leg (the paper's setup).
    #[default]
    Monolithic,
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

/// Absolute tolerances per kind of state, by the unit the state carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KindTolerances {
    /// Membrane voltages [mV].
    pub mv: f64,
    /// Gating variables [1].
    pub gate: f64,
    /// Joint angles [rad].
    pub rad: f64,
    /// Angular velocities [rad/s].
    pub rad_s: f64,
}

impl KindTolerances {
    pub fn by_unit(&self) -> AbsTol {
        AbsTol::ByUnit(BTreeMap::from([("mV".into(), self.mv), ("1".into(), self.gate), ("rad".into(), self.rad), ("rad/s".into(), self.rad_s)]))
    }
}

/// A command's solver defaults.
#[derive(Debug, Clone, Copy)]
pub struct SolverDefaults {
    pub method: Method,
    /// The nonlinear solver when --nonlinear is not given, by method.
    pub nonlinear: fn(Method) -> Nonlinear,
    pub linear_solver: LinearSolverKind,
    pub rtol: f64,
    /// Per kind of state, or one value for all (`None` in `per_kind`).
    pub atol: f64,
    pub per_kind: Option<KindTolerances>,
}

/// Closed-loop runs (run, replicate, phases, bench): the fastest setup that
/// meets the accuracy bar on all four scenarios (README, "Choosing a solver").
pub const RUN_DEFAULTS: SolverDefaults = SolverDefaults {
    method: Method::Adams,
    nonlinear: fixed_point_with_adams,
    linear_solver: LinearSolverKind::Klu,
    rtol: 1e-7,
    atol: 1e-7,
    per_kind: Some(KindTolerances { mv: 1e-6, gate: 1e-8, rad: 1e-7, rad_s: 1e-6 }),
};

/// The reference setup: BDF, Newton, dense solver with CVODE's own
/// difference-quotient Jacobian, one tolerance for all states (sweeps; the
/// golden files are this setup at 1e-9 / 1e-10).
pub const REFERENCE_DEFAULTS: SolverDefaults = SolverDefaults {
    method: Method::Bdf,
    nonlinear: always_newton,
    linear_solver: LinearSolverKind::Dense,
    rtol: 1e-10,
    atol: 1e-12,
    per_kind: None,
};

/// Adams with fixed-point iteration, BDF with Newton: each method with the
/// iteration that suits the problems it is for.
fn fixed_point_with_adams(method: Method) -> Nonlinear {
    match method {
        Method::Adams => Nonlinear::FixedPoint { anderson: 0 },
        Method::Bdf => Nonlinear::Newton,
    }
}

fn always_newton(_: Method) -> Nonlinear {
    Nonlinear::Newton
}

/// The setup closed-loop runs had before the solver choice (speed-ups are
/// quoted against it): BDF + Newton + dense, rtol = atol = 1e-7.
pub const LEGACY_RUN: SolverDefaults = SolverDefaults { rtol: 1e-7, atol: 1e-7, ..REFERENCE_DEFAULTS };

impl SolverDefaults {
    /// These defaults as options, no flag given.
    pub fn options(&self) -> Options {
        SolverArgs::default_for_options().options(self).expect("the built-in defaults are valid")
    }
}

impl SolverArgs {
    /// No solver flag given (other than --max-steps).
    pub fn is_default(&self) -> bool {
        let d = Self::default();
        self.method.is_none()
            && self.nonlinear.is_none()
            && self.anderson == d.anderson
            && self.linear_solver.is_none()
            && self.jacobian.is_none()
            && self.rtol.is_none()
            && self.atol.is_none()
            && [self.atol_mv, self.atol_gate, self.atol_rad, self.atol_rad_s].iter().all(Option::is_none)
    }

    fn default_for_options() -> Self {
        SolverArgs { max_steps: 100_000, ..Default::default() }
    }

    /// The options: each flag given, else `defaults`.
    pub fn options(&self, defaults: &SolverDefaults) -> Result<Options, CliError> {
        let rtol = positive("--rtol", self.rtol.unwrap_or(defaults.rtol))?;
        if rtol >= 1.0 {
            return Err(CliError::input(format!("--rtol: must be < 1 (a relative error of 100 % controls nothing), got {rtol}")));
        }
        if self.max_steps <= 0 {
            return Err(CliError::input(format!("--max-steps: must be > 0, got {}", self.max_steps)));
        }
        let kind_flags = [self.atol_mv, self.atol_gate, self.atol_rad, self.atol_rad_s];
        let atol = match (self.atol, defaults.per_kind) {
            (Some(a), _) => {
                if let Some(flag) = kind_flags.iter().position(Option::is_some) {
                    let name = ["--atol-mv", "--atol-gate", "--atol-rad", "--atol-rad-s"][flag];
                    return Err(CliError::input(format!("--atol: sets every state's tolerance and cannot be combined with {name}")));
                }
                AbsTol::Scalar(positive("--atol", a)?)
            }
            (None, per_kind) if per_kind.is_some() || kind_flags.iter().any(Option::is_some) => {
                let base = per_kind.unwrap_or(KindTolerances { mv: defaults.atol, gate: defaults.atol, rad: defaults.atol, rad_s: defaults.atol });
                KindTolerances {
                    mv: positive("--atol-mv", self.atol_mv.unwrap_or(base.mv))?,
                    gate: positive("--atol-gate", self.atol_gate.unwrap_or(base.gate))?,
                    rad: positive("--atol-rad", self.atol_rad.unwrap_or(base.rad))?,
                    rad_s: positive("--atol-rad-s", self.atol_rad_s.unwrap_or(base.rad_s))?,
                }
                .by_unit()
            }
            (None, _) => AbsTol::Scalar(positive("--atol", defaults.atol)?),
        };
        let method = match self.method {
            Some(MethodArg::Bdf) => Method::Bdf,
            Some(MethodArg::Adams) => Method::Adams,
            None => defaults.method,
        };
        let nonlinear = match self.nonlinear {
            Some(NonlinearArg::Newton) => Nonlinear::Newton,
            Some(NonlinearArg::FixedPoint) => Nonlinear::FixedPoint { anderson: self.anderson },
            // A linear solver named on its own asks for Newton iteration.
            None if self.linear_solver.is_some() || self.jacobian.is_some() => Nonlinear::Newton,
            None => match (defaults.nonlinear)(method) {
                Nonlinear::FixedPoint { .. } => Nonlinear::FixedPoint { anderson: self.anderson },
                n => n,
            },
        };
        if nonlinear == Nonlinear::Newton && self.anderson > 0 {
            return Err(CliError::input(format!("--anderson: applies to --nonlinear fixed-point only, got {} with Newton iteration", self.anderson)));
        }
        if matches!(nonlinear, Nonlinear::FixedPoint { .. }) && (self.linear_solver.is_some() || self.jacobian.is_some()) {
            let flag = if self.linear_solver.is_some() { "--linear-solver" } else { "--jacobian" };
            return Err(CliError::input(format!("{flag}: fixed-point iteration uses no linear solver or Jacobian; drop the flag or use --nonlinear newton")));
        }
        let linear_solver = match self.linear_solver {
            Some(LinearSolverArg::Dense) => LinearSolverKind::Dense,
            Some(LinearSolverArg::Klu) => LinearSolverKind::Klu,
            None => defaults.linear_solver,
        };
        let jacobian = match (self.jacobian, linear_solver) {
            (Some(JacobianArg::FiniteDifference), LinearSolverKind::Klu) => {
                return Err(CliError::input("--jacobian: finite-difference needs --linear-solver dense (KLU works on the analytic Jacobian's pattern)"));
            }
            (Some(JacobianArg::Analytic), _) | (None, LinearSolverKind::Klu) => JacobianSource::Analytic,
            (Some(JacobianArg::FiniteDifference), _) | (None, LinearSolverKind::Dense) => JacobianSource::FiniteDifference,
        };
        Ok(Options { method, rtol, atol, max_steps: self.max_steps, nonlinear, linear_solver, jacobian, ..Options::default() })
    }
}
