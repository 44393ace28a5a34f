//! A loaded scenario with some of its numbers changed by path, as a batch
//! run changes them: `stickleg.run(..., overrides={path: value})` and the
//! batch's runs go through the same paths (`paths.rs`).

use serde_json::Value;

use crate::model::paths::{apply, target_of, Target};
use crate::model::{self, ModelError, Scenario};

/// Why a scenario could not take its overrides.
#[derive(Debug, thiserror::Error)]
pub enum OverrideError {
    /// A path that names no number or parameter in its file.
    #[error("`{path}`: {rule}")]
    Path {
        index: usize,
        path: String,
        rule: String,
    },
    /// The changed files, refused by the model's checks (a value out of
    /// range, a start that no longer fits).
    #[error("{error} (with {with})")]
    Model { error: ModelError, with: String },
}

/// Sets each `(path, value)` in the model file (in the current format, as
/// [`model::file_value`] gives it; `first_format` if it was read from the
/// first, see [`model::current_path`]) or the scenario file it addresses
/// (`target_of`); on a bad path, its index and the rule.
pub fn apply_all(
    model: &mut Value,
    first_format: bool,
    scenario: &mut Value,
    overrides: &[(String, f64)],
) -> Result<(), OverrideError> {
    let body = model::body::is_body_value(model);
    for (index, (path, x)) in overrides.iter().enumerate() {
        let (root, at) = match target_of(path) {
            Target::Model => (&mut *model, model::current_path(path, first_format)),
            Target::Scenario => (&mut *scenario, path.clone()),
        };
        let set = match (body, target_of(path)) {
            (true, Target::Model) => model::body_numbers::apply(root, &at, *x),
            _ => apply(root, &at, *x),
        };
        set.map_err(|rule| OverrideError::Path {
            index,
            path: path.clone(),
            rule: said_of(rule, path, &at),
        })?;
    }
    Ok(())
}

/// `base` with `overrides` applied to its model and scenario files and
/// both checked again as files are; `label` names the changed scenario in
/// messages and run.json. The model keeps its path; run.json's hashes are
/// of the changed texts, so the record says what ran.
pub fn overridden(
    base: &Scenario,
    overrides: &[(String, f64)],
    label: &str,
) -> Result<Scenario, OverrideError> {
    let as_model = |error: ModelError| OverrideError::Model {
        error,
        with: overrides
            .iter()
            .map(|(p, v)| format!("{p} = {v}"))
            .collect::<Vec<_>>()
            .join(", "),
    };
    let model_label = base
        .model_path
        .as_ref()
        .map_or("model".into(), |p| p.display().to_string());
    let (mut m, first_format) = match base.model.is_body() {
        // A body file is changed as written (its legs' numbers as overrides).
        true => (
            model::from_json(&base.model_text, &model_label).map_err(as_model)?,
            false,
        ),
        false => model::file_value(&base.model_text, &model_label).map_err(as_model)?,
    };
    let mut s = serde_json::to_value(&base.file).expect("a scenario file is JSON");
    apply_all(&mut m, first_format, &mut s, overrides)?;
    let model_path = base.model_path.clone().unwrap_or_else(|| "model".into());
    let mut scenario = model::scenario_from_texts(&s.to_string(), label, m.to_string(), model_path)
        .map_err(as_model)?;
    scenario.overrides = base.overrides.iter().chain(overrides).cloned().collect();
    Ok(scenario)
}

/// A rule found at `at`, the current format's spelling of `path`, said of
/// `path` as the user wrote it: a first-format file's further joint
/// `joints[k]` is `joints[k + 2]` in the current format, and a message
/// about that index names `k`.
pub fn said_of(rule: String, path: &str, at: &str) -> String {
    let index =
        |p: &str| -> Option<usize> { p.strip_prefix("joints[")?.split_once(']')?.0.parse().ok() };
    match (index(path), index(at)) {
        (Some(k), Some(j)) if k != j => rule.replace(&format!("[{j}]"), &format!("[{k}]")),
        _ => rule,
    }
}
