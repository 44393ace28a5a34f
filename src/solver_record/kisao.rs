//! The Kinetic Simulation Algorithm Ontology (KiSAO) terms of a setup, as
//! SED-ML and run records name a simulation's algorithm.

use serde::{Deserialize, Serialize};

use crate::cvode::{ErkOptions, Linear, Method, Nonlinear, Options};

/// A KiSAO term with its name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Term {
    pub kisao_id: String,
    pub name: String,
}

/// A KiSAO algorithm parameter and its value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    pub kisao_id: String,
    pub name: String,
    pub value: serde_json::Value,
}

/// The algorithm (CVODE), its method and every parameter that was set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Kisao {
    pub algorithm: Term,
    pub method: Term,
    pub parameters: Vec<Parameter>,
}

fn term(id: &str, name: &str) -> Term {
    Term {
        kisao_id: id.into(),
        name: name.into(),
    }
}

fn parameter(id: &str, name: &str, value: serde_json::Value) -> Parameter {
    Parameter {
        kisao_id: id.into(),
        name: name.into(),
        value,
    }
}

impl Kisao {
    /// The terms of `options`.
    pub fn of(options: &Options) -> Kisao {
        let (method_id, method) = match options.method {
            Method::Bdf => ("KISAO:0000288", "BDF"),
            Method::Adams => ("KISAO:0000280", "Adams-Moulton"),
        };
        let (iteration, linear) = match options.nonlinear {
            Nonlinear::FixedPoint { .. } => ("Functional", "none"),
            Nonlinear::Newton(Linear::Dense { .. }) => ("Newton", "Dense"),
            Nonlinear::Newton(Linear::Band { .. }) => ("Newton", "Band"),
            Nonlinear::Newton(Linear::Klu) => ("Newton", "KLU"),
            Nonlinear::Newton(Linear::Diagonal) => ("Newton", "Diagonal"),
        };
        let mut parameters = tolerances(options.rtol, &options.atol, options.max_steps as u64);
        parameters.extend([
            parameter(
                "KISAO:0000467",
                "maximum step size (0: no limit)",
                serde_json::json!(options.max_step.unwrap_or(0.0)),
            ),
            match options.method {
                Method::Bdf => parameter(
                    "KISAO:0000220",
                    "maximum BDF order",
                    serde_json::json!(options.max_order()),
                ),
                Method::Adams => parameter(
                    "KISAO:0000219",
                    "maximum Adams order",
                    serde_json::json!(options.max_order()),
                ),
            },
            parameter(
                "KISAO:0000475",
                "integration method",
                serde_json::json!(method),
            ),
            parameter(
                "KISAO:0000476",
                "iteration type",
                serde_json::json!(iteration),
            ),
            parameter("KISAO:0000477", "linear solver", serde_json::json!(linear)),
        ]);
        Kisao {
            algorithm: term("KISAO:0000019", "CVODE"),
            method: term(method_id, method),
            parameters,
        }
    }

    /// The terms of an ARKODE ERKStep setup: a Runge–Kutta based method
    /// (KISAO:0000064) of the given order, with its tolerances and step
    /// limit.
    pub fn of_erk(options: &ErkOptions) -> Kisao {
        Kisao {
            algorithm: term("KISAO:0000064", "Runge-Kutta based method"),
            method: term(
                "KISAO:0000064",
                &format!(
                    "explicit Runge-Kutta, order {} (ARKODE ERKStep)",
                    options.order
                ),
            ),
            parameters: tolerances(options.rtol, &options.atol, options.max_steps),
        }
    }
}

/// The relative and absolute tolerances and the step limit, as every
/// integrator's parameters begin.
fn tolerances(rtol: f64, atol: &crate::cvode::AbsTol, max_steps: u64) -> Vec<Parameter> {
    vec![
        parameter(
            "KISAO:0000209",
            "relative tolerance",
            serde_json::json!(rtol),
        ),
        parameter(
            "KISAO:0000211",
            "absolute tolerance",
            serde_json::to_value(atol).unwrap_or_default(),
        ),
        parameter(
            "KISAO:0000415",
            "maximum number of steps",
            serde_json::json!(max_steps),
        ),
    ]
}
