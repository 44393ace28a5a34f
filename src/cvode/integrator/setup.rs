//! Setting an integrator up: checking the inputs, choosing the Jacobian,
//! the nonlinear and linear solvers, and handing CVODE every option.

use super::super::handles::diag;
use super::{
    c_int, c_long, c_void, error_handler, ewt_trampoline, jacobian_trampoline, rhs_trampoline,
    root_trampoline, sys, AbsTol, Context, CvodeError, CvodeMem, Integrator, JacobianData,
    JacobianSource, Linear, LinearSolver, Matrix, Nonlinear, NonlinearSolver, OdeProblem, Options,
    Pinned, Stats, UserData, Vector,
};

/// The solvers a setup uses: CVODE's fixed-point solver, or a matrix and a
/// linear solver for Newton's method.
type Solvers = (
    Option<NonlinearSolver>,
    Option<Matrix>,
    Option<LinearSolver>,
);

/// Refuses bad options, an empty state, a wrong-sized or non-finite start
/// and a non-finite start time.
fn check_start(
    dim: usize,
    n_roots: usize,
    t0: f64,
    y0: &[f64],
    options: &Options,
) -> Result<(), CvodeError> {
    if dim == 0 {
        return check_state(dim, t0, y0);
    }
    options.validate(dim, n_roots)?;
    check_state(dim, t0, y0)
}

/// Refuses root directions that are not one of −1, 0, +1 per root function
/// (`root_init` of both integrators).
pub(super) fn check_root_directions(d: &[i32], n_roots: usize) -> Result<(), CvodeError> {
    if d.len() != n_roots || d.iter().any(|v| v.abs() > 1) {
        return Err(CvodeError::InvalidOption {
            name: "root_directions",
            rule: "must give -1, 0 or 1 for each root function",
            value: format!("{d:?} for {n_roots} root functions"),
        });
    }
    Ok(())
}

/// Refuses an empty state, a wrong-sized or non-finite state and a
/// non-finite time (at a start or a restart).
pub(super) fn check_state(dim: usize, t0: f64, y0: &[f64]) -> Result<(), CvodeError> {
    // An empty state would hand the solver (and the callbacks' slices) a
    // null data pointer.
    if dim == 0 {
        return Err(CvodeError::InvalidOption {
            name: "dim",
            rule: "must be at least 1 (a problem with no state has nothing to integrate)",
            value: "0".into(),
        });
    }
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
    Ok(())
}

/// The analytic Jacobian's storage when `options` ask for it, after
/// checking the problem's pattern.
fn jacobian_data<P: OdeProblem>(
    problem: &P,
    dim: usize,
    options: &Options,
) -> Result<Option<JacobianData>, CvodeError> {
    let linear = options.nonlinear.linear();
    if let Some(l) = linear {
        check_jacobian_source(l)?;
    }
    let analytic = linear.is_some_and(|l| l.jacobian() == JacobianSource::Analytic);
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
            Some(JacobianData::new(p, linear == Some(Linear::Klu)))
        }
        (true, None) => {
            return Err(CvodeError::InvalidOption {
                name: "jacobian",
                rule: "analytic needs a problem with a Jacobian",
                value: "analytic".into(),
            });
        }
    };

    Ok(jacobian)
}

/// Refuses a Jacobian source the linear solver cannot take.
fn check_jacobian_source(linear: Linear) -> Result<(), CvodeError> {
    let refuse = |rule| {
        Err(CvodeError::InvalidOption {
            name: "jacobian",
            rule,
            value: format!("{linear:?}"),
        })
    };
    match linear {
        Linear::Band {
            jacobian: JacobianSource::Analytic,
            ..
        } => refuse("the band solver takes difference quotients or the problem's matrix Jacobian"),
        _ => Ok(()),
    }
}

/// The absolute tolerance per component, if not one scalar.
fn per_component_atol<P: OdeProblem>(
    problem: &P,
    dim: usize,
    options: &Options,
) -> Result<Option<Vec<f64>>, CvodeError> {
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

    Ok(per_component)
}

fn solvers(
    ctx: &Context,
    y: &Vector,
    dim: usize,
    jacobian: &Option<JacobianData>,
    options: &Options,
) -> Result<Solvers, CvodeError> {
    let (nonlin, matrix, linsol) = match options.nonlinear {
        Nonlinear::FixedPoint { anderson } => (
            Some(NonlinearSolver::fixed_point(ctx, y, anderson)?),
            None,
            None,
        ),
        Nonlinear::Newton(linear) => {
            let matrix = match (&jacobian, linear) {
                // CVDiag lives inside CVODE's memory: no matrix, no solver.
                (_, Linear::Diagonal) => return Ok((None, None, None)),
                (_, Linear::Band { upper, lower, .. }) => Matrix::band(ctx, dim, upper, lower)?,
                (Some(j), _) if j.sparse => Matrix::sparse_csc(ctx, dim, j.values.len())?,
                _ => Matrix::dense(ctx, dim)?,
            };
            let linsol = match linear {
                Linear::Dense { .. } => LinearSolver::dense(ctx, y, &matrix)?,
                Linear::Band { .. } => LinearSolver::band(ctx, y, &matrix)?,
                Linear::Klu => LinearSolver::klu(ctx, y, &matrix)?,
                Linear::Diagonal => unreachable!("returned above"),
            };
            (None, Some(matrix), Some(linsol))
        }
    };
    Ok((nonlin, matrix, linsol))
}

