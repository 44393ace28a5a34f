//! A body's scenario and its legs: the commands' `legs` checked, and one
//! leg of it run alone (for `bench`, which times a body against its leg in
//! one invocation, and for any comparison of a leg in its body with the
//! same leg without the others).

use super::{Model, ModelError, Scenario, ScenarioFile};

impl Scenario {
    /// Leg `i` of this body's scenario as a scenario of its own: the leg's
    /// model, the same length, the same rest start angles (those
    /// `further_angles_deg` names for this leg, unprefixed), its part of a
    /// settled start, and the commands that reach it (every command that
    /// names no leg, or names this one). Its texts (which records hash) are
    /// left empty: nothing records it. `None` for a leg's scenario or an
    /// index past the legs.
    pub fn leg_alone(&self, i: usize) -> Option<Scenario> {
        let body = self.model.body.as_deref()?;
        let leg = body.legs.get(i)?;
        let prefix = format!("{}.", leg.name);
        let own = |k: &String| k.strip_prefix(&prefix).map(String::from);
        let mut file: ScenarioFile = self.file.clone();
        file.name = format!("{} ({} alone)", self.file.name, leg.name);
        file.model = leg.model_path.display().to_string();
        let named: Vec<(String, f64)> = (self.file.further_angles_deg.iter())
            .filter_map(|(k, &v)| own(k).map(|k| (k, v)))
            .collect();
        file.further_angles_deg.clear();
        for (k, v) in named {
            match k.as_str() {
                "alpha" => file.alpha0_deg = v,
                "beta" => file.beta0_deg = v,
                _ => drop(file.further_angles_deg.insert(k, v)),
            }
        }
        if let Some(start) = &mut file.start {
            start.state = (start.state.iter())
                .filter_map(|(k, &v)| own(k).map(|k| (k, v)))
                .collect();
            start.moduli.0 = (start.moduli.0.iter())
                .filter_map(|(k, v)| own(k).map(|k| (k, *v)))
                .collect();
            let rad = |name: &str| start.state.get(name).copied().unwrap_or(f64::NAN);
            file.alpha0_deg = rad("alpha").to_degrees();
            file.beta0_deg = rad("beta").to_degrees();
        }
        file.commands = (self.file.commands.iter())
            .filter(|c| c.legs.is_empty() || c.legs.contains(&leg.name))
            .map(|c| super::CommandSpec {
                legs: Vec::new(),
                ..c.clone()
            })
            .collect();
        Some(Scenario {
            file,
            model_path: Some(leg.model_path.clone()),
            model_text: String::new(),
            model: leg.model.clone(),
            scenario_text: String::new(),
            overrides: self.overrides.clone(),
        })
    }
}

/// Each command's `legs`: a body's legs, each once; none for a leg's model
/// and none in the first command (which starts every leg).
pub(super) fn check_command_legs(
    file: &ScenarioFile,
    label: &str,
    model: &Model,
) -> Result<(), ModelError> {
    let names: Vec<&str> = match &model.body {
        Some(b) => b.legs.iter().map(|l| l.name.as_str()).collect(),
        None => Vec::new(),
    };
    for (i, c) in file.commands.iter().enumerate() {
        for (k, leg) in c.legs.iter().enumerate() {
            let path = format!("commands[{i}].legs[{k}]");
            let rule = if !model.is_body() {
                "names a leg of a body; this scenario runs one leg's model".to_string()
            } else if i == 0 {
                "must be left out in the first command, which starts every leg".to_string()
            } else if !names.contains(&leg.as_str()) {
                format!("must name a leg of the body ({})", names.join(", "))
            } else if c.legs[..k].contains(leg) {
                "names a leg twice".to_string()
            } else {
                continue;
            };
            return Err(ModelError::invalid(
                label,
                &path,
                &rule,
                format!("\"{leg}\""),
            ));
        }
    }
    Ok(())
}
