//! A safe wrapper over SUNDIALS 6: CVODE's [`Integrator`] and ARKODE's
//! explicit Runge–Kutta stepper [`Erk`], over serial vectors, with no
//! `unsafe` code on the caller's side. It knows nothing of insects; the
//! tests in `tests/suite/solver/sundials` reproduce SUNDIALS' own examples
//! through it, number for number and counter for counter.
//!
//! # A problem
//!
//! A problem implements [`OdeProblem`]: its size and right-hand side, and
//! optionally root functions g(t, y) (their number may change between
//! calls: [`Integrator::root_init`]), a Jacobian (a sparse pattern with its
//! values, or a dense or band [`JacobianMatrix`] it writes itself), error
//! weights, and the unit of each component (for tolerances per unit).
//! Every callback returns a [`CallbackResult`]: [`CallbackError::Recoverable`]
//! asks the solver for a smaller step, [`CallbackError::Failed`] ends the
//! solve. A panic, or NaN or ±∞ in an output, ends it too, as a typed
//! [`CvodeError`]; nothing unwinds into C. [`from_fn`] makes a problem of
//! closures.
//!
//! # A setup
//!
//! [`Options`] name the method (BDF or Adams), the iteration
//! ([`Nonlinear`]: Newton with a [`Linear`] solver — dense, band, KLU on a
//! sparse pattern, or CVDiag — or fixed point with optional Anderson
//! acceleration), the tolerances and the step limits. Every option is
//! checked before SUNDIALS sees it.
//!
//! # A run
//!
//! [`Integrator::advance`] integrates to an output time, a root or a stop
//! time ([`Status`]); [`Integrator::step`] takes one internal step;
//! [`Integrator::dky`] gives dense output over the last step;
//! [`Integrator::reinit`] restarts at a jump of the right-hand side (change
//! the problem first with [`Integrator::problem_mut`]);
//! [`Integrator::stats`] counts the work, summed over restarts. The same
//! calls on [`Erk`] go through the [`Solver`] trait that both implement.
//!
//! ```
//! use stickleg::cvode::{from_fn, Integrator, Options, Status};
//!
//! // y' = -y, y(0) = 1, with a root where y = 1/2.
//! let problem = from_fn(1, |_t, y: &[f64], ydot: &mut [f64]| ydot[0] = -y[0])
//!     .with_roots(1, |_t, y: &[f64], g: &mut [f64]| g[0] = y[0] - 0.5);
//! let mut ode = Integrator::new(problem, 0.0, &[1.0], &Options::default())?;
//! let (t, status) = ode.advance(10.0)?;
//! assert_eq!(status, Status::Root(vec![-1]));
//! assert!((t - 2f64.ln()).abs() < 1e-5);
//! let (t, status) = ode.advance(2.0)?;
//! assert_eq!((t, status), (2.0, Status::Tout));
//! assert!((ode.state()[0] - (-2f64).exp()).abs() < 1e-5);
//! println!("{} steps", ode.stats()?.steps);
//! # Ok::<(), stickleg::cvode::CvodeError>(())
//! ```
//!
//! This is the only module of the crate that contains `unsafe` code.

mod error;
mod handles;
mod integrator;
mod problem;
mod solver;
mod vector;

pub use error::{flag_name, CvodeError, Hint};
pub use integrator::{
    sundials_version, AbsTol, Erk, ErkOptions, ErkStepStats, Integrator, JacobianSource, Linear,
    LinearSolverKind, Method, Nonlinear, Options, Stats, Status, Workspace, ERK_ORDERS,
    MAX_WARNINGS,
};
pub use problem::{
    from_fn, BandMatrix, CallbackError, CallbackResult, FnProblem, JacobianMatrix, OdeProblem,
    SparsityPattern,
};
pub use solver::{Solver, ERKSTEP};

/// The version string of the SUNDIALS headers the crate was compiled against.
pub const HEADER_VERSION: &str = env!("STICKLEG_SUNDIALS_HEADER_VERSION");
