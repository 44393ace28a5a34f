//! ARKODE's explicit Runge–Kutta stepper (ERKStep) behind the calls of
//! [`Integrator`] that an event-driven caller makes: advance to a time, a
//! root or a stop time; dense output over the last step; restart at an
//! event; work counters. The problem, its callbacks and their failure
//! handling are CVODE's own (ERKStep takes the same C signatures).
//!
//! A one-step method has no history to rebuild after a restart: where a
//! problem restarts often (at every event of a driving input, say), most
//! of CVODE's steps go to rebuilding its multistep history, and ERKStep
//! spends none.

use std::os::raw::{c_int, c_long, c_void};
use std::ptr::NonNull;

use super::{
    error_handler, rhs_trampoline, root_trampoline, solve_failure, AbsTol, Context, CvodeError,
    OdeProblem, Pinned, Stats, Status, UserData, Vector,
};
use crate::cvode::error::ark_flag_name;

mod counters;

#[allow(
    non_camel_case_types,
    non_snake_case,
    non_upper_case_globals,
    dead_code
)]
mod ffi {
    include!(concat!(env!("OUT_DIR"), "/erkstep_bindings.rs"));
}

/// What an ERKStep integrator is asked to do.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErkOptions {
    /// The method's order: ARKODE's default table of that order (2 Heun–
    /// Euler, 3 Bogacki–Shampine, 4 Zonneveld, 5 Cash–Karp, 6 Verner,
    /// 8 Fehlberg, as SUNDIALS 6.4 has them).
    pub order: u32,
    pub rtol: f64,
    pub atol: AbsTol,
    /// Most steps per call of [`Erk::advance`].
    pub max_steps: u64,
    /// Per root function: +1 rising only, −1 falling only, 0 both.
    pub root_directions: Option<Vec<i32>>,
}

/// ERKStep's step counters and sizes ([`Erk::step_stats`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErkStepStats {
    /// The end of the last internal step.
    pub current_time: f64,
    pub steps: i64,
    pub attempts: i64,
    /// Steps whose size the stability limit set.
    pub stability_limited: i64,
    /// Steps whose size the accuracy test set.
    pub accuracy_limited: i64,
    pub err_test_fails: i64,
    /// Failures of inequality constraints (none are set by this wrapper).
    pub constraint_fails: i64,
    pub initial_step: f64,
    pub last_step: f64,
    pub current_step: f64,
    pub rhs_evals: i64,
}

/// The orders ERKStep has a default table for.
pub const ERK_ORDERS: [u32; 6] = [2, 3, 4, 5, 6, 8];

impl ErkOptions {
    /// The setup in words, e.g. "explicit Runge-Kutta, order 4 (ARKODE ERKStep)".
    pub fn describe(&self) -> String {
        format!(
            "explicit Runge-Kutta, order {} (ARKODE ERKStep)",
            self.order
        )
    }

    /// Every option checked before ARKODE sees one.
    pub fn validate(&self, n_roots: usize) -> Result<(), CvodeError> {
        let bad = |name, rule, value: String| Err(CvodeError::InvalidOption { name, rule, value });
        if !ERK_ORDERS.contains(&self.order) {
            return bad(
                "order",
                "must be 2, 3, 4, 5, 6 or 8",
                self.order.to_string(),
            );
        }
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return bad("rtol", "must be finite and > 0", self.rtol.to_string());
        }
        if self.max_steps == 0 || self.max_steps > c_long::MAX as u64 {
            return bad(
                "max_steps",
                "must be at least 1",
                self.max_steps.to_string(),
            );
        }
        if let Some(d) = &self.root_directions {
            if d.len() != n_roots || d.iter().any(|v| v.abs() > 1) {
                let rule = "must give -1, 0 or 1 for each root function";
                return bad("root_directions", rule, format!("{d:?}"));
            }
        }
        Ok(())
    }
}

/// ERKStep's memory block, freed on drop.
struct ArkodeMem(NonNull<c_void>);

