//! A follower's integrator, CVODE's or ARKODE's explicit Runge–Kutta
//! stepper as its setup names, behind the wrapper's [`Solver`] trait.

use crate::cvode::{CvodeError, Erk, Integrator, OdeProblem, Solver};

use super::super::config::Follower;

/// A follower's integrator, at (0, `y0`), as `setup` names it; `roots`:
/// the root directions its problem's root functions are found in.
pub(super) fn follower<P: OdeProblem + 'static>(
    problem: P,
    y0: &[f64],
    setup: &Follower,
    roots: Option<Vec<i32>>,
) -> Result<Box<dyn Solver<P>>, CvodeError> {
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
