//! What an integrator is asked for (method, iteration, linear solver, tolerances, limits) and what it reports (status, statistics).

use super::{c_int, sys, CvodeError};
#[cfg(doc)]
use crate::cvode::OdeProblem;

/// Linear multistep method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Backward differentiation formulas (orders 1–5): the choice for stiff systems.
    Bdf,
    /// Adams–Moulton (orders 1–12): the choice for nonstiff systems.
    Adams,
}

/// How CVODE solves the implicit equation of each step. Only Newton
/// iteration has a linear solver and a Jacobian, so no other iteration can
/// be given one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Nonlinear {
    /// Newton iteration with a direct linear solver; needed where the
    /// problem is stiff.
    Newton(Linear),
    /// Fixed-point (functional) iteration, no Jacobian, no linear algebra;
    /// `anderson` previous iterates are kept for Anderson acceleration
    /// (0: plain). Converges only while the step is below the stiff limit.
    FixedPoint { anderson: usize },
}

impl Nonlinear {
    /// Newton iteration with dense LU on CVODE's difference quotients.
    pub const NEWTON_DENSE: Nonlinear = Nonlinear::Newton(Linear::Dense {
        jacobian: JacobianSource::FiniteDifference,
    });
    /// Newton iteration with KLU on the analytic Jacobian.
    pub const NEWTON_KLU: Nonlinear = Nonlinear::Newton(Linear::Klu);
    /// Plain fixed-point iteration.
    pub const FIXED_POINT: Nonlinear = Nonlinear::FixedPoint { anderson: 0 };

    pub fn is_newton(self) -> bool {
        matches!(self, Nonlinear::Newton(_))
    }

    /// The linear solver, for Newton iteration.
    pub fn linear(self) -> Option<Linear> {
        match self {
            Nonlinear::Newton(l) => Some(l),
            Nonlinear::FixedPoint { .. } => None,
        }
    }
}

/// Newton iteration's direct linear solver with its Jacobian: KLU works on
/// the analytic Jacobian's pattern, so it has no other; CVDiag on its own
/// difference-quotient diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Linear {
    /// Dense LU (SUNLinSol_Dense) on `jacobian`.
    Dense { jacobian: JacobianSource },
    /// Band LU (SUNLinSol_Band) on a Jacobian with `upper` and `lower`
    /// bandwidths, from difference quotients or [`JacobianSource::Matrix`].
    Band {
        upper: usize,
        lower: usize,
        jacobian: JacobianSource,
    },
    /// Sparse LU (SUNLinSol_KLU) on the analytic Jacobian.
    Klu,
    /// CVODE's diagonal approximation of the Jacobian (CVDiag): one extra
    /// right-hand side per setup, no matrix.
    Diagonal,
}

impl Linear {
    /// `kind` with `jacobian`; `None` for KLU on difference quotients.
    pub fn of(kind: LinearSolverKind, jacobian: JacobianSource) -> Option<Linear> {
        match (kind, jacobian) {
            (LinearSolverKind::Dense, jacobian) => Some(Linear::Dense { jacobian }),
            (LinearSolverKind::Klu, JacobianSource::Analytic) => Some(Linear::Klu),
            (LinearSolverKind::Klu, _) => None,
            (LinearSolverKind::Diagonal, JacobianSource::FiniteDifference) => {
                Some(Linear::Diagonal)
            }
            // The band solver needs its bandwidths; CVDiag has no other Jacobian.
            (LinearSolverKind::Band | LinearSolverKind::Diagonal, _) => None,
        }
    }

    pub fn kind(self) -> LinearSolverKind {
        match self {
            Linear::Dense { .. } => LinearSolverKind::Dense,
            Linear::Band { .. } => LinearSolverKind::Band,
            Linear::Klu => LinearSolverKind::Klu,
            Linear::Diagonal => LinearSolverKind::Diagonal,
        }
    }

