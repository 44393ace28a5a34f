//! The safe CVODE integrator.

use std::ffi::CStr;
use std::os::raw::{c_char, c_int, c_long, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use sundials_sys as sys;

use super::error::{flag_name, CvodeError};
use super::handles::{Context, CvodeMem, LinearSolver, Matrix, NonlinearSolver, Pinned, Vector};
use super::problem::{OdeProblem, SparsityPattern};

/// Linear multistep method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Backward differentiation formulas (orders 1–5): the choice for stiff systems.
    Bdf,
    /// Adams–Moulton (orders 1–12): the choice for nonstiff systems.
    Adams,
}

/// How CVODE solves the implicit equation of each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Nonlinear {
    /// Newton iteration with a linear solver ([`LinearSolverKind`]); needed
    /// where the problem is stiff.
    Newton,
    /// Fixed-point (functional) iteration, no Jacobian, no linear algebra;
    /// `anderson` previous iterates are kept for Anderson acceleration
    /// (0: plain). Converges only while the step is below the stiff limit.
    FixedPoint { anderson: usize },
}

/// The direct linear solver behind Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolverKind {
    /// Dense LU (SUNLinSol_Dense).
    Dense,
    /// Sparse LU on the Jacobian's pattern (SUNLinSol_KLU); needs an analytic Jacobian.
    Klu,
}

/// Where the Newton iteration's Jacobian comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JacobianSource {
    /// CVODE's difference quotients (dense solver only).
    FiniteDifference,
    /// The problem's own [`OdeProblem::jacobian`].
    Analytic,
}

impl Method {
    fn lmm(self) -> c_int {
        match self {
            Self::Bdf => sys::CV_BDF,
            Self::Adams => sys::CV_ADAMS,
        }
    }
}

/// Absolute tolerance: one value for all components, one per component, or
/// one per unit of the components ([`OdeProblem::component_units`]), so that
/// states of different scales (mV and gates) get tolerances of their own.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum AbsTol {
    Scalar(f64),
    PerComponent(Vec<f64>),
    ByUnit(std::collections::BTreeMap<String, f64>),
}

impl AbsTol {
    /// The value per component, where the tolerance depends on the component.
    fn resolve(&self, units: Option<&[&str]>) -> Result<Option<Vec<f64>>, CvodeError> {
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

/// Integrator settings. Times are in the caller's unit (stickleg uses ms).
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    pub method: Method,
    pub rtol: f64,
    pub atol: AbsTol,
    /// Maximum internal steps per call to [`Integrator::advance`].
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
    pub nonlinear: Nonlinear,
    /// Used by Newton iteration only.
    pub linear_solver: LinearSolverKind,
    /// Used by Newton iteration only; KLU needs `Analytic`.
    pub jacobian: JacobianSource,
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
            nonlinear: Nonlinear::Newton,
            linear_solver: LinearSolverKind::Dense,
            jacobian: JacobianSource::FiniteDifference,
        }
    }
}

impl Options {
    /// These options with rtol and every absolute tolerance times `f`.
    pub fn scaled(&self, f: f64) -> Options {
        let atol = match &self.atol {
            AbsTol::Scalar(a) => AbsTol::Scalar(a * f),
            AbsTol::PerComponent(v) => AbsTol::PerComponent(v.iter().map(|a| a * f).collect()),
            AbsTol::ByUnit(m) => {
                AbsTol::ByUnit(m.iter().map(|(u, a)| (u.clone(), a * f)).collect())
            }
        };
        Options {
            rtol: self.rtol * f,
            atol,
            ..self.clone()
        }
    }

    /// Checks every option before CVODE sees it (CVODE would accept some
    /// nonsense, e.g. a NaN tolerance, and fail much later and obscurely).
    pub fn validate(&self, dim: usize, n_roots: usize) -> Result<(), CvodeError> {
        let bad = |name, rule, value: String| Err(CvodeError::InvalidOption { name, rule, value });
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return bad("rtol", "must be finite and > 0", self.rtol.to_string());
        }
        match &self.atol {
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
        if self.nonlinear == Nonlinear::Newton
            && self.linear_solver == LinearSolverKind::Klu
            && self.jacobian != JacobianSource::Analytic
        {
            return bad(
                "jacobian",
                "KLU needs the analytic Jacobian (it has no difference quotients)",
                "finite_difference".into(),
            );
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

/// Why [`Integrator::advance`] returned.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Reached the requested output time.
    Tout,
    /// Reached the stop time set with [`Integrator::set_stop_time`].
    Stop,
    /// A root was found; per root function: +1 rising, −1 falling, 0 none.
    Root(Vec<i32>),
}

/// CVODE's work counters, cumulative since the integrator was created.
/// CVODE resets its own counters at every ReInit; the wrapper carries them over.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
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
            root_evals: self.root_evals + o.root_evals,
            reinits: self.reinits + o.reinits,
        }
    }
}

