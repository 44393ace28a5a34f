//! Parameters by their path in the model or scenario file.
//!
//! A path is dot-separated keys; an array element is `[i]`, or, in the
//! model's named lists (`neurons`, `drives`), its name:
//! `neurons.IN2.parameters.g_NaP`, `drives.gapp3.g`, `connections[3].g`,
//! `neuron_types.cpg.tau_h_max`, `coupling.ap_duration`,
//! `commands\[1\].t_ms`. A path ending at a parameter (`{value, unit, …}`)
//! sets its value; one ending at a number sets the number. A neuron
//! parameter its kind's defaults supply is copied into the neuron first.

use serde_json::Value;

/// Which file a path addresses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    Model,
    Scenario,
}

/// The scenario file's keys; every other path is in the model file.
const SCENARIO_KEYS: [&str; 5] = [
    "commands",
    "t_end_ms",
    "alpha0_deg",
    "beta0_deg",
    "further_angles_deg",
];

/// Which file `path` is in.
pub fn target_of(path: &str) -> Target {
    let first = path.split(['.', '[']).next().unwrap_or("");
    if SCENARIO_KEYS.contains(&first) {
        Target::Scenario
    } else {
        Target::Model
    }
}

/// One step of a path: a key, or an index into an array.
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

fn steps(path: &str) -> Result<Vec<Step<'_>>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            out.push(Step::Key(key));
        }
        for idx in rest.split('[').filter(|s| !s.is_empty()) {
            let i = idx
                .strip_suffix(']')
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| format!("`[{idx}` is not an index like [2]"))?;
            out.push(Step::Index(i));
        }
        if key.is_empty() && rest.is_empty() {
            return Err("has an empty segment".into());
        }
    }
    Ok(out)
}

/// The number or parameter at `path` in `root`, created from the kind's
/// default for a neuron parameter (`types` is the model's neuron_types),
/// and its JSON pointer in `root` (array elements by index).
fn locate<'v>(
    root: &'v mut Value,
    path: &str,
    types: &Value,
) -> Result<(&'v mut Value, String), String> {
    let steps = steps(path)?;
    let mut pointer = String::new();
    let mut cur = root;
    let mut kind: Option<String> = None;
    for (i, step) in steps.iter().enumerate() {
        let last = i + 1 == steps.len();
        cur = match step {
            Step::Index(k) => {
                pointer.push_str(&format!("/{k}"));
                cur.as_array_mut()
                    .and_then(|a| a.get_mut(*k))
                    .ok_or_else(|| format!("has no element [{k}] there"))?
            }
            Step::Key(key) => {
                if cur.is_array() {
                    let array = cur.as_array_mut().expect("an array");
                    let at = array
                        .iter()
                        .position(|x| x.get("name").and_then(Value::as_str) == Some(key))
                        .ok_or_else(|| format!("names no element \"{key}\" there"))?;
                    pointer.push_str(&format!("/{at}"));
                    let el = &mut array[at];
                    kind = el.get("kind").and_then(Value::as_str).map(str::to_string);
                    el
                } else {
                    pointer.push_str(&format!("/{}", key.replace('~', "~0").replace('/', "~1")));
                    let obj = cur
                        .as_object_mut()
                        .ok_or_else(|| format!("goes through a value that has no key \"{key}\""))?;
                    if !obj.contains_key(*key) {
                        // A neuron parameter its kind's defaults give.
                        let default = kind
                            .as_deref()
                            .and_then(|k| types.get(k)?.get(*key))
                            .filter(|_| last);
                        match default {
                            Some(d) => {
                                obj.insert(key.to_string(), d.clone());
                            }
                            None => return Err(format!("has no key \"{key}\" there")),
                        }
                    }
                    obj.get_mut(*key).expect("present")
                }
            }
        };
    }
    // A parameter and its `value` are one number.
    if cur.get("value").is_some_and(Value::is_number) {
        pointer.push_str("/value");
    }
    Ok((cur, pointer))
}

/// The JSON pointer of the number `path` sets in `root`
/// (`/neurons/5/parameters/g_NaP/value`): two paths that name one number
/// (`drives.gapp3.g` and `drives[2].g.value`) have the same pointer.
pub fn pointer(root: &Value, path: &str) -> Result<String, String> {
    let mut copy = root.clone();
    let types = root.get("neuron_types").cloned().unwrap_or(Value::Null);
    locate(&mut copy, path, &types).map(|(_, p)| p)
}

/// The value at `path` in `root` (a number, or a parameter's value).
pub fn get(root: &Value, path: &str) -> Result<f64, String> {
    let mut copy = root.clone();
    let (v, _) = locate(&mut copy, path, &root["neuron_types"])?;
    number_of(v).ok_or_else(|| "is not a number or a parameter".to_string())
}

fn number_of(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::Object(o) => o.get("value").and_then(Value::as_f64),
        _ => None,
    }
}

/// Sets the value at `path` in `root` to `x`.
pub fn apply(root: &mut Value, path: &str, x: f64) -> Result<(), String> {
    let types = root.get("neuron_types").cloned().unwrap_or(Value::Null);
    let (v, _) = locate(root, path, &types)?;
    match v {
        Value::Number(_) => *v = x.into(),
        Value::Object(o) if o.get("value").is_some_and(Value::is_number) => {
            o.insert("value".into(), x.into());
        }
        _ => return Err("is not a number or a parameter".into()),
    }
    Ok(())
}