    /// Where the Jacobian comes from (CVDiag's diagonal: difference quotients).
    pub fn jacobian(self) -> JacobianSource {
        match self {
            Linear::Dense { jacobian } | Linear::Band { jacobian, .. } => jacobian,
            Linear::Klu => JacobianSource::Analytic,
            Linear::Diagonal => JacobianSource::FiniteDifference,
        }
    }
}

/// The direct linear solver behind Newton iteration, as named on its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolverKind {
    /// Dense LU (SUNLinSol_Dense).
    Dense,
    /// Band LU (SUNLinSol_Band).
    Band,
    /// Sparse LU on the Jacobian's pattern (SUNLinSol_KLU); needs an analytic Jacobian.
    Klu,
    /// CVODE's diagonal approximation (CVDiag).
    Diagonal,
}

/// Where the Newton iteration's Jacobian comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JacobianSource {
    /// CVODE's difference quotients (dense and band solvers).
    FiniteDifference,
    /// The problem's own [`OdeProblem::jacobian`] on its sparse pattern
    /// (KLU, or scattered into the dense matrix).
    Analytic,
    /// The problem's own [`OdeProblem::matrix_jacobian`], writing the dense
    /// or band matrix itself.
    Matrix,
}

impl Method {
    pub(super) fn lmm(self) -> c_int {
        match self {
            Self::Bdf => sys::CV_BDF,
            Self::Adams => sys::CV_ADAMS,
        }
    }
}

/// Absolute tolerance: one value for all components, one per component, or
/// one per unit of the components ([`OdeProblem::component_units`]), so that
/// states of different scales (volts and fractions, say) get tolerances of their own.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum AbsTol {
    Scalar(f64),
    PerComponent(Vec<f64>),
    ByUnit(std::collections::BTreeMap<String, f64>),
}

impl AbsTol {
    /// Every value finite and >= 0; one per component if given so.
    fn check(&self, dim: usize) -> Result<(), CvodeError> {
        let bad = |name, rule, value: String| Err(CvodeError::InvalidOption { name, rule, value });
        match self {
            AbsTol::Scalar(a) => {
                if !(a.is_finite() && *a >= 0.0) {
                    return bad("atol", "must be finite and >= 0", a.to_string());
                }
            }
            AbsTol::ByUnit(map) => {
                if let Some((u, a)) = map.iter().find(|(_, a)| !(a.is_finite() && **a >= 0.0)) {
                    return bad(
                        "atol",
                        "every unit's value must be finite and >= 0",
                        format!("{a} for \"{u}\""),
                    );
                }
            }
            AbsTol::PerComponent(v) => {
                if v.len() != dim {
                    return bad(
                        "atol",
                        "needs one value per state component",
                        format!("{} values for {dim} states", v.len()),
                    );
                }
                if let Some((i, a)) = v
                    .iter()
                    .enumerate()
                    .find(|(_, a)| !(a.is_finite() && **a >= 0.0))
                {
                    return bad(
                        "atol",
                        "every component must be finite and >= 0",
                        format!("{a} at index {i}"),
                    );
                }
            }
        }
        Ok(())
    }

    /// The value per component, where the tolerance depends on the component.
    pub(super) fn resolve(&self, units: Option<&[&str]>) -> Result<Option<Vec<f64>>, CvodeError> {
        match self {
            AbsTol::Scalar(_) => Ok(None),
            AbsTol::PerComponent(v) => Ok(Some(v.clone())),
            AbsTol::ByUnit(map) => {
                let units = units.ok_or(CvodeError::InvalidOption {
                    name: "atol",
                    rule: "per unit needs a problem that names its components' units",
                    value: format!("{map:?}"),
                })?;
                units
                    .iter()
                    .map(|u| {
                        map.get(*u)
                            .copied()
                            .ok_or_else(|| CvodeError::InvalidOption {
                                name: "atol",
                                rule: "needs a value for every unit of the state",
                                value: format!(
                                    "no value for \"{u}\" (given: {})",
                                    map.keys().cloned().collect::<Vec<_>>().join(", ")
                                ),
                            })
                    })
                    .collect::<Result<Vec<_>, _>>()
                    .map(Some)
            }
        }
    }
}

