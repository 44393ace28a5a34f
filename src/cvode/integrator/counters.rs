//! What an integrator reports besides its state: CVODE's work counters
//! (summed over ReInits), the last step, the workspace lengths, and where
//! the local error is largest.

use super::{
    c_int, c_long, c_void, diag, sys, CvodeError, Integrator, OdeProblem, Stats, Vector, Workspace,
};

impl<P: OdeProblem> Integrator<P> {
    /// The step size of the last internal step (`CVodeGetLastStep`).
    pub fn last_step(&self) -> Result<f64, CvodeError> {
        let mut h = 0.0;
        // SAFETY: live handle; `h` is a valid out pointer.
        let code = unsafe { sys::CVodeGetLastStep(self.mem.raw(), &mut h) };
        self.check("CVodeGetLastStep", code)?;
        Ok(h)
    }

    /// The real and integer workspace lengths of CVODE
    /// (`CVodeGetWorkSpace`) and of its linear solver (`CVodeGetLinWorkSpace`,
    /// or `CVDiagGetWorkSpace`; zero without one), in words.
    // c_long is i64 here but i32 on other targets: the casts stay.
    #[allow(clippy::unnecessary_cast)]
    pub fn workspace(&self) -> Result<Workspace, CvodeError> {
        let raw = self.mem.raw();
        let (mut rw, mut iw, mut lrw, mut liw): (c_long, c_long, c_long, c_long) = (0, 0, 0, 0);
        // SAFETY: live handle; valid out pointers.
        let code = unsafe { sys::CVodeGetWorkSpace(raw, &mut rw, &mut iw) };
        self.check("CVodeGetWorkSpace", code)?;
        if self.diagonal {
            // SAFETY: as above; CVDiag is attached.
            let code = unsafe { diag::CVDiagGetWorkSpace(raw, &mut lrw, &mut liw) };
            self.check("CVDiagGetWorkSpace", code)?;
        } else if self.linsol.is_some() {
            // SAFETY: as above; a linear solver is attached.
            let code = unsafe { sys::CVodeGetLinWorkSpace(raw, &mut lrw, &mut liw) };
            self.check("CVodeGetLinWorkSpace", code)?;
        }
        Ok(Workspace {
            real: rw as i64,
            integer: iw as i64,
            linear_real: lrw as i64,
            linear_integer: liw as i64,
        })
    }

    /// The component whose estimated local error of the last step, weighted
    /// as the error test weighs it (`CVodeGetEstLocalErrors` times
    /// `CVodeGetErrWeights`), is the largest: where a problem that creeps
    /// at tiny steps is hardest.
    pub fn largest_weighted_error(&mut self) -> Result<usize, CvodeError> {
        let n = self.y.as_slice().len();
        let errors = Vector::new(&self.ctx, n)?;
        let weights = Vector::new(&self.ctx, n)?;
        // SAFETY: live handles; both vectors have the state's length.
        let code = unsafe { sys::CVodeGetEstLocalErrors(self.mem.raw(), errors.raw()) };
        self.check("CVodeGetEstLocalErrors", code)?;
        // SAFETY: as above.
        let code = unsafe { sys::CVodeGetErrWeights(self.mem.raw(), weights.raw()) };
        self.check("CVodeGetErrWeights", code)?;
        let weighted = |i: usize| (errors.as_slice()[i] * weights.as_slice()[i]).abs();
        Ok((0..n)
            .max_by(|&a, &b| weighted(a).total_cmp(&weighted(b)))
            .unwrap_or(0))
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
        // The linear-solver counters exist only with a linear solver;
        // CVDiag has its own, and forms its Jacobian at every setup.
        let with_ls = |name, f| {
            if self.linsol.is_some() {
                get(name, f)
            } else {
                Ok(0)
            }
        };
        let setups = get("CVodeGetNumLinSolvSetups", sys::CVodeGetNumLinSolvSetups)?;
        let (jac_evals, rhs_evals_jacobian) = if self.diagonal {
            let rhs = get("CVDiagGetNumRhsEvals", diag::CVDiagGetNumRhsEvals)?;
            (setups, rhs)
        } else {
            (
                with_ls("CVodeGetNumJacEvals", sys::CVodeGetNumJacEvals)?,
                with_ls("CVodeGetNumLinRhsEvals", sys::CVodeGetNumLinRhsEvals)?,
            )
        };
        let current = Stats {
            steps: get("CVodeGetNumSteps", sys::CVodeGetNumSteps)?,
            rhs_evals: get("CVodeGetNumRhsEvals", sys::CVodeGetNumRhsEvals)?,
            rhs_evals_jacobian,
            jac_evals,
            lin_solv_setups: setups,
            err_test_fails: get("CVodeGetNumErrTestFails", sys::CVodeGetNumErrTestFails)?,
            nonlin_iters: get(
                "CVodeGetNumNonlinSolvIters",
                sys::CVodeGetNumNonlinSolvIters,
            )?,
            nonlin_conv_fails: get(
                "CVodeGetNumNonlinSolvConvFails",
                sys::CVodeGetNumNonlinSolvConvFails,
            )?,
            step_solve_fails: get("CVodeGetNumStepSolveFails", sys::CVodeGetNumStepSolveFails)?,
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
}
