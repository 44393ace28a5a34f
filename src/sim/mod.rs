//! Simulation: the only module that sees both the model and the solver.
//!
//! - runs: the closed loop (`closed_loop`, its event-driven `driver` over a
//!   `monolithic` or `partitioned` integration), open-loop network runs
//!   (`openloop`), the mechanical sweeps (`sweep`) and the settled start
//!   (`start`);
//! - `analysis`: measurements on runs (bursts, step metrics, verdicts);
//! - `studies`: many runs towards one answer (calibration, the interneuron
//!   bench, switches and the phase study).

pub mod analysis;
pub mod closed_loop;
pub mod config;
pub mod driver;
pub mod limits;
pub mod monolithic;
pub mod openloop;
pub mod outcome;
pub mod partitioned;
pub mod request;
pub mod setups;
pub mod start;
pub mod studies;
pub mod sweep;

// The paths these modules had before the split.
pub use analysis::{metrics, target};
pub use studies::{calibrate, switch_bench, switching};
