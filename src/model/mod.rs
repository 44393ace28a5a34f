//! Model files: serde types, validation, provenance. No solver state here.

pub mod body;
pub mod body_numbers;
mod body_pathways;
mod body_whole;
mod error;
pub mod joint;
pub mod network;
mod param;
pub mod paths;
pub mod roles;
mod scenario;
mod schema;
mod validate;

use std::path::Path;

use crate::neuron::Registry;

pub use body::{load_body, parse_body, Body, BODY_FORMAT};
pub use error::ModelError;
pub use network::{lower, lower_with, Network};
pub use param::{Param, Provenance};
pub use roles::{ClosedLoopCells, LegInputs, PaperCells, Roles, Sensor};
pub use scenario::{
    load_run_input, parse_scenario, scenario_from_texts, scenario_with_model, start_angles_rule,
    CommandSpec, Direction, Scenario, ScenarioFile, StartModuli, StartState, SCENARIO_FORMAT,
};
pub use schema::{
    v1, ConnectionSpec, CouplingRule, CouplingSpec, DriveSpec, GateSpec, JointMuscleSpec,
    JointSpec, MechanicsSpec, ModelFile, NeuronSpec, NeuronTypesSpec, PostureSpec, SynapseKind,
    FORMAT,
};
pub use validate::{Coupling, LdJoint, Mechanics, Model, Muscles, PrJoint, StationaryPair};

/// The project's reference model, compiled into the binary so that stickleg
/// runs from any directory; `models/leg.json` is the same file.
pub const BUILTIN_LEG: &str = include_str!("../../models/leg.json");

/// Deserialises JSON text, naming the JSON path of the first error. Text
/// after the document and a key given twice in one object are errors too
/// (serde would ignore the first and keep the last value of a map).
pub(crate) fn from_json<T: serde::de::DeserializeOwned>(
    text: &str,
    label: &str,
) -> Result<T, ModelError> {
    let parse_error = |path: String, message: String| ModelError::Parse {
        file: label.to_string(),
        path,
        message,
    };
    if let Some((path, key)) = duplicate_key(text) {
        return Err(parse_error(
            path,
            format!("key \"{key}\" appears twice in one object"),
        ));
    }
    let de = &mut serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        // serde_path_to_error writes "?" when the error precedes any field,
        // "." for a field missing from the document itself.
        let path = match e.path().to_string() {
            p if p == "?" || p == "." => "(document)".to_string(),
            p => p,
        };
        parse_error(path, e.into_inner().to_string())
    })?;
    de.end().map_err(|e| {
        parse_error(
            "(document)".into(),
            format!("text after the JSON document: {e}"),
        )
    })?;
    Ok(value)
}

/// The JSON path and name of the first key that appears twice in one
/// object, if any (unparseable text is left to the real parser).
fn duplicate_key(text: &str) -> Option<(String, String)> {
    use serde::de::{DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
    use std::cell::RefCell;

    struct Walk<'a> {
        path: String,
        found: &'a RefCell<Option<(String, String)>>,
    }
    impl<'de> DeserializeSeed<'de> for Walk<'_> {
        type Value = ();
        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
            d.deserialize_any(self)
        }
    }
    impl<'de> Visitor<'de> for Walk<'_> {
        type Value = ();
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("any JSON value")
        }
        fn visit_bool<E>(self, _: bool) -> Result<(), E> {
            Ok(())
        }
        fn visit_i64<E>(self, _: i64) -> Result<(), E> {
            Ok(())
        }
        fn visit_u64<E>(self, _: u64) -> Result<(), E> {
            Ok(())
        }
        fn visit_f64<E>(self, _: f64) -> Result<(), E> {
            Ok(())
        }
        fn visit_str<E>(self, _: &str) -> Result<(), E> {
            Ok(())
        }
        fn visit_unit<E>(self) -> Result<(), E> {
            Ok(())
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
            let mut i = 0;
            while seq
                .next_element_seed(Walk {
                    path: format!("{}[{i}]", self.path),
                    found: self.found,
                })?
                .is_some()
            {
                i += 1;
            }
            Ok(())
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
            let mut seen = std::collections::HashSet::new();
            while let Some(key) = map.next_key::<String>()? {
                let path = if self.path.is_empty() {
                    key.clone()
                } else {
                    format!("{}.{key}", self.path)
                };
                if !seen.insert(key.clone()) && self.found.borrow().is_none() {
                    *self.found.borrow_mut() = Some((path.clone(), key));
                }
                map.next_value_seed(Walk {
                    path,
                    found: self.found,
                })?;
            }
            Ok(())
        }
    }
    let found = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    let _ = Walk {
        path: String::new(),
        found: &found,
    }
    .deserialize(&mut de);
    found.into_inner()
}