/// What a callback left behind when it could not complete.
#[derive(Debug)]
enum Failure {
    NonFinite {
        index: usize,
        t: f64,
        value: f64,
    },
    Panic {
        callback: &'static str,
        t: f64,
        message: String,
    },
}

/// The block CVODE hands back to every callback.
struct UserData<P> {
    problem: P,
    dim: usize,
    n_roots: usize,
    failure: Option<Failure>,
    /// Messages from CVODE's error handler since the last successful call.
    messages: std::cell::RefCell<Vec<String>>,
    /// CVODE's warnings (error code CV_WARNING), kept for the caller.
    warnings: Vec<String>,
    /// Set when the analytic Jacobian is used.
    jacobian: Option<JacobianData>,
}

/// The analytic Jacobian's pattern (in SUNDIALS' index type) and a buffer
/// for its values, allocated once.
struct JacobianData {
    col_ptr: Vec<sys::sunindextype>,
    row_idx: Vec<sys::sunindextype>,
    values: Vec<f64>,
    sparse: bool,
}

impl JacobianData {
    fn new(pattern: &SparsityPattern, sparse: bool) -> Self {
        let to_index = |v: &[usize]| v.iter().map(|&i| i as sys::sunindextype).collect();
        JacobianData {
            col_ptr: to_index(pattern.major_offsets()),
            row_idx: to_index(pattern.minor_indices()),
            values: vec![0.0; pattern.nnz()],
            sparse,
        }
    }
}

/// A CVODE integrator owning its problem.
///
/// Field order is drop order: the CVODE memory goes first, then the
/// nonlinear and linear solvers, matrix and vectors, then the user data, and
/// the context last.
pub struct Integrator<P: OdeProblem> {
    mem: CvodeMem,
    _nonlin: Option<NonlinearSolver>,
    linsol: Option<LinearSolver>,
    matrix: Option<Matrix>,
    y: Vector,
    dky: Vector,
    _abstol: Option<Vector>,
    data: Pinned<UserData<P>>,
    ctx: Context,
    t: f64,
    reinits: i64,
    /// Counters of the runs before the last ReInit.
    carried: Stats,
    poisoned: bool,
}

