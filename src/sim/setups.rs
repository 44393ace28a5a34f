//! The solver setups runs start from (closed-loop runs, the reference,
//! the paper's legacy setup) and per-kind absolute tolerances. The
//! commands' flags change them (`cli::SolverArgs`); tests and library
//! users take them from here.

use std::collections::BTreeMap;

use crate::cvode::{AbsTol, LinearSolverKind, Method, Nonlinear};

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