/// Integrator settings. Times are in the caller's unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    pub method: Method,
    pub rtol: f64,
    pub atol: AbsTol,
    /// Maximum internal steps per call to [`crate::cvode::Integrator::advance`].
    pub max_steps: i64,
    /// Upper bound on the internal step size; `None` leaves CVODE's default (∞).
    pub max_step: Option<f64>,
    /// First step size; `None` lets CVODE estimate it.
    pub init_step: Option<f64>,
    /// Per root function: +1 rising only, −1 falling only, 0 both.
    pub root_directions: Option<Vec<i32>>,
    /// Relative change of γ = h·β₀ that triggers a new linear-solver setup
    /// (`CVodeSetDeltaGammaMaxLSetup`; CVODE's default 0.3 when `None`).
    pub delta_gamma_max_lsetup: Option<f64>,
    /// The iteration, with Newton's linear solver and Jacobian.
    pub nonlinear: Nonlinear,
    /// Take the error weights of the weighted RMS norm from
    /// [`OdeProblem::error_weights`] (CVodeWFtolerances) instead of from
    /// `rtol` and `atol`, which are then not used.
    pub user_weights: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            method: Method::Bdf,
            rtol: 1e-6,
            atol: AbsTol::Scalar(1e-8),
            max_steps: 100_000,
            max_step: None,
            init_step: None,
            root_directions: None,
            delta_gamma_max_lsetup: None,
            nonlinear: Nonlinear::NEWTON_DENSE,
            user_weights: false,
        }
    }
}

impl Options {
    /// The largest order CVODE uses with these options: its default for
    /// the method (the wrapper never lowers it): 5 for BDF, 12 for Adams.
    pub fn max_order(&self) -> u32 {
        match self.method {
            Method::Bdf => 5,
            Method::Adams => 12,
        }
    }

    /// The setup in one line, e.g. "BDF, Newton iteration, KLU linear
    /// solver, analytic Jacobian".
    pub fn describe(&self) -> String {
        let method = match self.method {
            Method::Bdf => "BDF",
            Method::Adams => "Adams-Moulton",
        };
        match self.nonlinear {
            Nonlinear::FixedPoint { anderson: 0 } => format!("{method}, fixed-point iteration"),
            Nonlinear::FixedPoint { anderson } => format!(
                "{method}, fixed-point iteration with Anderson acceleration (depth {anderson})"
            ),
            Nonlinear::Newton(linear) => format!(
                "{method}, Newton iteration, {} linear solver, {} Jacobian",
                match linear.kind() {
                    LinearSolverKind::Dense => "Dense",
                    LinearSolverKind::Band => "Band",
                    LinearSolverKind::Klu => "KLU",
                    LinearSolverKind::Diagonal => "Diagonal",
                },
                match linear.jacobian() {
                    JacobianSource::Analytic => "analytic",
                    JacobianSource::Matrix => "matrix",
                    JacobianSource::FiniteDifference => "finite-difference",
                }
            ),
        }
    }

    /// These options with rtol and every absolute tolerance times `f`.
    pub fn scaled(&self, f: f64) -> Options {
        // Rounded to 12 significant digits, so that 30 times 1e-6 is the
        // 3e-5 a record shows, not 2.9999999999999997e-5.
        let times = |a: f64| format!("{:.11e}", a * f).parse().unwrap_or(a * f);
        let atol = match &self.atol {
            AbsTol::Scalar(a) => AbsTol::Scalar(times(*a)),
            AbsTol::PerComponent(v) => AbsTol::PerComponent(v.iter().map(|&a| times(a)).collect()),
            AbsTol::ByUnit(m) => {
                AbsTol::ByUnit(m.iter().map(|(u, &a)| (u.clone(), times(a))).collect())
            }
        };
        Options {
            rtol: times(self.rtol),
            atol,
            ..self.clone()
        }
    }