impl<P: OdeProblem> Integrator<P> {
    /// Sets up CVODE at (t0, y0) with the method, nonlinear solver, linear
    /// solver and Jacobian that `options` name.
    pub fn new(problem: P, t0: f64, y0: &[f64], options: &Options) -> Result<Self, CvodeError> {
        let dim = problem.dim();
        let n_roots = problem.n_roots();
        // An empty state would hand CVODE (and the callbacks' slices) a null
        // data pointer.
        if dim == 0 {
            return Err(CvodeError::InvalidOption {
                name: "dim",
                rule: "must be at least 1 (a problem with no state has nothing to integrate)",
                value: "0".into(),
            });
        }
        options.validate(dim, n_roots)?;
        if y0.len() != dim {
            return Err(CvodeError::InvalidOption {
                name: "y0",
                rule: "must have one value per state component",
                value: format!("{} values for {dim} states", y0.len()),
            });
        }
        if let Some(i) = y0.iter().position(|v| !v.is_finite()) {
            return Err(CvodeError::InvalidOption {
                name: "y0",
                rule: "must be finite",
                value: format!("{} at index {i}", y0[i]),
            });
        }
        if !t0.is_finite() {
            return Err(CvodeError::InvalidOption {
                name: "t0",
                rule: "must be finite",
                value: t0.to_string(),
            });
        }

        let analytic =
            options.nonlinear == Nonlinear::Newton && options.jacobian == JacobianSource::Analytic;
        let jacobian = match (analytic, problem.jacobian_pattern()) {
            (false, _) => None,
            (true, Some(p)) => {
                if p.major_dim() != dim || p.minor_dim() != dim {
                    return Err(CvodeError::InvalidOption {
                        name: "jacobian_pattern",
                        rule: "must be square with one row and column per state",
                        value: format!("{} x {} for {dim} states", p.minor_dim(), p.major_dim()),
                    });
                }
                if let Some(i) = (0..dim).find(|&i| p.lane(i).binary_search(&i).is_err()) {
                    return Err(CvodeError::InvalidOption {
                        name: "jacobian_pattern",
                        rule: "must hold the whole diagonal",
                        value: format!("no entry ({i}, {i})"),
                    });
                }
                Some(JacobianData::new(
                    p,
                    options.linear_solver == LinearSolverKind::Klu,
                ))
            }
            (true, None) => {
                return Err(CvodeError::InvalidOption {
                    name: "jacobian",
                    rule: "analytic needs a problem with a Jacobian",
                    value: "analytic".into(),
                });
            }
        };

        let per_component = options.atol.resolve(problem.component_units())?;
        if let Some(v) = &per_component {
            if v.len() != dim {
                return Err(CvodeError::InvalidOption {
                    name: "atol",
                    rule: "needs one value per state component",
                    value: format!("{} values for {dim} states", v.len()),
                });
            }
        }

        let ctx = Context::new()?;
        let mut y = Vector::from_slice(&ctx, y0)?;
        y.enable_fused_ops()?;
        let dky = Vector::new(&ctx, dim)?;
        let (nonlin, matrix, linsol) = match options.nonlinear {
            Nonlinear::FixedPoint { anderson } => (
                Some(NonlinearSolver::fixed_point(&ctx, &y, anderson)?),
                None,
                None,
            ),
            Nonlinear::Newton => {
                let matrix = match &jacobian {
                    Some(j) if j.sparse => Matrix::sparse_csc(&ctx, dim, j.values.len())?,
                    _ => Matrix::dense(&ctx, dim)?,
                };
                let linsol = match options.linear_solver {
                    LinearSolverKind::Dense => LinearSolver::dense(&ctx, &y, &matrix)?,
                    LinearSolverKind::Klu => LinearSolver::klu(&ctx, &y, &matrix)?,
                };
                (None, Some(matrix), Some(linsol))
            }
        };
        let mem = CvodeMem::new(&ctx, options.method.lmm())?;
        let data = Pinned::new(UserData {
            problem,
            dim,
            n_roots,
            failure: None,
            messages: Default::default(),
            warnings: Vec::new(),
            jacobian,
        });
        let ud = data.as_ptr() as *mut c_void;
        let raw = mem.raw();
        let has_jacobian = data.get().jacobian.is_some();
        let mut this = Self {
            mem,
            _nonlin: nonlin,
            linsol,
            matrix,
            y,
            dky,
            _abstol: None,
            data,
            ctx,
            t: t0,
            reinits: 0,
            carried: Stats::default(),
            poisoned: false,
        };

        // SAFETY: `raw` is a live CVODE block; `ud` outlives it (drop order);
        // the handler only appends to the user data's message lists.
        unsafe {
            this.check(
                "CVodeSetErrHandlerFn",
                sys::CVodeSetErrHandlerFn(raw, Some(error_handler::<P>), ud),
            )?;
            this.check(
                "CVodeInit",
                sys::CVodeInit(raw, Some(rhs_trampoline::<P>), t0, this.y.raw()),
            )?;
            this.check("CVodeSetUserData", sys::CVodeSetUserData(raw, ud))?;
            match (&options.atol, per_component) {
                (AbsTol::Scalar(a), _) => this.check(
                    "CVodeSStolerances",
                    sys::CVodeSStolerances(raw, options.rtol, *a),
                )?,
                (_, Some(v)) => {
                    let abstol = Vector::from_slice(&this.ctx, &v)?;
                    this.check(
                        "CVodeSVtolerances",
                        sys::CVodeSVtolerances(raw, options.rtol, abstol.raw()),
                    )?;
                    this._abstol = Some(abstol);
                }
                (_, None) => unreachable!("resolve gives values for every non-scalar tolerance"),
            }
            if let (Some(ls), Some(m)) = (&this.linsol, &this.matrix) {
                this.check(
                    "CVodeSetLinearSolver",
                    sys::CVodeSetLinearSolver(raw, ls.raw(), m.raw()),
                )?;
                if has_jacobian {
                    this.check(
                        "CVodeSetJacFn",
                        sys::CVodeSetJacFn(raw, Some(jacobian_trampoline::<P>)),
                    )?;
                }
            }
            if let Some(nls) = &this._nonlin {
                this.check(
                    "CVodeSetNonlinearSolver",
                    sys::CVodeSetNonlinearSolver(raw, nls.raw()),
                )?;
            }
            this.check(
                "CVodeSetMaxNumSteps",
                sys::CVodeSetMaxNumSteps(raw, options.max_steps as c_long),
            )?;
            if let Some(h) = options.max_step {
                this.check("CVodeSetMaxStep", sys::CVodeSetMaxStep(raw, h))?;
            }
            if let Some(h) = options.init_step {
                this.check("CVodeSetInitStep", sys::CVodeSetInitStep(raw, h))?;
            }
            if let Some(d) = options.delta_gamma_max_lsetup {
                this.check(
                    "CVodeSetDeltaGammaMaxLSetup",
                    sys::CVodeSetDeltaGammaMaxLSetup(raw, d),
                )?;
            }
            if n_roots > 0 {
                this.check(
                    "CVodeRootInit",
                    sys::CVodeRootInit(raw, n_roots as c_int, Some(root_trampoline::<P>)),
                )?;
                if let Some(dirs) = &options.root_directions {
                    let mut dirs: Vec<c_int> = dirs.iter().map(|&d| d as c_int).collect();
                    this.check(
                        "CVodeSetRootDirection",
                        sys::CVodeSetRootDirection(raw, dirs.as_mut_ptr()),
                    )?;
                }
            }
        }
        Ok(this)
    }

