//! The C callbacks the solvers call: right-hand side, roots, Jacobian,
//! error weights and error handler, each catching panics and recording
//! failures in the user data.

use super::{
    c_char, c_int, c_void, catch_unwind, sys, AssertUnwindSafe, CStr, Failure, OdeProblem,
    UserData, MAX_WARNINGS,
};
use crate::cvode::problem::{BandMatrix, CallbackError, CallbackResult, JacobianMatrix};

pub(super) fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}

/// What a callback's call came to, as SUNDIALS' return code: 0, 1 for a
/// recoverable failure (where the solver can retry), −1 after recording
/// the failure in `data`.
fn outcome<P>(
    data: &mut UserData<P>,
    callback: &'static str,
    t: f64,
    called: std::thread::Result<CallbackResult>,
    retry: bool,
) -> c_int {
    let message = match called {
        Ok(Ok(())) => return 0,
        Ok(Err(CallbackError::Recoverable)) if retry => return 1,
        Ok(Err(CallbackError::Recoverable)) => {
            "asked for a smaller step, which the solver cannot retry for this callback".into()
        }
        Ok(Err(CallbackError::Failed(message))) => message,
        Err(payload) => {
            data.failure = Some(Failure::Panic {
                callback,
                t,
                message: panic_message(payload),
            });
            return -1;
        }
    };
    data.failure = Some(Failure::Callback {
        callback,
        t,
        message,
    });
    -1
}

/// The first non-finite value of `v`, recorded as the failure of `data`.
fn non_finite<P>(data: &mut UserData<P>, v: &[f64], t: f64) -> Option<c_int> {
    let index = v.iter().position(|x| !x.is_finite())?;
    data.failure = Some(Failure::NonFinite {
        index,
        t,
        value: v[index],
    });
    Some(-1)
}

/// The state `y` and an output vector `out` of a callback, both serial
/// vectors of the problem's `n` components.
///
/// # Safety
/// Both are live serial vectors of length `n`, and `out` is not `y`.
unsafe fn in_and_out<'a>(
    y: sys::N_Vector,
    out: sys::N_Vector,
    n: usize,
) -> (&'a [f64], &'a mut [f64]) {
    unsafe {
        (
            std::slice::from_raw_parts(sys::N_VGetArrayPointer(y), n),
            std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(out), n),
        )
    }
}

pub(super) unsafe extern "C" fn rhs_trampoline<P: OdeProblem>(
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
    let (ys, yd) = unsafe { in_and_out(y, ydot, data.dim) };
    let problem = &mut data.problem;
    let called = catch_unwind(AssertUnwindSafe(|| problem.rhs(t, ys, yd)));
    match outcome(data, "right-hand side", t, called, true) {
        0 => non_finite(data, yd, t).unwrap_or(0),
        code => code,
    }
}

pub(super) unsafe extern "C" fn root_trampoline<P: OdeProblem>(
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
    let called = catch_unwind(AssertUnwindSafe(|| problem.roots(t, ys, g)));
    outcome(data, "root function", t, called, false)
}

pub(super) unsafe extern "C" fn ewt_trampoline<P: OdeProblem>(
    y: sys::N_Vector,
    w: sys::N_Vector,
    user_data: *mut c_void,
) -> c_int {
    // SAFETY: as in rhs_trampoline.
    let data = unsafe { &mut *(user_data as *mut UserData<P>) };
    if data.failure.is_some() {
        return -1;
    }
    let (ys, ws) = unsafe { in_and_out(y, w, data.dim) };
    let problem = &mut data.problem;
    let called = catch_unwind(AssertUnwindSafe(|| problem.error_weights(ys, ws)));
    match outcome(data, "error weights", f64::NAN, called, false) {
        0 => non_finite(data, ws, f64::NAN).unwrap_or(0),
        code => code,
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) unsafe extern "C" fn jacobian_trampoline<P: OdeProblem>(
    t: sys::realtype,
    y: sys::N_Vector,
    fy: sys::N_Vector,
    matrix: sys::SUNMatrix,
    user_data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: as in rhs_trampoline; the matrix is the one created in `new`
    // (sparse with exactly the pattern's nnz, dense dim × dim, or band).
    let data = unsafe { &mut *(user_data as *mut UserData<P>) };
    if data.failure.is_some() {
        return -1;
    }
    let n = data.dim;
    let ys = unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(y), n) };
    if data.jacobian.is_none() {
        let fys = unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(fy), n) };
        // SAFETY: the matrix is CVODE's own, zeroed, of the state's size.
        return unsafe { matrix_jacobian(data, t, ys, fys, matrix) };
    }
    let (problem, jac) = (
        &mut data.problem,
        data.jacobian.as_mut().expect("checked above"),
    );
    let called = catch_unwind(AssertUnwindSafe(|| {
        problem.jacobian(t, ys, &mut jac.values)
    }));
    let code = outcome(data, "Jacobian", t, called, true);
    if code != 0 {
        return code;
    }
    let jac = data.jacobian.as_ref().expect("checked above");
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
    // SAFETY: as above.
    unsafe { jac.write(matrix, n) };
    0
}

