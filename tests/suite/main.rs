//! stickleg's integration tests, in one binary (one link), grouped by
//! what they test. `cargo test --release GROUP::` runs one group, e.g.
//! `cargo test --release solver::`.

mod commands;
mod common;
mod house;
mod model;
mod paper;
mod solver;