    /// Integrates to `tout` (or to the next root or the stop time, if sooner).
    /// On return [`Self::state`] holds y at the returned time.
    pub fn advance(&mut self, tout: f64) -> Result<(f64, Status), CvodeError> {
        self.call(tout, sys::CV_NORMAL)
    }

    fn call(&mut self, tout: f64, mode: c_int) -> Result<(f64, Status), CvodeError> {
        if self.poisoned {
            return Err(CvodeError::Poisoned);
        }
        let mut tret = self.t;
        // SAFETY: all handles are live; CVODE calls back into the user data
        // only during this call.
        let code = unsafe { sys::CVode(self.mem.raw(), tout, self.y.raw(), &mut tret, mode) };
        if code < 0 {
            // CVODE leaves tret at the last time it reached.
            let t = self.current_time().unwrap_or(tret);
            return Err(self.failure("CVode", code, t));
        }
        self.t = tret;
        self.data.get_mut().messages.get_mut().clear();
        let status = match code {
            sys::CV_ROOT_RETURN => {
                let n = self.data.get().n_roots;
                let mut info = vec![0 as c_int; n];
                // SAFETY: `info` has one slot per root function.
                let c = unsafe { sys::CVodeGetRootInfo(self.mem.raw(), info.as_mut_ptr()) };
                if c < 0 {
                    return Err(self.failure("CVodeGetRootInfo", c, tret));
                }
                Status::Root(info)
            }
            sys::CV_TSTOP_RETURN => Status::Stop,
            _ => Status::Tout,
        };
        Ok((tret, status))
    }

    /// Takes one internal step toward `tout` (CVODE's CV_ONE_STEP mode), or
    /// stops at a root or the stop time within it. On return [`Self::state`]
    /// holds y at the returned time, and [`Self::dky`] is valid over the step.
    pub fn step(&mut self, tout: f64) -> Result<(f64, Status), CvodeError> {
        self.call(tout, sys::CV_ONE_STEP)
    }

    /// The order of the method on the last internal step: the highest
    /// derivative [`Self::dky`] gives.
    pub fn last_order(&self) -> Result<usize, CvodeError> {
        let mut q: c_int = 0;
        // SAFETY: live handle; `q` is a valid out pointer.
        let code = unsafe { sys::CVodeGetLastOrder(self.mem.raw(), &mut q) };
        self.check("CVodeGetLastOrder", code)?;
        Ok(q as usize)
    }

