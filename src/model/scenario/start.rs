//! A scenario's settled start: the whole state and the moduli at t = 0.

use serde::{Deserialize, Serialize};

use super::{Model, ModelError, ScenarioFile};

/// The state a scenario starts from, taken from a run at a moment when no
/// motoneuron AP is in progress (so the moduli only decay from their
/// values, and the closed form of Eqs. 3–4 restarts exactly).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartState {
    /// How it was obtained: the command that computed it and its rule.
    pub procedure: String,
    /// Every state variable by its name (`stickleg describe`), in its unit
    /// (mV, 1, rad, rad/s).
    pub state: std::collections::BTreeMap<String, f64>,
    /// The muscle moduli at the start [mN/mm²].
    pub moduli: StartModuli,
}

/// The moduli [mN/mm²] by key (`k_pro`, … one per joint muscle,
/// [`crate::model::joint::moduli_keys`]), in the leg's muscle order: a JSON
/// object whose keys keep the order they are written and read in.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StartModuli(pub Vec<(String, f64)>);

impl StartModuli {
    /// `values` under `keys`, pairwise.
    pub fn of(keys: &[String], values: &[f64]) -> StartModuli {
        StartModuli(keys.iter().cloned().zip(values.iter().copied()).collect())
    }

    pub fn get(&self, key: &str) -> Option<f64> {
        self.0.iter().find(|(k, _)| k == key).map(|&(_, v)| v)
    }

    /// The values in the order of `keys` (every key present, checked when
    /// the scenario was read).
    pub fn ordered(&self, keys: &[String]) -> Option<Vec<f64>> {
        keys.iter().map(|k| self.get(k)).collect()
    }
}

impl Serialize for StartModuli {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for StartModuli {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct InOrder;
        impl<'de> serde::de::Visitor<'de> for InOrder {
            type Value = StartModuli;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object of moduli by key (k_pro, k_ret, ...)")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<StartModuli, A::Error> {
                let mut v = Vec::new();
                while let Some(entry) = m.next_entry::<String, f64>()? {
                    v.push(entry);
                }
                Ok(StartModuli(v))
            }
        }
        d.deserialize_map(InOrder)
    }
}

/// A settled start: one modulus per joint muscle of `model`, each finite
/// and >= 0, every state finite, and the angles the same as the file's
/// alpha0_deg and beta0_deg.
pub(super) fn check_start(
    file: &ScenarioFile,
    s: &StartState,
    label: &str,
    model: &Model,
) -> Result<(), ModelError> {
    let bad =
        |path: &str, rule: &str, got: String| Err(ModelError::invalid(label, path, rule, got));
    let keys = crate::model::joint::moduli_keys(&model.joints);
    if let Some((k, _)) = s.moduli.0.iter().find(|(k, _)| !keys.contains(k)) {
        return bad(
            &format!("start.moduli.{k}"),
            &format!(
                "is not a muscle's modulus of the model ({})",
                keys.join(", ")
            ),
            "an unknown key".into(),
        );
    }
    for k in &keys {
        let Some(v) = s.moduli.get(k) else {
            return bad(
                &format!("start.moduli.{k}"),
                "must be given (one modulus per muscle of the model)",
                "nothing".into(),
            );
        };
        if !(v.is_finite() && v >= 0.0) {
            return bad(
                &format!("start.moduli.{k}"),
                "must be finite and >= 0 [mN/mm²]",
                v.to_string(),
            );
        }
    }
    if let Some((k, v)) = s.state.iter().find(|(_, v)| !v.is_finite()) {
        return bad(&format!("start.state.{k}"), "must be finite", v.to_string());
    }
    // A further joint's angle, which no `*_deg` field repeats: a walking
    // leg overshoots its postures, but not the joint's range (0, 180) deg.
    let first_two = if model.is_body() { 0 } else { 2 };
    for joint in model.joints.iter().skip(first_two) {
        let name = &joint.angle;
        if let Some(&rad) = s.state.get(name) {
            if !(rad > 0.0 && rad < std::f64::consts::PI) {
                return bad(
                    &format!("start.state.{name}"),
                    "must lie strictly between 0 and pi rad (0 and 180 deg), the joint's range",
                    format!("{rad} rad ({} deg)", rad.to_degrees()),
                );
            }
        }
    }
    // A body's alpha0_deg and beta0_deg are its first leg's angles.
    let [alpha, beta] = [0, 1].map(|j| model.joints[j].angle.clone());
    for (key, name, deg) in [
        ("alpha0_deg", alpha.as_str(), file.alpha0_deg),
        ("beta0_deg", beta.as_str(), file.beta0_deg),
    ] {
        let Some(&rad) = s.state.get(name) else {
            return bad(
                &format!("start.state.{name}"),
                "must be given (every state variable is)",
                "nothing".into(),
            );
        };
        if (rad.to_degrees() - deg).abs() > 1e-9 * deg.abs().max(1.0) {
            return bad(
                key,
                &format!(
                    "must be start.state.{name} in degrees ({} deg)",
                    rad.to_degrees()
                ),
                deg.to_string(),
            );
        }
    }
    Ok(())
}
