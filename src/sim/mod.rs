//! Simulation runs: the only module that sees both the model and the solver.

pub mod calibrate;
pub mod closed_loop;
pub mod driver;
pub mod metrics;
pub mod monolithic;
pub mod openloop;
pub mod partitioned;
pub mod start;
pub mod sweep;
pub mod switch_bench;
pub mod switching;
pub mod target;