    /// Restarts the method at (t0, y0): needed wherever the right-hand side
    /// jumps, so that no history from before the jump is reused.
    pub fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<(), CvodeError> {
        if self.poisoned {
            return Err(CvodeError::Poisoned);
        }
        let dim = self.data.get().dim;
        if y0.len() != dim {
            return Err(CvodeError::InvalidOption {
                name: "y0",
                rule: "must have one value per state component",
                value: format!("{} values for {dim} states", y0.len()),
            });
        }
        // CVODE zeroes its counters on ReInit; keep what they held.
        self.carried = self.stats()?;
        self.y.as_mut_slice().copy_from_slice(y0);
        // SAFETY: live handles; y has the right length.
        let code = unsafe { sys::CVodeReInit(self.mem.raw(), t0, self.y.raw()) };
        self.check("CVodeReInit", code)?;
        self.t = t0;
        self.reinits += 1;
        Ok(())
    }

    /// Never step past `tstop` (CVODE's stop time; it stays set until changed).
    pub fn set_stop_time(&mut self, tstop: f64) -> Result<(), CvodeError> {
        // SAFETY: live handle.
        let code = unsafe { sys::CVodeSetStopTime(self.mem.raw(), tstop) };
        self.check("CVodeSetStopTime", code)
    }

    /// Changes the maximum step size.
    pub fn set_max_step(&mut self, hmax: f64) -> Result<(), CvodeError> {
        if !(hmax.is_finite() && hmax > 0.0) {
            return Err(CvodeError::InvalidOption {
                name: "max_step",
                rule: "must be finite and > 0",
                value: hmax.to_string(),
            });
        }
        // SAFETY: live handle.
        let code = unsafe { sys::CVodeSetMaxStep(self.mem.raw(), hmax) };
        self.check("CVodeSetMaxStep", code)
    }

    /// The k-th derivative of the interpolating polynomial at `t`, which must
    /// lie within the last internal step (dense output, `CVodeGetDky`).
    pub fn dky(&mut self, t: f64, k: u32) -> Result<&[f64], CvodeError> {
        // SAFETY: live handles; dky has the state's length.
        let code = unsafe { sys::CVodeGetDky(self.mem.raw(), t, k as c_int, self.dky.raw()) };
        self.check("CVodeGetDky", code)?;
        Ok(self.dky.as_slice())
    }

    /// The state at the last returned time.
    pub fn state(&self) -> &[f64] {
        self.y.as_slice()
    }

    /// The last returned time.
    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn problem(&self) -> &P {
        &self.data.get().problem
    }

    /// Mutable access to the problem between calls, e.g. to flip a switch at
    /// an event (follow it by [`Self::reinit`] if the right-hand side jumps).
    pub fn problem_mut(&mut self) -> &mut P {
        &mut self.data.get_mut().problem
    }

    /// Warnings CVODE issued so far (for example about t + h = t).
    pub fn warnings(&self) -> &[String] {
        &self.data.get().warnings
    }

    /// CVODE's work counters since creation, summed over ReInits.
    pub fn stats(&self) -> Result<Stats, CvodeError> {
        let raw = self.mem.raw();
        let get = |name: &'static str,
                   f: unsafe extern "C" fn(*mut c_void, *mut c_long) -> c_int| {
            let mut v: c_long = 0;
            // SAFETY: live handle; `v` is a valid out pointer.
            let code = unsafe { f(raw, &mut v) };
            self.check(name, code).map(|_| v as i64)
        };
        // The linear-solver counters exist only with a linear solver.
        let with_ls = |name, f| {
            if self.linsol.is_some() {
                get(name, f)
            } else {
                Ok(0)
            }
        };
        let current = Stats {
            steps: get("CVodeGetNumSteps", sys::CVodeGetNumSteps)?,
            rhs_evals: get("CVodeGetNumRhsEvals", sys::CVodeGetNumRhsEvals)?,
            rhs_evals_jacobian: with_ls("CVodeGetNumLinRhsEvals", sys::CVodeGetNumLinRhsEvals)?,
            jac_evals: with_ls("CVodeGetNumJacEvals", sys::CVodeGetNumJacEvals)?,
            lin_solv_setups: get("CVodeGetNumLinSolvSetups", sys::CVodeGetNumLinSolvSetups)?,
            err_test_fails: get("CVodeGetNumErrTestFails", sys::CVodeGetNumErrTestFails)?,
            nonlin_iters: get(
                "CVodeGetNumNonlinSolvIters",
                sys::CVodeGetNumNonlinSolvIters,
            )?,
            nonlin_conv_fails: get(
                "CVodeGetNumNonlinSolvConvFails",
                sys::CVodeGetNumNonlinSolvConvFails,
            )?,
            root_evals: get("CVodeGetNumGEvals", sys::CVodeGetNumGEvals)?,
            reinits: 0,
        };
        Ok(Stats {
            reinits: self.reinits,
            ..self.carried_plus(current)
        })
    }

