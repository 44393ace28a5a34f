//! The solver setups each command starts from (the run, the reference, the
//! paper's legacy setup), per-kind absolute tolerances, and the parsing
//! of `--instance` setups.

#[allow(unused_imports)]
use super::*;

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
pub(super) fn fixed_point_with_adams(method: Method) -> Nonlinear {
    match method {
        Method::Adams => Nonlinear::FixedPoint { anderson: 0 },
        Method::Bdf => Nonlinear::Newton,
    }
}

pub(super) fn always_newton(_: Method) -> Nonlinear {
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

/// An `--instance` spec's setup: method, iteration, linear solver and the
/// Jacobian that goes with it.
pub(super) struct InstanceSetup {
    pub(super) method: Method,
    pub(super) nonlinear: Nonlinear,
    pub(super) linear_solver: LinearSolverKind,
    pub(super) jacobian: JacobianSource,
}

/// Parses `KIND=METHOD+ITERATION[+LINEAR][@FACTOR]`: (kind, setup, factor).
pub(super) fn parse_instance(
    spec: &str,
    anderson: usize,
) -> Result<(&str, InstanceSetup, Option<f64>), CliError> {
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
        Some("fixed-point") => Nonlinear::FixedPoint { anderson },
        _ => return Err(bad("ITERATION must be newton or fixed-point")),
    };
    let (linear_solver, jacobian) = match (nonlinear, parts.get(2).copied(), parts.len()) {
        (_, _, n) if n > 3 => return Err(bad("has more than three parts")),
        (Nonlinear::FixedPoint { .. }, Some(l), _) => {
            return Err(bad(&format!(
                "fixed-point iteration takes no linear solver, got {l}"
            )))
        }
        (_, None | Some("dense"), _) => (LinearSolverKind::Dense, JacobianSource::FiniteDifference),
        (_, Some("klu"), _) if kind == "network" => {
            (LinearSolverKind::Klu, JacobianSource::Analytic)
        }
        (_, Some("klu"), _) => {
            return Err(bad(
                "KLU is for the network (the 4- and 2-state instances use dense)",
            ))
        }
        (_, Some(l), _) => return Err(bad(&format!("LINEAR must be dense or klu, got {l}"))),
    };
    Ok((
        kind,
        InstanceSetup {
            method,
            nonlinear,
            linear_solver,
            jacobian,
        },
        factor,
    ))
}
