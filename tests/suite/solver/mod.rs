//! The solver wrappers and the solvers built on them: CVODE, ERKStep, the
//! analytic Jacobian, the partitioned integration, SUNDIALS' own examples.

mod cvode;
mod erk;
mod jacobian;
mod partitioned;
mod sundials;