    fn carried_plus(&self, current: Stats) -> Stats {
        let mut carried = self.carried;
        carried.reinits = 0;
        carried + current
    }

    /// CVODE's internal time t_n (the end of the last internal step, which
    /// may lie past the last returned time).
    pub fn internal_time(&self) -> Result<f64, CvodeError> {
        let mut t = 0.0;
        // SAFETY: live handle; `t` is a valid out pointer.
        let code = unsafe { sys::CVodeGetCurrentTime(self.mem.raw(), &mut t) };
        self.check("CVodeGetCurrentTime", code)?;
        Ok(t)
    }

    fn current_time(&self) -> Option<f64> {
        let mut t = 0.0;
        // SAFETY: live handle; `t` is a valid out pointer.
        let code = unsafe { sys::CVodeGetCurrentTime(self.mem.raw(), &mut t) };
        (code == sys::CV_SUCCESS).then_some(t)
    }

    fn check(&self, function: &'static str, code: c_int) -> Result<(), CvodeError> {
        if code < 0 {
            // Setup calls cannot be reached by a callback failure, so the
            // message list alone explains them.
            let messages = self.data.get().messages.take();
            return Err(CvodeError::Flag {
                function,
                flag: flag_name(code),
                code,
                t: self.t,
                messages,
            });
        }
        Ok(())
    }

    /// Builds the error for a failed solve: a callback's own failure wins over
    /// the flag it caused CVODE to return.
    fn failure(&mut self, function: &'static str, code: c_int, t: f64) -> CvodeError {
        let data = self.data.get_mut();
        let messages = data.messages.take();
        match data.failure.take() {
            Some(Failure::NonFinite { index, t, value }) => {
                CvodeError::NonFinite { index, t, value }
            }
            Some(Failure::Panic {
                callback,
                t,
                message,
            }) => {
                self.poisoned = true;
                CvodeError::CallbackPanic {
                    callback,
                    t,
                    message,
                }
            }
            None => CvodeError::Flag {
                function,
                flag: flag_name(code),
                code,
                t,
                messages,
            },
        }
    }
}

fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}

unsafe extern "C" fn rhs_trampoline<P: OdeProblem>(
    t: sys::realtype,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: user_data is the Pinned<UserData<P>> registered in `new`; CVODE
    // passes serial vectors of length `dim`.
    let data = unsafe { &mut *(user_data as *mut UserData<P>) };
    if data.failure.is_some() {
        return -1;
    }
    let n = data.dim;
    let (ys, yd) = unsafe {
        (
            std::slice::from_raw_parts(sys::N_VGetArrayPointer(y), n),
            std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(ydot), n),
        )
    };
    let problem = &mut data.problem;
    match catch_unwind(AssertUnwindSafe(|| problem.rhs(t, ys, yd))) {
        Ok(()) => match yd.iter().position(|v| !v.is_finite()) {
            None => 0,
            Some(index) => {
                data.failure = Some(Failure::NonFinite {
                    index,
                    t,
                    value: yd[index],
                });
                -1
            }
        },
        Err(payload) => {
            data.failure = Some(Failure::Panic {
                callback: "right-hand side",
                t,
                message: panic_message(payload),
            });
            -1
        }
    }
}