impl Drop for ArkodeMem {
    fn drop(&mut self) {
        let mut p = self.0.as_ptr();
        // SAFETY: created by ERKStepCreate and freed only here.
        unsafe { ffi::ERKStepFree(&mut p) };
    }
}

/// An explicit Runge–Kutta integrator owning its problem. Field order is
/// drop order: the ARKODE memory first, the context last.
pub struct Erk<P: OdeProblem> {
    mem: ArkodeMem,
    y: Vector,
    dky: Vector,
    _abstol: Option<Vector>,
    data: Pinned<UserData<P>>,
    ctx: Context,
    t: f64,
    /// The state at `t`, kept across a failed call (see `evolve`).
    last_y: Vec<f64>,
    resets: i64,
    /// Root-function evaluations before the last reset. ARKODE 6.4.1
    /// restarts its counter at the first step after a reset
    /// (arkRootCheck1 sets it to 1), unlike the other counters.
    root_evals_earlier: i64,
    /// What ARKODE's counter still shows from before the last reset, until
    /// the next step restarts it.
    root_evals_stale: i64,
    poisoned: bool,
}

impl<P: OdeProblem> Erk<P> {
    /// Sets up ERKStep at (t0, y0) with the order and tolerances asked for.
    pub fn new(problem: P, t0: f64, y0: &[f64], options: &ErkOptions) -> Result<Self, CvodeError> {
        let (dim, n_roots) = (problem.dim(), problem.n_roots());
        options.validate(n_roots)?;
        super::setup::check_state(dim, t0, y0)?;
        let per_component = options.atol.resolve(problem.component_units())?;
        let ctx = Context::new()?;
        let y = Vector::from_slice(&ctx, y0)?;
        let dky = Vector::new(&ctx, dim)?;
        // SAFETY: live context and vector; the right-hand side is the
        // trampoline over the user data set below, before any step.
        let raw = unsafe { ffi::ERKStepCreate(Some(rhs_trampoline::<P>), t0, y.raw(), ctx.raw()) };
        let mem = ArkodeMem(NonNull::new(raw).ok_or(CvodeError::Alloc {
            function: "ERKStepCreate",
        })?);
        let data = Pinned::new(UserData {
            problem,
            dim,
            n_roots,
            failure: None,
            messages: Default::default(),
            warnings: Default::default(),
            jacobian: None,
        });
        let mut this = Erk {
            mem,
            y,
            dky,
            _abstol: None,
            data,
            ctx,
            t: t0,
            last_y: y0.to_vec(),
            resets: 0,
            root_evals_earlier: 0,
            root_evals_stale: 0,
            poisoned: false,
        };
        this.configure(options, per_component)?;
        Ok(this)
    }

    fn configure(
        &mut self,
        options: &ErkOptions,
        per_component: Option<Vec<f64>>,
    ) -> Result<(), CvodeError> {
        let raw = self.mem.0.as_ptr();
        let ud = self.data.as_ptr() as *mut c_void;
        let n_roots = self.data.get().n_roots;
        // SAFETY: `raw` is live; `ud` and the tolerance vector outlive it
        // (drop order); the handler only appends to the user data's logs.
        unsafe {
            self.check(
                "ERKStepSetErrHandlerFn",
                ffi::ERKStepSetErrHandlerFn(raw, Some(error_handler::<P>), ud),
            )?;
            self.check("ERKStepSetUserData", ffi::ERKStepSetUserData(raw, ud))?;
            self._abstol = super::setup::set_tolerances(
                &self.ctx,
                raw,
                (options.rtol, &options.atol, per_component),
                ("ERKStepSStolerances", ffi::ERKStepSStolerances),
                ("ERKStepSVtolerances", ffi::ERKStepSVtolerances),
                |name, code| self.check(name, code),
            )?;
            self.check(
                "ERKStepSetOrder",
                ffi::ERKStepSetOrder(raw, options.order as c_int),
            )?;
            self.check(
                "ERKStepSetMaxNumSteps",
                ffi::ERKStepSetMaxNumSteps(raw, options.max_steps as c_long),
            )?;
        }
        if n_roots > 0 {
            self.init_roots(n_roots, options.root_directions.as_deref())?;
        }
        Ok(())
    }

