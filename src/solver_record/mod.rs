//! How a solver setup is written down: the flat form [`cvode::Options`]
//! take in run.json records (read back to run the same setup again), and
//! the KiSAO terms that SED-ML and the records name an algorithm by. The
//! wrapper itself (`cvode`) knows neither.
//!
//! [`cvode::Options`]: crate::cvode::Options

pub mod kisao;
mod options;

pub use kisao::Kisao;