    /// Checks every option before CVODE sees it (CVODE would accept some
    /// nonsense, e.g. a NaN tolerance, and fail much later and obscurely).
    pub fn validate(&self, dim: usize, n_roots: usize) -> Result<(), CvodeError> {
        let bad = |name, rule, value: String| Err(CvodeError::InvalidOption { name, rule, value });
        // CVODE takes rtol = 0 (pure absolute control), as several of
        // SUNDIALS' own examples use.
        if !(self.rtol.is_finite() && self.rtol >= 0.0) {
            return bad("rtol", "must be finite and >= 0", self.rtol.to_string());
        }
        self.atol.check(dim)?;
        if self.max_steps <= 0 {
            return bad("max_steps", "must be > 0", self.max_steps.to_string());
        }
        for (name, value) in [
            ("max_step", self.max_step),
            ("init_step", self.init_step),
            ("delta_gamma_max_lsetup", self.delta_gamma_max_lsetup),
        ] {
            if let Some(h) = value {
                if !(h.is_finite() && h > 0.0) {
                    return bad(name, "must be finite and > 0", h.to_string());
                }
            }
        }
        if let Nonlinear::FixedPoint { anderson } = self.nonlinear {
            if anderson > dim {
                return bad(
                    "anderson",
                    "must not exceed the number of states",
                    format!("{anderson} for {dim} states"),
                );
            }
        }
        if let Nonlinear::Newton(Linear::Band { upper, lower, .. }) = self.nonlinear {
            if upper >= dim.max(1) || lower >= dim.max(1) {
                return bad(
                    "band",
                    "bandwidths must be below the number of states",
                    format!("upper {upper}, lower {lower} for {dim} states"),
                );
            }
        }
        if let Some(dirs) = &self.root_directions {
            if dirs.len() != n_roots {
                return bad(
                    "root_directions",
                    "needs one entry per root function",
                    format!("{} for {n_roots}", dirs.len()),
                );
            }
            if let Some(d) = dirs.iter().find(|d| !(-1..=1).contains(*d)) {
                return bad(
                    "root_directions",
                    "entries must be -1, 0 or +1",
                    d.to_string(),
                );
            }
        }
        Ok(())
    }
}

/// Why [`crate::cvode::Integrator::advance`] returned.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Reached the requested output time.
    Tout,
    /// Reached the stop time set with [`crate::cvode::Integrator::set_stop_time`].
    Stop,
    /// A root was found; per root function: +1 rising, −1 falling, 0 none.
    Root(Vec<i32>),
}

/// CVODE's work counters, cumulative since the integrator was created.
/// CVODE resets its own counters at every ReInit; the wrapper carries them over.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    pub steps: i64,
    pub rhs_evals: i64,
    /// RHS evaluations spent on finite-difference Jacobians.
    pub rhs_evals_jacobian: i64,
    pub jac_evals: i64,
    pub lin_solv_setups: i64,
    pub err_test_fails: i64,
    pub nonlin_iters: i64,
    pub nonlin_conv_fails: i64,
    /// Steps whose nonlinear solve failed (CVodeGetNumStepSolveFails).
    #[serde(default)]
    pub step_solve_fails: i64,
    pub root_evals: i64,
    pub reinits: i64,
}

impl std::ops::Add for Stats {
    type Output = Stats;
    fn add(self, o: Stats) -> Stats {
        Stats {
            steps: self.steps + o.steps,
            rhs_evals: self.rhs_evals + o.rhs_evals,
            rhs_evals_jacobian: self.rhs_evals_jacobian + o.rhs_evals_jacobian,
            jac_evals: self.jac_evals + o.jac_evals,
            lin_solv_setups: self.lin_solv_setups + o.lin_solv_setups,
            err_test_fails: self.err_test_fails + o.err_test_fails,
            nonlin_iters: self.nonlin_iters + o.nonlin_iters,
            nonlin_conv_fails: self.nonlin_conv_fails + o.nonlin_conv_fails,
            step_solve_fails: self.step_solve_fails + o.step_solve_fails,
            root_evals: self.root_evals + o.root_evals,
            reinits: self.reinits + o.reinits,
        }
    }
}
