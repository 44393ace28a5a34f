//! The safe CVODE integrator.

use std::ffi::CStr;
use std::os::raw::{c_char, c_int, c_long, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use sundials_sys as sys;

use super::error::{flag_name, CvodeError};
use super::handles::{
    diag, Context, CvodeMem, LinearSolver, Matrix, NonlinearSolver, Pinned, Vector,
};
use super::problem::{OdeProblem, SparsityPattern};

mod counters;
mod options;
mod setup;
pub use options::{
    AbsTol, JacobianSource, Linear, LinearSolverKind, Method, Nonlinear, Options, Stats, Status,
};

mod callbacks;
use callbacks::{
    error_handler, ewt_trampoline, jacobian_trampoline, rhs_trampoline, root_trampoline,
};
mod erk;
pub use erk::{Erk, ErkOptions, ErkStepStats, ERK_ORDERS};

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
    /// The callback returned [`CallbackError::Failed`] (or a recoverable
    /// failure the solver cannot retry).
    Callback {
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
    /// CVODE's warnings (error code CV_WARNING), kept for the caller: the
    /// first [`crate::cvode::MAX_WARNINGS`] and their number. A RefCell, as `messages`:
    /// the error handler only ever forms a shared reference to this block.
    warnings: std::cell::RefCell<Warnings>,
    /// Set when the analytic Jacobian is used.
    jacobian: Option<JacobianData>,
}

impl<P> UserData<P> {
    /// The solver's warnings: the first [`crate::cvode::MAX_WARNINGS`] and their number.
    fn warnings(&self) -> (Vec<String>, usize) {
        let w = self.warnings.borrow();
        (w.first.clone(), w.count)
    }

    /// An error for a call that returned `code` < 0 (`flag` its name), or
    /// nothing. Setup calls cannot be reached by a callback failure, so
    /// the solver's message list alone explains them.
    fn check(
        &self,
        function: &'static str,
        flag: &'static str,
        code: c_int,
        t: f64,
    ) -> Result<(), CvodeError> {
        if code < 0 {
            return Err(CvodeError::Flag {
                function,
                flag,
                code,
                t,
                messages: self.messages.take(),
            });
        }
        Ok(())
    }
}

/// Workspace lengths in words ([`Integrator::workspace`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Workspace {
    pub real: i64,
    pub integer: i64,
    pub linear_real: i64,
    pub linear_integer: i64,
}

/// How many of CVODE's warnings an integrator keeps (a run stuck at t + h
/// = t can issue one per step); the rest are counted.
pub const MAX_WARNINGS: usize = 100;

/// CVODE's warnings: the first [`crate::cvode::MAX_WARNINGS`] and how many there were.
#[derive(Debug, Default)]
struct Warnings {
    first: Vec<String>,
    count: usize,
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
    /// Writes the values into CVODE's matrix: sparse on the pattern, or
    /// scattered into the dense one.
    ///
    /// # Safety
    /// `matrix` is the solver's matrix this data was made for, n × n.
    unsafe fn write(&self, matrix: sys::SUNMatrix, n: usize) {
        let nnz = self.values.len();
        unsafe {
            if self.sparse {
                // CVODE zeroes the whole sparse matrix, index arrays included,
                // before each call, so the pattern is written every time.
                std::slice::from_raw_parts_mut(sys::SUNSparseMatrix_IndexPointers(matrix), n + 1)
                    .copy_from_slice(&self.col_ptr);
                std::slice::from_raw_parts_mut(sys::SUNSparseMatrix_IndexValues(matrix), nnz)
                    .copy_from_slice(&self.row_idx);
                std::slice::from_raw_parts_mut(sys::SUNSparseMatrix_Data(matrix), nnz)
                    .copy_from_slice(&self.values);
            } else {
                // Dense storage is column-major.
                let dense = std::slice::from_raw_parts_mut(sys::SUNDenseMatrix_Data(matrix), n * n);
                dense.fill(0.0);
                for col in 0..n {
                    for k in self.col_ptr[col] as usize..self.col_ptr[col + 1] as usize {
                        dense[col * n + self.row_idx[k] as usize] = self.values[k];
                    }
                }
            }
        }
    }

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
    /// CVDiag is the linear solver.
    diagonal: bool,
}

impl<P: OdeProblem> Integrator<P> {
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

    /// Reads the problem's [`OdeProblem::n_roots`] again and hands CVODE
    /// that many root functions (none disables root finding), found in
    /// `directions` (per root function: +1 rising only, −1 falling only,
    /// 0 both; `None`: both). For root functions that change during a run.
    pub fn root_init(&mut self, directions: Option<&[i32]>) -> Result<(), CvodeError> {
        if self.poisoned {
            return Err(CvodeError::Poisoned);
        }
        let n = self.data.get().problem.n_roots();
        if let Some(d) = directions {
            setup::check_root_directions(d, n)?;
        }
        self.init_roots(n, directions)
    }

    /// Never step past `tstop`. CVODE drops a stop time once it returns
    /// there (CV_TSTOP_RETURN), so a caller that stops at several times sets
    /// each one anew.
    pub fn set_stop_time(&mut self, tstop: f64) -> Result<(), CvodeError> {
        // SAFETY: live handle.
        let code = unsafe { sys::CVodeSetStopTime(self.mem.raw(), tstop) };
        self.check("CVodeSetStopTime", code)
    }

    /// The first step after the next restart \[the time unit\]; 0 lets CVODE
    /// estimate it, as it does by default.
    pub fn set_init_step(&mut self, h: f64) -> Result<(), CvodeError> {
        // SAFETY: live handle.
        let code = unsafe { sys::CVodeSetInitStep(self.mem.raw(), h) };
        self.check("CVodeSetInitStep", code)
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

    /// Warnings CVODE issued so far (for example about t + h = t): the
    /// first [`crate::cvode::MAX_WARNINGS`], and how many there were in all.
    pub fn warnings(&self) -> (Vec<String>, usize) {
        self.data.get().warnings()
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
        self.data
            .get()
            .check(function, flag_name(code), code, self.t)
    }

    /// Builds the error for a failed solve: a callback's own failure wins over
    /// the flag it caused CVODE to return.
    fn failure(&mut self, function: &'static str, code: c_int, t: f64) -> CvodeError {
        let (error, poisoned) =
            solve_failure(self.data.get_mut(), function, flag_name(code), code, t);
        self.poisoned |= poisoned;
        error
    }
}

/// The error for a failed solve, from the user data a callback left its
/// failure in (which wins over the flag it caused the solver to return),
/// and whether the problem is now unusable (a callback panicked).
fn solve_failure<P>(
    data: &mut UserData<P>,
    function: &'static str,
    flag: &'static str,
    code: c_int,
    t: f64,
) -> (CvodeError, bool) {
    let messages = data.messages.take();
    match data.failure.take() {
        Some(Failure::NonFinite { index, t, value }) => {
            (CvodeError::NonFinite { index, t, value }, false)
        }
        Some(Failure::Panic {
            callback,
            t,
            message,
        }) => (
            CvodeError::CallbackPanic {
                callback,
                t,
                message,
            },
            true,
        ),
        Some(Failure::Callback {
            callback,
            t,
            message,
        }) => (
            CvodeError::CallbackFailed {
                callback,
                t,
                message,
            },
            false,
        ),
        None => (
            CvodeError::Flag {
                function,
                flag,
                code,
                t,
                messages,
            },
            false,
        ),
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
