//! ERKStep's work counters (kept across resets) and its step statistics.

use std::os::raw::{c_int, c_long, c_void};

use super::{ffi, CvodeError, Erk, ErkStepStats, OdeProblem, Stats};

impl<P: OdeProblem> Erk<P> {
    /// ERKStep's step counters and sizes as `ERKStepPrintAllStats` prints
    /// them (since the last reset, as ARKODE keeps them).
    // c_long is i64 here but i32 on other targets: the casts stay.
    #[allow(clippy::unnecessary_cast)]
    pub fn step_stats(&self) -> Result<ErkStepStats, CvodeError> {
        let raw = self.mem.0.as_ptr();
        let real = |name, f: unsafe extern "C" fn(*mut c_void, *mut f64) -> c_int| {
            let mut v = 0.0;
            // SAFETY: live handle; `v` is a valid out pointer.
            let code = unsafe { f(raw, &mut v) };
            self.check(name, code).map(|_| v)
        };
        let stats = self.stats()?;
        Ok(ErkStepStats {
            current_time: self.internal_time()?,
            steps: self.counter("ERKStepGetNumSteps", ffi::ERKStepGetNumSteps)?,
            attempts: self.counter("ERKStepGetNumStepAttempts", ffi::ERKStepGetNumStepAttempts)?,
            stability_limited: self.counter("ERKStepGetNumExpSteps", ffi::ERKStepGetNumExpSteps)?,
            accuracy_limited: self.counter("ERKStepGetNumAccSteps", ffi::ERKStepGetNumAccSteps)?,
            err_test_fails: stats.err_test_fails,
            constraint_fails: self
                .counter("ERKStepGetNumConstrFails", ffi::ERKStepGetNumConstrFails)?,
            initial_step: real("ERKStepGetActualInitStep", ffi::ERKStepGetActualInitStep)?,
            last_step: real("ERKStepGetLastStep", ffi::ERKStepGetLastStep)?,
            current_step: real("ERKStepGetCurrentStep", ffi::ERKStepGetCurrentStep)?,
            rhs_evals: stats.rhs_evals,
        })
    }

    /// ERKStep's work counters since creation (kept across resets); the
    /// fields an explicit method has no use for are 0.
    // c_long is i64 here but i32 on other targets: the casts stay.
    #[allow(clippy::unnecessary_cast)]
    pub fn stats(&self) -> Result<Stats, CvodeError> {
        let raw = self.mem.0.as_ptr();
        let (mut exp, mut acc, mut attempts, mut rhs, mut fails): (
            c_long,
            c_long,
            c_long,
            c_long,
            c_long,
        ) = (0, 0, 0, 0, 0);
        // SAFETY: live handle; valid out pointers.
        let code = unsafe {
            ffi::ERKStepGetTimestepperStats(
                raw,
                &mut exp,
                &mut acc,
                &mut attempts,
                &mut rhs,
                &mut fails,
            )
        };
        self.check("ERKStepGetTimestepperStats", code)?;
        Ok(Stats {
            steps: self.counter("ERKStepGetNumSteps", ffi::ERKStepGetNumSteps)?,
            rhs_evals: rhs as i64,
            err_test_fails: fails as i64,
            root_evals: self.root_evals_earlier + self.root_counter()? - self.root_evals_stale,
            reinits: self.resets,
            ..Stats::default()
        })
    }

    /// ARKODE's root-function evaluation counter as it stands (0 without
    /// root functions: ARKODE has no root block then).
    pub(super) fn root_counter(&self) -> Result<i64, CvodeError> {
        match self.data.get().n_roots {
            0 => Ok(0),
            _ => self.counter("ERKStepGetNumGEvals", ffi::ERKStepGetNumGEvals),
        }
    }

    /// One of ERKStep's counters, read by its getter `f`.
    // c_long is i64 here but i32 on other targets: the cast stays.
    #[allow(clippy::unnecessary_cast)]
    pub(super) fn counter(
        &self,
        name: &'static str,
        f: unsafe extern "C" fn(*mut c_void, *mut c_long) -> c_int,
    ) -> Result<i64, CvodeError> {
        let mut v: c_long = 0;
        // SAFETY: live handle; `v` is a valid out pointer.
        let code = unsafe { f(self.mem.0.as_ptr(), &mut v) };
        self.check(name, code).map(|_| v as i64)
    }
}
