//! The names a leg's joints give its trace, spike table and exports, each
//! given once.

use super::Checker;
use crate::model::error::ModelError;
use crate::model::joint::Joint;

/// The trace columns the joints give (`t_ms`, then per joint `{angle}_deg`,
/// the states `{angle}` and `{angle}_dot`, per muscle `k_{column}` and
/// `F_{column}`, and `trigger`) are all distinct: a joint whose names would
/// repeat one (an angle `t_ms`, `alpha_deg`, `beta_dot` or `F_flx`) is
/// refused at the name that adds it. Neuron states have a dot in their
/// names (`C1.V`), so they never meet these.
pub(super) fn distinct(c: &Checker, joints: &[Joint]) -> Result<(), ModelError> {
    // (column, the JSON path that gives it, the value there)
    let mut seen: Vec<(String, String, String)> = ["t_ms", "trigger"]
        .map(|n| (n.to_string(), String::new(), String::new()))
        .to_vec();
    for (i, j) in joints.iter().enumerate() {
        let angle = &j.angle;
        // The muscles' columns first: an angle named like one of them is
        // refused at the angle, the odd name.
        let mut add: Vec<(String, String, String)> = Vec::new();
        for (m, mu) in j.muscles.iter().enumerate() {
            for col in [format!("k_{}", mu.column), format!("F_{}", mu.column)] {
                let path = format!("joints[{i}].muscles[{m}].motoneuron");
                add.push((col, path, mu.motoneuron.clone()));
            }
        }
        for col in [
            format!("{angle}_deg"),
            angle.clone(),
            format!("{angle}_dot"),
        ] {
            add.push((col, format!("joints[{i}].angle"), angle.clone()));
        }
        for (col, path, value) in add {
            if let Some((_, first, _)) = seen.iter().find(|(s, _, _)| *s == col) {
                let by = if first.is_empty() {
                    "a fixed column".to_string()
                } else {
                    format!("given by {first}")
                };
                return Err(c.invalid(
                    &path,
                    format!(
                        "gives the trace column \"{col}\", which is already {by}; choose another name"
                    ),
                    format!("\"{value}\""),
                ));
            }
            seen.push((col, path, value));
        }
    }
    Ok(())
}
