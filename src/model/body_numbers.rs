//! A body's numbers by path, as a batch or Python's `overrides` address
//! them: `legs.NAME.PATH` is a number of leg NAME's model file (PATH as a
//! leg's own paths are spelt: `legs.hind.drives.gapp3.g`), changed through
//! that leg's `overrides`; any other path is the body file's own
//! (`pathways.hind_contact_to_middle.g`, `pathways[1].when.test.angle_above`).

use serde_json::Value;

use super::body::Body;
use super::paths;

/// A leg path's leg name and its path in the leg's model file.
pub fn leg_path(path: &str) -> Option<(&str, &str)> {
    path.strip_prefix("legs.")?.split_once('.')
}

/// Sets `path` to `x` in a body file's JSON: a leg's number as that leg's
/// override (checked against its model when the body is read again), any
/// other as [`paths::apply`] sets it.
pub fn apply(body: &mut Value, path: &str, x: f64) -> Result<(), String> {
    let Some((leg, own)) = leg_path(path) else {
        return paths::apply(body, path, x);
    };
    let legs = body
        .get_mut("legs")
        .and_then(Value::as_array_mut)
        .ok_or("has no legs there")?;
    let names: Vec<String> = (legs.iter())
        .filter_map(|l| l.get("name")?.as_str().map(String::from))
        .collect();
    let entry = (legs.iter_mut())
        .find(|l| l.get("name").and_then(Value::as_str) == Some(leg))
        .ok_or_else(|| format!("names no leg \"{leg}\" (the body's: {})", names.join(", ")))?;
    let obj = entry.as_object_mut().ok_or("a leg that is no object")?;
    let overrides = obj
        .entry("overrides")
        .or_insert_with(|| Value::Object(Default::default()));
    let map = overrides
        .as_object_mut()
        .ok_or("a leg whose overrides are no object")?;
    map.insert(own.to_string(), x.into());
    Ok(())
}

impl Body {
    /// The number `path` names: a leg's (from its model as the body runs
    /// it, overrides applied) or the body file's own.
    pub fn number(&self, path: &str) -> Result<f64, String> {
        let (value, at) = self.place(path)?;
        paths::get(&value, at)
    }

    /// The JSON pointer of the number `path` names, unique per number: a
    /// leg's is `/legs/{k}` and its pointer in the leg's model file.
    pub fn pointer(&self, path: &str) -> Result<String, String> {
        let (value, at) = self.place(path)?;
        let inner = paths::pointer(&value, at)?;
        Ok(match leg_path(path) {
            Some((leg, _)) => {
                let k = self.legs.iter().position(|l| l.name == leg).unwrap_or(0);
                format!("/legs/{k}{inner}")
            }
            None => inner,
        })
    }

    /// The JSON a path is read in, and the path there.
    fn place<'p>(&self, path: &'p str) -> Result<(Value, &'p str), String> {
        match leg_path(path) {
            Some((leg, own)) => {
                let l = (self.legs.iter().find(|l| l.name == leg)).ok_or_else(|| {
                    let names: Vec<&str> = self.legs.iter().map(|l| l.name.as_str()).collect();
                    format!("names no leg \"{leg}\" (the body's: {})", names.join(", "))
                })?;
                let value = serde_json::to_value(&l.model.file).expect("a model file is JSON");
                Ok((value, own))
            }
            None => Ok((
                serde_json::to_value(&self.file).expect("a body file is JSON"),
                path,
            )),
        }
    }
}