    /// Integrates to `tout` (or to the next root or the stop time, if
    /// sooner). On return [`Self::state`] holds y at the returned time.
    pub fn advance(&mut self, tout: f64) -> Result<(f64, Status), CvodeError> {
        self.evolve(tout, ffi::ARK_NORMAL as c_int)
    }

    /// Takes one internal step toward `tout` (ARK_ONE_STEP), or stops at a
    /// root or the stop time within it.
    pub fn step(&mut self, tout: f64) -> Result<(f64, Status), CvodeError> {
        self.evolve(tout, ffi::ARK_ONE_STEP as c_int)
    }

    /// Reads the problem's [`OdeProblem::n_roots`] again and hands ERKStep
    /// that many root functions, found in `directions` (as
    /// [`crate::cvode::Integrator::root_init`]).
    pub fn root_init(&mut self, directions: Option<&[i32]>) -> Result<(), CvodeError> {
        if self.poisoned {
            return Err(CvodeError::Poisoned);
        }
        let n = self.data.get().problem.n_roots();
        if let Some(d) = directions {
            super::setup::check_root_directions(d, n)?;
        }
        // The counter restarts with the new roots; keep what it showed.
        let shown = self.root_counter()?;
        self.root_evals_earlier += shown - self.root_evals_stale;
        self.root_evals_stale = 0;
        self.init_roots(n, directions)
    }

    fn init_roots(&mut self, n: usize, dirs: Option<&[i32]>) -> Result<(), CvodeError> {
        let raw = self.mem.0.as_ptr();
        let f = (n > 0).then_some(root_trampoline::<P> as _);
        // SAFETY: live handle; the trampoline reads n slots, as the user
        // data now holds.
        self.check("ERKStepRootInit", unsafe {
            ffi::ERKStepRootInit(raw, n as c_int, f)
        })?;
        self.data.get_mut().n_roots = n;
        if n == 0 {
            return Ok(());
        }
        // SAFETY: live handle.
        self.check("ERKStepSetNoInactiveRootWarn", unsafe {
            ffi::ERKStepSetNoInactiveRootWarn(raw)
        })?;
        if let Some(dirs) = dirs {
            let mut dirs: Vec<c_int> = dirs.iter().map(|&d| d as c_int).collect();
            // SAFETY: one direction per root function, as checked.
            self.check("ERKStepSetRootDirection", unsafe {
                ffi::ERKStepSetRootDirection(raw, dirs.as_mut_ptr())
            })?;
        }
        Ok(())
    }

    fn evolve(&mut self, tout: f64, mode: c_int) -> Result<(f64, Status), CvodeError> {
        if self.poisoned {
            return Err(CvodeError::Poisoned);
        }
        let raw = self.mem.0.as_ptr();
        let mut tret = self.t;
        self.last_y.copy_from_slice(self.y.as_slice());
        // SAFETY: live handles; ARKODE calls back into the user data only
        // during this call.
        let code = unsafe { ffi::ERKStepEvolve(raw, tout, self.y.raw(), &mut tret, mode) };
        if code < 0 {
            let t = self.internal_time().unwrap_or(tret);
            let flag = ark_flag_name(code);
            let data = self.data.get_mut();
            let (error, poisoned) = solve_failure(data, "ERKStepEvolve", flag, code, t);
            self.poisoned |= poisoned;
            // ERKStepEvolve leaves its last completed step in y, at a time
            // it does not return when a stage failed (its current time is
            // then the stage's): put back the last returned state, so that
            // [`Self::time`] and [`Self::state`] stay one point a caller
            // may restart from.
            self.y.as_mut_slice().copy_from_slice(&self.last_y);
            return Err(error);
        }
        self.t = tret;
        // The first step after a reset restarted the root counter.
        self.root_evals_stale = 0;
        self.data.get_mut().messages.get_mut().clear();
        let status = match code as u32 {
            ffi::ARK_ROOT_RETURN => {
                let mut info = vec![0 as c_int; self.data.get().n_roots];
                // SAFETY: `info` has one slot per root function.
                let c = unsafe { ffi::ERKStepGetRootInfo(raw, info.as_mut_ptr()) };
                self.check("ERKStepGetRootInfo", c)?;
                Status::Root(info)
            }
            ffi::ARK_TSTOP_RETURN => Status::Stop,
            _ => Status::Tout,
        };
        Ok((tret, status))
    }

