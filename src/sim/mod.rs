//! Simulation runs: the only module that sees both the model and the solver.

pub mod calibrate;
pub mod closed_loop;
pub mod metrics;
pub mod openloop;
pub mod sweep;
pub mod switch_bench;
pub mod switching;
