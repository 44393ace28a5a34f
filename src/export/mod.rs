//! Exporters: the model in other simulators' formats, generated from the
//! loaded and lowered model, never from a second copy of its equations.
//!
//! [`document()`] turns a scenario into a format-free [`Document`] (quantities
//! with units, rules, events); [`sbml`] writes it as SBML Level 3 Version 1
//! core. Each neuron kind gives its equations as expression trees
//! ([`crate::neuron::Kind::expressions`]), and a test evaluates the
//! document's rate rules against the Rust right-hand side.

mod body;
pub mod coupling;
pub mod document;
pub mod mechanics;
pub mod network;
pub mod neuron;
pub mod nmodl;
pub mod params;
pub mod sbml;
pub mod sedml;
pub mod units;

pub use document::{sbml_id, Document, Quantity};

use crate::expr::{named, Expr};
use crate::model::{ModelError, Scenario};

#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("neuron {neuron}: kind {kind} states no expressions, so it cannot be exported")]
    Kind { neuron: String, kind: String },
    #[error(
        "joint {joint}: mechanics {mechanics} states no expressions, so it cannot be exported"
    )]
    Mechanics { joint: String, mechanics: String },
    #[error("{path}: unit \"{unit}\" has no SBML unit definition in stickleg's exporter")]
    Unit { path: String, unit: String },
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// The scenario's model, start and commands as one document.
pub fn document(scenario: &Scenario) -> Result<Document, ExportError> {
    let model = &scenario.model;
    if let Some(body) = &model.body {
        return body::document(scenario, body);
    }
    model.closed_loop()?;
    // A joint the export cannot write is named before any of its numbers.
    if let Some(j) = (model.joints.iter()).find(|j| j.mechanics.expressions().is_none()) {
        return Err(ExportError::Mechanics {
            joint: j.name.clone(),
            mechanics: j.mechanics.name().into(),
        });
    }
    let mut doc = Document {
        id: sbml_id(&format!("stickleg_{}", scenario.file.name)),
        name: format!("{} ({})", scenario.file.name, model.file.name),
        description: model.file.description.clone(),
        numbers_sha256: crate::model::numbers_sha256(&scenario.model_text).unwrap_or_default(),
        ..Document::default()
    };
    parameters(scenario, &mut doc)?;
    let rest = scenario.file.start.is_none();
    states(scenario, &mut doc);
    inputs(scenario, &mut doc);
    network::add(model, &mut doc, rest)?;
    let k_start = start_moduli(scenario, &mut doc);
    coupling::add(scenario, &mut doc, k_start);
    mechanics::add(&mut doc, &model.joints)?;
    Ok(doc)
}

/// Every parameter of the model file, and the scenario's numbers.
fn parameters(scenario: &Scenario, doc: &mut Document) -> Result<(), ExportError> {
    for p in params::collect(&scenario.model.file) {
        let unit = if p.path == "mechanics.inertia_scale" {
            "D4 inertia scale"
        } else {
            units::UNITS
                .iter()
                .find(|u| u.stickleg == p.unit)
                .map(|u| u.stickleg)
                .ok_or_else(|| ExportError::Unit {
                    path: p.path.clone(),
                    unit: p.unit.clone(),
                })?
        };
        doc.quantities.push(Quantity {
            id: sbml_id(&p.path),
            name: p.path.clone(),
            unit,
            value: Some(p.value),
            constant: true,
            notes: format!("{}: {}", p.provenance, p.source),
        });
    }
    let file = &scenario.file;
    let scenario_number = |path: String, unit, value| Quantity {
        id: sbml_id(&path),
        name: path,
        unit,
        value: Some(value),
        constant: true,
        notes: format!("scenario {}", file.name),
    };
    doc.quantities
        .push(scenario_number("t_end_ms".into(), "ms", file.t_end_ms));
    for (k, c) in file.commands.iter().enumerate().skip(1) {
        doc.quantities
            .push(scenario_number(format!("commands[{k}].t_ms"), "ms", c.t_ms));
    }
    Ok(())
}

/// Every state, at the scenario's settled start or (no `start`) at rest,
/// the neurons' rest values then coming from initial assignments.
fn states(scenario: &Scenario, doc: &mut Document) {
    let file = &scenario.file;
    let mut names = scenario.model.network.state_names();
    names.extend(crate::model::joint::state_names(&scenario.model.joints));
    let at_rest: Vec<f64> = (scenario.start_angles().into_iter())
        .flat_map(|a| [a, 0.0])
        .collect();
    let n_neuronal = scenario.model.network.n_states;
    for (i, (name, unit)) in names.into_iter().enumerate() {
        let value = match &file.start {
            Some(s) => s.state.get(&name).copied(),
            None => (i >= n_neuronal).then(|| at_rest[i - n_neuronal]),
        };
        doc.quantities.push(Quantity {
            id: sbml_id(&name),
            name,
            unit,
            value,
            constant: false,
            notes: "state".into(),
        });
    }
}

/// The switched inputs' levels at t = 0, as stickleg's driver sets them.
fn inputs(scenario: &Scenario, doc: &mut Document) {
    let model = &scenario.model;
    let cells = model.closed_loop().expect("checked above");
    let net = &model.network;
    let first = scenario.file.commands[0].direction;
    for (k, name) in net.inputs.iter().enumerate() {
        let on = if k == cells.beta_trigger() {
            scenario.file.beta0_deg.to_radians() < model.mechanics.ld.beta_trigger
        } else if k == cells.forward() {
            first == crate::model::Direction::Forward
        } else if k == cells.backward() {
            first == crate::model::Direction::Backward
        } else {
            false
        };
        doc.quantities.push(Quantity {
            id: network::input_id(name),
            name: format!("input {name}"),
            unit: "1",
            value: Some(if on { 1.0 } else { 0.0 }),
            constant: false,
            notes: "level of a switched input: 1 on, 0 off".into(),
        });
    }
}

/// The moduli at t = 0: the settled start's (as scenario quantities), or
/// the stationary pair of the end position nearer the start posture.
fn start_moduli(scenario: &Scenario, doc: &mut Document) -> Vec<Expr> {
    if let Some(s) = &scenario.file.start {
        let keys = crate::model::joint::moduli_keys(&scenario.model.joints);
        let values = (s.moduli.ordered(&keys)).expect("a checked start has every muscle's modulus");
        return keys
            .into_iter()
            .zip(values)
            .map(|(key, v)| {
                let path = format!("start.moduli.{key}");
                doc.quantities.push(Quantity {
                    id: sbml_id(&path),
                    name: path.clone(),
                    unit: "mN/mm^2",
                    value: Some(v),
                    constant: true,
                    notes: format!("scenario {}: settled start", scenario.file.name),
                });
                named(sbml_id(&path))
            })
            .collect();
    }
    let mut k = Vec::with_capacity(2 * scenario.model.joints.len());
    for (joint, angle) in scenario.model.joints.iter().zip(scenario.start_angles()) {
        let posture = joint.nearer_posture_index(angle);
        for m in 0..joint.muscles.len() {
            k.push(coupling::posture_modulus(joint, posture, m));
        }
    }
    k
}
