//! Output files: CSV tables and JSON records, each written atomically.

pub mod atomic;
pub mod compare;
pub mod figures;
pub mod memory;
pub mod paper;
pub mod scan;
pub mod set;
pub mod table;
pub mod trace;
pub mod view;

use std::path::Path;

pub use atomic::{write_file, AtomicFile};

/// Writes a serialisable value as pretty JSON.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let mut text = serde_json::to_vec_pretty(value).map_err(std::io::Error::other)?;
    text.push(b'\n');
    write_file(path, &text)
}

/// The solver settings in terms of the Kinetic Simulation Algorithm
/// Ontology (KiSAO), as SED-ML tools name them: the algorithm (CVODE,
/// KISAO:0000019, with its method as KISAO:0000288 BDF or KISAO:0000280
/// Adams–Moulton) and the parameters CVODE exposes under KiSAO ids
/// (OpenCOR's and libOpenCOR's usage).
pub fn kisao(options: &crate::cvode::Options) -> serde_json::Value {
    serde_json::to_value(crate::cvode::Kisao::of(options)).unwrap_or_default()
}

/// The nonlinear and linear solver of a setup in words, for run.json, the
/// KiSAO block and the report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SolverSetup {
    /// "Newton" or "Functional" (KiSAO's name for fixed-point iteration).
    pub iteration: &'static str,
    /// "Dense", "KLU" or "none" (fixed-point iteration needs no linear solver).
    pub linear_solver: &'static str,
    /// "finite differences", "analytic" or "none".
    pub jacobian: &'static str,
    /// Anderson acceleration depth of the fixed-point iteration (0: none).
    pub anderson_depth: usize,
}

impl SolverSetup {
    pub fn of(options: &crate::cvode::Options) -> Self {
        use crate::cvode::{JacobianSource, LinearSolverKind, Nonlinear};
        match options.nonlinear {
            Nonlinear::FixedPoint { anderson } => SolverSetup {
                iteration: "Functional",
                linear_solver: "none",
                jacobian: "none",
                anderson_depth: anderson,
            },
            Nonlinear::Newton(linear) => SolverSetup {
                iteration: "Newton",
                linear_solver: match linear.kind() {
                    LinearSolverKind::Dense => "Dense",
                    LinearSolverKind::Klu => "KLU",
                },
                jacobian: match linear.jacobian() {
                    JacobianSource::FiniteDifference => "finite differences",
                    JacobianSource::Analytic => "analytic",
                },
                anderson_depth: 0,
            },
        }
    }

    /// Which case the setup suits, as measured (README, "Choosing a solver").
    pub fn suits(options: &crate::cvode::Options) -> &'static str {
        use crate::cvode::{LinearSolverKind, Method};
        match (options.method, options.nonlinear.linear().map(|l| l.kind())) {
            (Method::Adams, None) => {
                "nonstiff runs (inertia as printed): fastest; must not be used with --inertia-scale 0.001, where the joints' time constant is 7 us and the steps become stability-limited"
            }
            (_, None) => "nonstiff runs; Adams is the usual partner of fixed-point iteration",
            (Method::Bdf, Some(LinearSolverKind::Klu)) => "stiff runs (--inertia-scale 0.001): fastest there; also the fastest Newton setup at printed inertia",
            (Method::Bdf, Some(LinearSolverKind::Dense)) => "the reference (golden files, sweeps): the paper's kind of setup; slowest for closed-loop runs",
            (Method::Adams, Some(_)) => "a second method for cross-checks",
        }
    }
}