/// The problem's own dense or band Jacobian, written into `matrix`.
///
/// # Safety
/// `matrix` is the dense or band SUNMatrix of the linear solver, n × n.
unsafe fn matrix_jacobian<P: OdeProblem>(
    data: &mut UserData<P>,
    t: f64,
    ys: &[f64],
    fys: &[f64],
    matrix: sys::SUNMatrix,
) -> c_int {
    let n = data.dim;
    // SAFETY: the data arrays of CVODE's band or dense matrix, of these
    // lengths; the view given to the problem is the only reference to them
    // until it returns.
    let (data_ptr, len, band) = unsafe {
        if sys::SUNMatGetID(matrix) == sys::SUNMatrix_ID_SUNMATRIX_BAND {
            let ldim = sys::SUNBandMatrix_LDim(matrix) as usize;
            let sizes = (
                sys::SUNBandMatrix_UpperBandwidth(matrix) as usize,
                sys::SUNBandMatrix_LowerBandwidth(matrix) as usize,
                sys::SUNBandMatrix_StoredUpperBandwidth(matrix) as usize,
                ldim,
            );
            (sys::SUNBandMatrix_Data(matrix), ldim * n, Some(sizes))
        } else {
            (sys::SUNDenseMatrix_Data(matrix), n * n, None)
        }
    };
    let view = unsafe { std::slice::from_raw_parts_mut(data_ptr, len) };
    let jac = match band {
        Some(sizes) => JacobianMatrix::Band(BandMatrix::from_raw(view, n, sizes)),
        None => JacobianMatrix::Dense(nalgebra::DMatrixViewMut::from_slice(view, n, n)),
    };
    let problem = &mut data.problem;
    let called = catch_unwind(AssertUnwindSafe(|| {
        problem.matrix_jacobian(t, ys, fys, jac)
    }));
    match outcome(data, "Jacobian", t, called, true) {
        0 => {
            // SAFETY: as above; the problem's view is gone.
            let values = unsafe { std::slice::from_raw_parts(data_ptr, len) };
            match non_finite(data, values, t) {
                None => 0,
                Some(code) => {
                    // A matrix slot, not a state: name its column.
                    if let Some(Failure::NonFinite { index, .. }) = &mut data.failure {
                        *index /= len / n;
                    }
                    code
                }
            }
        }
        code => code,
    }
}

pub(super) unsafe extern "C" fn error_handler<P: OdeProblem>(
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
    // CVODE may call this handler from inside a call that the wrapper made
    // while it holds a reference to the block, so only a shared reference
    // is formed here, and the two logs are RefCells; one already borrowed
    // (which the wrapper never leaves so across a call) drops the line
    // rather than panic across the C boundary.
    let data = unsafe { &*(user_data as *const UserData<P>) };
    let line = format!("[{} {}] {}", text(module), text(function), text(msg));
    if error_code == sys::CV_WARNING {
        if let Ok(mut w) = data.warnings.try_borrow_mut() {
            w.count += 1;
            if w.first.len() < MAX_WARNINGS {
                w.first.push(line);
            }
        }
    } else if let Ok(mut m) = data.messages.try_borrow_mut() {
        m.push(line);
    }
}
