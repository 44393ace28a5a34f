//! What CVODE's and ERKStep's integrators share, as one trait, so that a
//! caller can hold either ([`Box<dyn Solver<P>>`]) and drive it the same way.

use super::{CvodeError, Erk, Integrator, OdeProblem, Stats, Status};

/// An integrator of an [`OdeProblem`] `P` that owns it: [`Integrator`]
/// (CVODE) or [`Erk`] (ARKODE's ERKStep).
pub trait Solver<P> {
    /// Integrates to `tout`, or to the next root or the stop time if sooner.
    fn advance(&mut self, tout: f64) -> Result<(f64, Status), CvodeError>;
    /// One internal step toward `tout`, or to a root or the stop time in it.
    fn step(&mut self, tout: f64) -> Result<(f64, Status), CvodeError>;
    /// Restarts the method at (t0, y0), with no history from before.
    fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<(), CvodeError>;
    /// Never step past `tstop`; dropped once reached, so set each anew.
    fn set_stop_time(&mut self, tstop: f64) -> Result<(), CvodeError>;
    /// The first step after the next restart; 0: estimated (the default).
    fn set_init_step(&mut self, h: f64) -> Result<(), CvodeError>;
    /// Hands the solver the problem's root functions again (their number
    /// may have changed), found in `directions`.
    fn root_init(&mut self, directions: Option<&[i32]>) -> Result<(), CvodeError>;
    /// The k-th derivative of the dense output at `t` in the last step.
    fn dky(&mut self, t: f64, k: u32) -> Result<&[f64], CvodeError>;
    /// The state at the last returned time.
    fn state(&self) -> &[f64];
    /// The last returned time.
    fn time(&self) -> f64;
    fn problem(&self) -> &P;
    /// The problem between calls (follow a jump of its right-hand side by
    /// [`Self::reinit`]).
    fn problem_mut(&mut self) -> &mut P;
    /// The solver's warnings: the first kept, and their number.
    fn warnings(&self) -> (Vec<String>, usize);
    /// Work counters since creation, summed over restarts.
    fn stats(&self) -> Result<Stats, CvodeError>;
    /// The solver's name, as an error names it ("CVODE", "ARKODE ERKStep").
    fn name(&self) -> &'static str;
}

/// [`Solver::name`] of ARKODE's explicit stepper ([`Erk`]).
pub const ERKSTEP: &str = "ARKODE ERKStep";

/// Both integrators have these calls under the same names and signatures.
macro_rules! solver {
    ($t:ident, $name:expr) => {
        impl<P: OdeProblem> Solver<P> for $t<P> {
            fn advance(&mut self, tout: f64) -> Result<(f64, Status), CvodeError> {
                $t::advance(self, tout)
            }
            fn step(&mut self, tout: f64) -> Result<(f64, Status), CvodeError> {
                $t::step(self, tout)
            }
            fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<(), CvodeError> {
                $t::reinit(self, t0, y0)
            }
            fn set_stop_time(&mut self, tstop: f64) -> Result<(), CvodeError> {
                $t::set_stop_time(self, tstop)
            }
            fn set_init_step(&mut self, h: f64) -> Result<(), CvodeError> {
                $t::set_init_step(self, h)
            }
            fn root_init(&mut self, directions: Option<&[i32]>) -> Result<(), CvodeError> {
                $t::root_init(self, directions)
            }
            fn dky(&mut self, t: f64, k: u32) -> Result<&[f64], CvodeError> {
                $t::dky(self, t, k)
            }
            fn state(&self) -> &[f64] {
                $t::state(self)
            }
            fn time(&self) -> f64 {
                $t::time(self)
            }
            fn problem(&self) -> &P {
                $t::problem(self)
            }
            fn problem_mut(&mut self) -> &mut P {
                $t::problem_mut(self)
            }
            fn warnings(&self) -> (Vec<String>, usize) {
                $t::warnings(self)
            }
            fn stats(&self) -> Result<Stats, CvodeError> {
                $t::stats(self)
            }
            fn name(&self) -> &'static str {
                $name
            }
        }
    };
}

solver!(Integrator, "CVODE");
solver!(Erk, ERKSTEP);