unsafe extern "C" fn root_trampoline<P: OdeProblem>(
    t: sys::realtype,
    y: sys::N_Vector,
    gout: *mut sys::realtype,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: as in rhs_trampoline; gout has n_roots slots.
    let data = unsafe { &mut *(user_data as *mut UserData<P>) };
    if data.failure.is_some() {
        return -1;
    }
    let (ys, g) = unsafe {
        (
            std::slice::from_raw_parts(sys::N_VGetArrayPointer(y), data.dim),
            std::slice::from_raw_parts_mut(gout, data.n_roots),
        )
    };
    let problem = &mut data.problem;
    match catch_unwind(AssertUnwindSafe(|| problem.roots(t, ys, g))) {
        Ok(()) => 0,
        Err(payload) => {
            data.failure = Some(Failure::Panic {
                callback: "root function",
                t,
                message: panic_message(payload),
            });
            -1
        }
    }
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn jacobian_trampoline<P: OdeProblem>(
    t: sys::realtype,
    y: sys::N_Vector,
    _fy: sys::N_Vector,
    matrix: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: as in rhs_trampoline; the matrix is the one created in `new`
    // (sparse with exactly the pattern's nnz, or dense dim × dim).
    let data = unsafe { &mut *(user_data as *mut UserData<P>) };
    if data.failure.is_some() {
        return -1;
    }
    let n = data.dim;
    let ys = unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(y), n) };
    let (problem, jac) = (
        &mut data.problem,
        data.jacobian
            .as_mut()
            .expect("registered only with a Jacobian"),
    );
    if let Err(payload) = catch_unwind(AssertUnwindSafe(|| {
        problem.jacobian(t, ys, &mut jac.values)
    })) {
        data.failure = Some(Failure::Panic {
            callback: "Jacobian",
            t,
            message: panic_message(payload),
        });
        return -1;
    }
    if let Some(k) = jac.values.iter().position(|v| !v.is_finite()) {
        // Point at the column (state) whose derivative is bad.
        let col = jac
            .col_ptr
            .iter()
            .rposition(|&p| p as usize <= k)
            .unwrap_or(0);
        data.failure = Some(Failure::NonFinite {
            index: col,
            t,
            value: jac.values[k],
        });
        return -1;
    }
    let nnz = jac.values.len();
    unsafe {
        if jac.sparse {
            // CVODE zeroes the whole sparse matrix, index arrays included,
            // before each call, so the pattern is written every time.
            std::slice::from_raw_parts_mut(sys::SUNSparseMatrix_IndexPointers(matrix), n + 1)
                .copy_from_slice(&jac.col_ptr);
            std::slice::from_raw_parts_mut(sys::SUNSparseMatrix_IndexValues(matrix), nnz)
                .copy_from_slice(&jac.row_idx);
            std::slice::from_raw_parts_mut(sys::SUNSparseMatrix_Data(matrix), nnz)
                .copy_from_slice(&jac.values);
        } else {
            // Dense storage is column-major.
            let dense = std::slice::from_raw_parts_mut(sys::SUNDenseMatrix_Data(matrix), n * n);
            dense.fill(0.0);
            for col in 0..n {
                for k in jac.col_ptr[col] as usize..jac.col_ptr[col + 1] as usize {
                    dense[col * n + jac.row_idx[k] as usize] = jac.values[k];
                }
            }
        }
    }
    0
}

unsafe extern "C" fn error_handler<P: OdeProblem>(
    error_code: c_int,
    module: *const c_char,
    function: *const c_char,
    msg: *mut c_char,
    user_data: *mut c_void,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: CVODE passes NUL-terminated strings.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    // SAFETY: eh_data is the same user-data block as for the callbacks.
    let data = unsafe { &mut *(user_data as *mut UserData<P>) };
    let line = format!("[{} {}] {}", text(module), text(function), text(msg));
    if error_code == sys::CV_WARNING {
        data.warnings.push(line);
    } else {
        data.messages.get_mut().push(line);
    }
}

/// The SUNDIALS version of the library actually linked, from its own call.
pub fn sundials_version() -> String {
    extern "C" {
        // Declared in sundials/sundials_version.h, which sundials-sys does not bind.
        fn SUNDIALSGetVersion(version: *mut c_char, len: c_int) -> c_int;
    }
    let mut buf = [0 as c_char; 64];
    // SAFETY: the buffer has the length passed; the call NUL-terminates it.
    let code = unsafe { SUNDIALSGetVersion(buf.as_mut_ptr(), buf.len() as c_int) };
    if code != 0 {
        return "unknown".to_string();
    }
    // SAFETY: NUL-terminated by SUNDIALSGetVersion.
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}
