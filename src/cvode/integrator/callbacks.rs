//! The C callbacks CVODE calls: right-hand side, roots, Jacobian and error handler, each catching panics and recording failures in the user data.

use super::{
    c_char, c_int, c_void, catch_unwind, sys, AssertUnwindSafe, CStr, Failure, OdeProblem,
    UserData, MAX_WARNINGS,
};

pub(super) fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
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
pub(super) unsafe extern "C" fn jacobian_trampoline<P: OdeProblem>(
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