    /// Restarts the method at (t0, y0) (ERKStepReset: options kept, the
    /// step size estimated afresh, no earlier stage reused).
    pub fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<(), CvodeError> {
        if self.poisoned {
            return Err(CvodeError::Poisoned);
        }
        super::setup::check_state(self.data.get().dim, t0, y0)?;
        let shown = self.root_counter()?;
        self.root_evals_earlier += shown - self.root_evals_stale;
        self.root_evals_stale = shown;
        self.y.as_mut_slice().copy_from_slice(y0);
        // SAFETY: live handles; y has the right length.
        let code = unsafe { ffi::ERKStepReset(self.mem.0.as_ptr(), t0, self.y.raw()) };
        self.check("ERKStepReset", code)?;
        self.t = t0;
        self.resets += 1;
        Ok(())
    }

    /// Never step past `tstop` (set again after each stop: ARKODE, as
    /// CVODE, drops a stop time once it reaches it).
    pub fn set_stop_time(&mut self, tstop: f64) -> Result<(), CvodeError> {
        // SAFETY: live handle.
        let code = unsafe { ffi::ERKStepSetStopTime(self.mem.0.as_ptr(), tstop) };
        self.check("ERKStepSetStopTime", code)
    }

    /// The first step after the next restart \[the time unit\]; 0 lets
    /// ERKStep estimate it, as it does by default.
    pub fn set_init_step(&mut self, h: f64) -> Result<(), CvodeError> {
        // SAFETY: live handle.
        let code = unsafe { ffi::ERKStepSetInitStep(self.mem.0.as_ptr(), h) };
        self.check("ERKStepSetInitStep", code)
    }

    /// The k-th derivative of the method's dense output at `t`, which must
    /// lie within the last step (ERKStepGetDky, ARKODE's Hermite interpolant).
    pub fn dky(&mut self, t: f64, k: u32) -> Result<&[f64], CvodeError> {
        // SAFETY: live handles; dky has the state's length.
        let code =
            unsafe { ffi::ERKStepGetDky(self.mem.0.as_ptr(), t, k as c_int, self.dky.raw()) };
        self.check("ERKStepGetDky", code)?;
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

    /// The problem between calls (follow a jump of its right-hand side by
    /// [`Self::reinit`]).
    pub fn problem_mut(&mut self) -> &mut P {
        &mut self.data.get_mut().problem
    }

    /// Warnings ARKODE issued so far: the first [`crate::cvode::MAX_WARNINGS`] and
    /// their number.
    pub fn warnings(&self) -> (Vec<String>, usize) {
        self.data.get().warnings()
    }

    /// The end of the last internal step (which may lie past the last
    /// returned time).
    pub fn internal_time(&self) -> Result<f64, CvodeError> {
        let mut t = 0.0;
        // SAFETY: live handle; `t` is a valid out pointer.
        let code = unsafe { ffi::ERKStepGetCurrentTime(self.mem.0.as_ptr(), &mut t) };
        self.check("ERKStepGetCurrentTime", code)?;
        Ok(t)
    }

    fn check(&self, function: &'static str, code: c_int) -> Result<(), CvodeError> {
        self.data
            .get()
            .check(function, ark_flag_name(code), code, self.t)
    }
}
