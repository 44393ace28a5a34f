//! A safe wrapper over SUNDIALS CVODE (serial vectors; Newton iteration with
//! a dense or KLU sparse direct solver and a finite-difference or analytic
//! Jacobian, or fixed-point iteration), and over ARKODE's explicit
//! Runge–Kutta stepper ERKStep ([`Erk`]) for the same problems. It knows
//! nothing of insects.
//!
//! This is the only module of stickleg that contains `unsafe` code.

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
};
pub use problem::{
    from_fn, BandMatrix, CallbackError, CallbackResult, FnProblem, JacobianMatrix, OdeProblem,
    SparsityPattern,
};
pub use solver::Solver;

/// The version string of the SUNDIALS headers stickleg was compiled against.
pub const HEADER_VERSION: &str = env!("STICKLEG_SUNDIALS_HEADER_VERSION");