/// Largest model or scenario file read \[bytes\]. The reference model is
/// 60 kB; anything this size is not a model file (`/dev/zero` would be read
/// until memory runs out).
pub const MAX_INPUT_BYTES: u64 = 16 * 1024 * 1024;

/// Reads a model or scenario file, refusing one larger than [`MAX_INPUT_BYTES`].
pub(crate) fn read_input(path: &Path) -> Result<String, ModelError> {
    crate::files::read_text_bounded(path, MAX_INPUT_BYTES).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses and validates model-file text; `label` names it in errors.
pub fn parse(text: &str, label: &str) -> Result<Model, ModelError> {
    parse_with(text, label, &Registry::standard())
}

/// [`parse`] with the neuron kinds of `kinds` (the standard ones and any
/// registered beside them).
pub fn parse_with(text: &str, label: &str, kinds: &Registry) -> Result<Model, ModelError> {
    parse_extended(text, label, kinds, &crate::joint::Registry::standard())
}

/// [`parse_with`] with the joint mechanics of `mechanisms` too (the hinge,
/// the lever and any registered beside them), for a `joints` table that
/// names a mechanics of its own.
pub fn parse_extended(
    text: &str,
    label: &str,
    kinds: &Registry,
    mechanisms: &crate::joint::Registry,
) -> Result<Model, ModelError> {
    let (file, first_format) = file_from_text(text, label)?;
    let model = validate::validate(file, label, kinds, mechanisms);
    if !first_format {
        return model;
    }
    let mut model = model.map_err(|e| e.map_path(schema::v1::first_format_path))?;
    model.note = Some(format!(
        "{label} is a {} file: read as {FORMAT}, its PR and LD joints the first two `joints` entries; `stickleg upgrade {label} --write` rewrites it in the current format",
        schema::v1::FORMAT
    ));
    Ok(model)
}

/// A model file's text parsed in the current format, and whether it was
/// in the first one (then migrated: [`schema::v1::migrate`]); errors name
/// the path in the text.
pub fn file_from_text(text: &str, label: &str) -> Result<(ModelFile, bool), ModelError> {
    #[derive(serde::Deserialize)]
    struct Format {
        format: Option<String>,
    }
    let at_format = |message: String| ModelError::Parse {
        file: label.to_string(),
        path: "format".into(),
        message,
    };
    match serde_json::from_str::<Format>(text) {
        // A scenario given where a model is expected: say so, rather than
        // "unknown field `model`".
        Ok(Format { format: Some(f) }) if f.starts_with("stickleg-scenario/") => Err(at_format(
            format!("is a scenario file (\"{f}\"), not a model file; give the model it names in `model`, or the scenario to a command that takes one (run, settle)"),
        )),
        // Not JSON at all (cut short, a comma missing): say that, in either
        // format, rather than what the current layout makes of the part
        // before the break ("unknown field `pr`" for a first-format file).
        Err(e) if e.is_syntax() || e.is_eof() => Err(from_json::<serde_json::Value>(text, label)
            .err()
            .unwrap_or_else(|| at_format(e.to_string()))),
        Ok(Format { format: Some(f) }) if f == schema::v1::FORMAT => {
            match from_json::<schema::v1::ModelFile>(text, label) {
                Ok(old) => Ok((schema::v1::migrate(old), true)),
                // The current layout under the old tag.
                Err(_) if from_json::<ModelFile>(text, label).is_ok() => Err(at_format(format!(
                    "says \"{f}\", but the file is laid out as \"{FORMAT}\" (the paper's joints in `joints`); write \"{FORMAT}\""
                ))),
                Err(e) => Err(e),
            }
        }
        _ => Ok((from_json(text, label)?, false)),
    }
}

/// A model file in either format, in the current one (as a run record
/// written before the second format holds it).
pub fn deserialize_any_format<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<ModelFile, D::Error> {
    use serde::de::Error;
    use serde::Deserialize;
    let v = serde_json::Value::deserialize(d)?;
    if v.get("format").and_then(serde_json::Value::as_str) == Some(schema::v1::FORMAT) {
        let old: schema::v1::ModelFile = serde_json::from_value(v).map_err(D::Error::custom)?;
        Ok(schema::v1::migrate(old))
    } else {
        serde_json::from_value(v).map_err(D::Error::custom)
    }
}

/// A model file's text as the current format's JSON (overrides and batch
/// paths are applied to it), and whether it was in the first format.
pub fn file_value(text: &str, label: &str) -> Result<(serde_json::Value, bool), ModelError> {
    refuse_body_text(text, label)?;
    let (file, first_format) = file_from_text(text, label)?;
    let value = serde_json::to_value(&file).expect("a model file serialises");
    Ok((value, first_format))
}

/// An override or batch path in the current format: a first-format path of
/// the paper's joints (`mechanics.pr.b_v`) by its alias, and, in a file of
/// the first format, a further joint by index (`joints[0]`, the third
/// joint there) shifted past the paper's two.
pub fn current_path(path: &str, first_format: bool) -> String {
    if let Some(p) = schema::v1::current_path(path) {
        return p;
    }
    match first_format {
        true => schema::v1::further_joint_path(path).unwrap_or_else(|| path.to_string()),
        false => path.to_string(),
    }
}

/// Validates a model file already in memory (e.g. one a study edited).
pub fn from_file(file: ModelFile, label: &str) -> Result<Model, ModelError> {
    validate::validate(
        file,
        label,
        &Registry::standard(),
        &crate::joint::Registry::standard(),
    )
}

/// Reads, parses and validates a model file.
pub fn load(path: &Path) -> Result<Model, ModelError> {
    let text = read_input(path)?;
    let label = path.display().to_string();
    refuse_body_text(&text, &label)?;
    parse(&text, &label)
}

/// An error for a body file's text where one leg's model file is needed.
fn refuse_body_text(text: &str, label: &str) -> Result<(), ModelError> {
    if body::is_body_text(text) {
        return Err(ModelError::Invalid {
            file: label.to_string(),
            path: "(document)".into(),
            rule: "is a body file, where one leg's model file is needed (give one of its \
                   legs' model files)"
                .into(),
            got: "a body file".into(),
        });
    }
    Ok(())
}

/// The built-in reference model.
pub fn builtin() -> Model {
    parse(BUILTIN_LEG, "models/leg.json")
        .expect("the built-in model file is valid (checked by tests)")
}

/// Keys of a model file that document a number without changing it.
pub const DOCUMENTATION_KEYS: [&str; 3] = ["source", "provenance", "description"];

/// The sha256 of a model file's *numbers*: the JSON with every
/// [`DOCUMENTATION_KEYS`] entry removed, written canonically (keys sorted,
/// no spaces). Editing a citation or a description leaves it unchanged;
/// changing a value, a unit, a name or a connection changes it. Golden
/// files and run.json name the model by it. A first-format file hashes as
/// its upgrade does (`stickleg upgrade`), so both name the same numbers. `None` for text that is not JSON.
pub fn numbers_sha256(text: &str) -> Option<String> {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.retain(|k, _| !DOCUMENTATION_KEYS.contains(&k.as_str()));
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value = serde_json::from_str(text).ok()?;
    // A first-format model file has the numbers of its upgrade.
    if v.get("format").and_then(serde_json::Value::as_str) == Some(schema::v1::FORMAT) {
        if let Ok((file, _)) = file_from_text(text, "") {
            v = serde_json::to_value(file).ok()?;
        }
    }
    strip(&mut v);
    // serde_json's map is ordered by key (no preserve_order feature).
    Some(crate::hash::sha256_hex(&serde_json::to_string(&v).ok()?))
}

#[cfg(test)]
mod numbers_hash_tests {
    #[test]
    fn a_citation_edit_keeps_the_hash_and_a_value_edit_changes_it() {
        let text = super::BUILTIN_LEG;
        let h = super::numbers_sha256(text).unwrap();
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        let pretty = serde_json::to_string_pretty(&v).unwrap();
        assert_eq!(
            super::numbers_sha256(&pretty).unwrap(),
            h,
            "layout does not count"
        );
        let cited = text.replacen("\"source\": \"", "\"source\": \"edited: ", 1);
        assert_ne!(cited, text);
        assert_eq!(super::numbers_sha256(&cited).unwrap(), h);
        let mut changed: serde_json::Value = v.clone();
        let m = &mut changed["mechanics"];
        let key = m.as_object().unwrap().keys().next().unwrap().clone();
        let old = m[&key]["value"].as_f64().unwrap();
        m[&key]["value"] = serde_json::json!(old * 1.000001);
        assert_ne!(super::numbers_sha256(&changed.to_string()).unwrap(), h);
    }
}
