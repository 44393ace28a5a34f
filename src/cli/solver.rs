//! The solver flags every simulating command shares, and each command's defaults.

use std::collections::BTreeMap;

use clap::ValueEnum;

use super::{positive, CliError};
use crate::cvode::{AbsTol, JacobianSource, LinearSolverKind, Method, Nonlinear, Options};
use crate::sim::closed_loop::PartitionOptions;
use crate::sim::partitioned::DEFAULT_LEAD_MS;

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
        AbsTol::ByUnit(BTreeMap::from([
            ("mV".into(), self.mv),
            ("1".into(), self.gate),
            ("rad".into(), self.rad),
            ("rad/s".into(), self.rad_s),
        ]))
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
    /// One CVODE instance per cell group instead of one for all.
    pub partitioned: bool,
}

/// Closed-loop runs (run, replicate, phases, bench): the fastest setup that
/// meets the accuracy bar on all four scenarios (README, "Choosing a
/// solver"): partitioned, every instance Adams + fixed point at rtol 1e-7
/// with per-kind atol, the network at 1/100 of that.
pub const RUN_DEFAULTS: SolverDefaults = SolverDefaults {
    method: Method::Adams,
    nonlinear: fixed_point_with_adams,
    linear_solver: LinearSolverKind::Klu,
    rtol: 1e-7,
    atol: 1e-7,
    per_kind: Some(KindTolerances {
        mv: 1e-6,
        gate: 1e-8,
        rad: 1e-7,
        rad_s: 1e-6,
    }),
    partitioned: true,
};

/// The best monolithic setup (one CVODE instance): the run default's
/// settings without the partitioning.
pub const MONOLITHIC_RUN: SolverDefaults = SolverDefaults {
    partitioned: false,
    ..RUN_DEFAULTS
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
    partitioned: false,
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
pub const LEGACY_RUN: SolverDefaults = SolverDefaults {
    rtol: 1e-7,
    atol: 1e-7,
    ..REFERENCE_DEFAULTS
};

impl SolverDefaults {
    /// These defaults as options, no flag given.
    pub fn options(&self) -> Options {
        SolverArgs::default_for_options()
            .options(self)
            .expect("the built-in defaults are valid")
    }

    /// The partitioned solver's settings of these defaults, if they use it.
    pub fn partition_options(&self) -> Option<PartitionOptions> {
        SolverArgs::default_for_options()
            .partition(self)
            .expect("the built-in defaults are valid")
    }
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
            let (kind, setup) = spec.split_once('=').ok_or_else(|| {
                bad("must be KIND=METHOD+ITERATION[+LINEAR][@FACTOR], e.g. joints=bdf+newton+dense")
            })?;
            let (setup, factor) = match setup.split_once('@') {
                Some((s, f)) => {
                    let f: f64 = f
                        .parse()
                        .map_err(|_| bad("FACTOR (after @) must be a number"))?;
                    if !(f.is_finite() && f > 0.0) {
                        return Err(bad("FACTOR (after @) must be finite and > 0"));
                    }
                    (s, Some(f))
                }
                None => (setup, None),
            };
            let parts: Vec<&str> = setup.split('+').collect();
            let method = match parts.first().copied() {
                Some("bdf") => Method::Bdf,
                Some("adams") => Method::Adams,
                _ => return Err(bad("METHOD must be bdf or adams")),
            };
            let nonlinear = match parts.get(1).copied() {
                Some("newton") => Nonlinear::Newton,
                Some("fixed-point") => Nonlinear::FixedPoint {
                    anderson: self.anderson,
                },
                _ => return Err(bad("ITERATION must be newton or fixed-point")),
            };
            let (linear_solver, jacobian) = match (nonlinear, parts.get(2).copied(), parts.len()) {
                (_, _, n) if n > 3 => return Err(bad("has more than three parts")),
                (Nonlinear::FixedPoint { .. }, Some(l), _) => {
                    return Err(bad(&format!(
                        "fixed-point iteration takes no linear solver, got {l}"
                    )))
                }
                (_, None | Some("dense"), _) => {
                    (LinearSolverKind::Dense, JacobianSource::FiniteDifference)
                }
                (_, Some("klu"), _) if kind == "network" => {
                    (LinearSolverKind::Klu, JacobianSource::Analytic)
                }
                (_, Some("klu"), _) => {
                    return Err(bad(
                        "KLU is for the network (the 4- and 2-state instances use dense)",
                    ))
                }
                (_, Some(l), _) => {
                    return Err(bad(&format!("LINEAR must be dense or klu, got {l}")))
                }
            };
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
                method,
                nonlinear,
                linear_solver,
                jacobian,
                ..tolerances
            };
        }
        Ok(Some(p))
    }

    /// The options: each flag given, else `defaults`.
    pub fn options(&self, defaults: &SolverDefaults) -> Result<Options, CliError> {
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
        let kind_flags = [self.atol_mv, self.atol_gate, self.atol_rad, self.atol_rad_s];
        let atol = match (self.atol, defaults.per_kind) {
            (Some(a), _) => {
                if let Some(flag) = kind_flags.iter().position(Option::is_some) {
                    let name = ["--atol-mv", "--atol-gate", "--atol-rad", "--atol-rad-s"][flag];
                    return Err(CliError::input(format!(
                        "--atol: sets every state's tolerance and cannot be combined with {name}"
                    )));
                }
                AbsTol::Scalar(positive("--atol", a)?)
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