impl<P: OdeProblem> Integrator<P> {
    /// Sets up CVODE at (t0, y0) with the method, nonlinear solver, linear
    /// solver and Jacobian that `options` name.
    pub fn new(problem: P, t0: f64, y0: &[f64], options: &Options) -> Result<Self, CvodeError> {
        let dim = problem.dim();
        let n_roots = problem.n_roots();
        check_start(dim, n_roots, t0, y0, options)?;
        let jacobian = jacobian_data(&problem, dim, options)?;
        let per_component = per_component_atol(&problem, dim, options)?;
        let ctx = Context::new()?;
        let y = Vector::from_slice(&ctx, y0)?;
        let dky = Vector::new(&ctx, dim)?;
        let (nonlin, matrix, linsol) = solvers(&ctx, &y, dim, &jacobian, options)?;
        let mem = CvodeMem::new(&ctx, options.method.lmm())?;
        let data = Pinned::new(UserData {
            problem,
            dim,
            n_roots,
            failure: None,
            messages: Default::default(),
            warnings: Default::default(),
            jacobian,
        });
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
            diagonal: options.nonlinear.linear() == Some(Linear::Diagonal),
        };

        this.configure(t0, options, per_component)?;
        this.configure_solvers(options, n_roots)?;
        Ok(this)
    }

    /// The error handler, the right-hand side, the user data and the
    /// tolerances.
    fn configure(
        &mut self,
        t0: f64,
        options: &Options,
        per_component: Option<Vec<f64>>,
    ) -> Result<(), CvodeError> {
        let this = self;
        let raw = this.mem.raw();
        let ud = this.data.as_ptr() as *mut c_void;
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
            if options.user_weights {
                return this.check(
                    "CVodeWFtolerances",
                    sys::CVodeWFtolerances(raw, Some(ewt_trampoline::<P>)),
                );
            }
            this._abstol = set_tolerances(
                &this.ctx,
                raw,
                (options.rtol, &options.atol, per_component),
                ("CVodeSStolerances", sys::CVodeSStolerances),
                ("CVodeSVtolerances", sys::CVodeSVtolerances),
                |name, code| this.check(name, code),
            )?;
        }
        Ok(())
    }

    /// The linear and nonlinear solvers, the step limits and the roots.
    fn configure_solvers(&mut self, options: &Options, n_roots: usize) -> Result<(), CvodeError> {
        let this = self;
        let raw = this.mem.raw();
        let linear = options.nonlinear.linear();
        let has_jacobian = this.data.get().jacobian.is_some()
            || linear.is_some_and(|l| l.jacobian() == JacobianSource::Matrix);
        // SAFETY: `raw` is a live CVODE block owning none of the solvers,
        // matrices or arrays handed to it here, which `this` keeps alive
        // at least as long.
        unsafe {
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
            if linear == Some(Linear::Diagonal) {
                this.check("CVDiag", diag::CVDiag(raw))?;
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
        }
        if n_roots > 0 {
            this.init_roots(n_roots, options.root_directions.as_deref())?;
        }
        Ok(())
    }

    /// CVodeRootInit with `n` root functions, then their directions.
    pub(super) fn init_roots(&mut self, n: usize, dirs: Option<&[i32]>) -> Result<(), CvodeError> {
        let raw = self.mem.raw();
        let f = (n > 0).then_some(root_trampoline::<P> as _);
        // SAFETY: live CVODE block; the trampoline reads n slots, the
        // number the user data now holds.
        self.check("CVodeRootInit", unsafe {
            sys::CVodeRootInit(raw, n as c_int, f)
        })?;
        self.data.get_mut().n_roots = n;
        if let Some(dirs) = dirs {
            let mut dirs: Vec<c_int> = dirs.iter().map(|&d| d as c_int).collect();
            // SAFETY: one direction per root function, as checked.
            self.check("CVodeSetRootDirection", unsafe {
                sys::CVodeSetRootDirection(raw, dirs.as_mut_ptr())
            })?;
        }
        Ok(())
    }
}

/// A solver's call taking (memory, rtol, scalar atol).
pub(super) type ScalarTolerances = unsafe extern "C" fn(*mut c_void, f64, f64) -> c_int;
/// A solver's call taking (memory, rtol, atol per component).
pub(super) type VectorTolerances = unsafe extern "C" fn(*mut c_void, f64, sys::N_Vector) -> c_int;

/// Hands (rtol, atol, atol resolved per component) to the solver at `raw`
/// through its scalar or its vector call (CVODE's or ERKStep's); returns
/// the vector of per-component values, which must live as long as the
/// solver does.
///
/// # Safety
/// `raw` is a live memory block of the solver the two calls belong to.
pub(super) unsafe fn set_tolerances(
    ctx: &Context,
    raw: *mut c_void,
    (rtol, atol, per_component): (f64, &AbsTol, Option<Vec<f64>>),
    scalar: (&'static str, ScalarTolerances),
    vector: (&'static str, VectorTolerances),
    check: impl Fn(&'static str, c_int) -> Result<(), CvodeError>,
) -> Result<Option<Vector>, CvodeError> {
    match (atol, per_component) {
        // SAFETY: as the caller promises.
        (AbsTol::Scalar(a), _) => {
            check(scalar.0, unsafe { (scalar.1)(raw, rtol, *a) }).map(|_| None)
        }
        (_, Some(v)) => {
            let abstol = Vector::from_slice(ctx, &v)?;
            // SAFETY: as the caller promises; the vector is returned to be kept.
            check(vector.0, unsafe { (vector.1)(raw, rtol, abstol.raw()) })?;
            Ok(Some(abstol))
        }
        (_, None) => unreachable!("resolve gives values for every non-scalar tolerance"),
    }
}
