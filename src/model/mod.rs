//! Model files: serde types, validation, provenance. No solver state here.

mod error;
mod param;
mod scenario;
mod schema;
mod validate;

use std::path::Path;

pub use error::ModelError;
pub use param::{Param, Provenance};
pub use scenario::{load_run_input, parse_scenario, CommandSpec, Direction, Scenario, ScenarioFile, SCENARIO_FORMAT};
pub use schema::*;
pub use validate::{Coupling, LdJoint, Mechanics, Model, Muscles, PrJoint, StationaryPair};

/// The project's reference model, compiled into the binary so that stickleg
/// runs from any directory; `models/leg.json` is the same file.
pub const BUILTIN_LEG: &str = include_str!("../../models/leg.json");

/// Deserialises JSON text, naming the JSON path of the first error.
pub(crate) fn from_json<T: serde::de::DeserializeOwned>(text: &str, label: &str) -> Result<T, ModelError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        // serde_path_to_error writes "?" when the error precedes any field.
        let path = match e.path().to_string() {
            p if p == "?" => "(document)".to_string(),
            p => p,
        };
        ModelError::Parse { file: label.to_string(), path, message: e.into_inner().to_string() }
    })
}

/// Parses and validates model-file text; `label` names it in errors.
pub fn parse(text: &str, label: &str) -> Result<Model, ModelError> {
    validate::validate(from_json(text, label)?, label)
}

/// Reads, parses and validates a model file.
pub fn load(path: &Path) -> Result<Model, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io { path: path.to_path_buf(), source })?;
    parse(&text, &path.display().to_string())
}

/// The built-in reference model.
pub fn builtin() -> Model {
    parse(BUILTIN_LEG, "models/leg.json").expect("the built-in model file is valid (checked by tests)")
}
