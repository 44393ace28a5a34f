//! What a follower needs of its integrator, met by CVODE's and by ARKODE's
//! explicit Runge–Kutta stepper alike, so that each kind of follower takes
//! the one its setup names.

use crate::cvode::{CvodeError, Erk, Integrator, OdeProblem, Stats, Status};

use super::super::config::Follower;

/// The calls the followers make: advance to a time, a root or a stop
/// time; dense output over the last step; restart; state and counters.
pub(super) trait FollowerOde<P> {
    fn advance(&mut self, tout: f64) -> Result<(f64, Status), CvodeError>;
    fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<(), CvodeError>;
    fn set_stop_time(&mut self, tstop: f64) -> Result<(), CvodeError>;
    fn dky(&mut self, t: f64, k: u32) -> Result<&[f64], CvodeError>;
    fn state(&self) -> &[f64];
    fn time(&self) -> f64;
    fn problem(&self) -> &P;
    fn problem_mut(&mut self) -> &mut P;
    fn warnings(&self) -> (Vec<String>, usize);
    fn stats(&self) -> Result<Stats, CvodeError>;
    /// The integrator's name, as an error names it.
    fn integrator(&self) -> &'static str;
}

/// Both integrators have these calls under the same names and signatures.
macro_rules! follower_ode {
    ($t:ident, $name:literal) => {
        impl<P: OdeProblem> FollowerOde<P> for $t<P> {
            fn advance(&mut self, tout: f64) -> Result<(f64, Status), CvodeError> {
                $t::advance(self, tout)
            }
            fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<(), CvodeError> {
                $t::reinit(self, t0, y0)
            }
            fn set_stop_time(&mut self, tstop: f64) -> Result<(), CvodeError> {
                $t::set_stop_time(self, tstop)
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
            fn integrator(&self) -> &'static str {
                $name
            }
        }
    };
}

follower_ode!(Integrator, "CVODE");
follower_ode!(Erk, "ARKODE ERKStep");

/// A follower's integrator, at (0, `y0`), as `setup` names it; `roots`:
/// the root directions its problem's root functions are found in.
pub(super) fn follower<P: OdeProblem + 'static>(
    problem: P,
    y0: &[f64],
    setup: &Follower,
    roots: Option<Vec<i32>>,
) -> Result<Box<dyn FollowerOde<P>>, CvodeError> {
    Ok(match setup {
        Follower::Cvode(o) => {
            let mut o = o.clone();
            o.root_directions = roots.or(o.root_directions);
            Box::new(Integrator::new(problem, 0.0, y0, &o)?)
        }
        Follower::Erk(e) => {
            let mut e = e.clone();
            e.root_directions = roots.or(e.root_directions);
            Box::new(Erk::new(problem, 0.0, y0, &e)?)
        }
    })
}
