//! stickleg: the stick-insect middle-leg model of Tóth, Knops & Daun-Gruhn
//! (2012, J Neurophysiol 107:3267) on SUNDIALS CVODE.
//!
//! Data flows one way: `neuron` (kinds) → `model` (files, validation,
//! lowering) → `system` (pure physics)
//! → `cvode` (the solver wrapper) → `sim` (runs: events, sweeps) → `output`
//! (sinks, files) → `session` (the use cases: run and record) → `cli`.
//! docs/architecture.md describes the layers; the
//! modelling decisions the code cites as D1–D12 are in docs/decisions.md.
#![forbid(unsafe_op_in_unsafe_fn)]

#[cfg(feature = "cli")]
pub mod cli;
pub mod cvode;
pub mod export;
pub mod expr;
pub mod files;
pub mod hash;
pub mod joint;
pub mod model;
pub mod neuron;
pub mod numbers;
pub mod output;
pub mod session;
pub mod sim;
pub mod solver_record;
pub mod system;
