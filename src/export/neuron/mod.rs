//! The model for NEURON: NMODL mechanisms, the lowered model as JSON and a
//! Python builder that makes the cells, connects them, runs NEURON's global
//! CVODE and writes stickleg's trace.csv and spikes.csv (docs/export.md).
//!
//! Generated from the same [`Document`] and kind expressions as the SBML
//! export: the neurons' mechanisms from their kinds' expressions
//! ([`cells`]), the leg from the document's rules and events ([`leg`]).

pub mod cells;
pub mod leg;

use std::collections::{BTreeMap, HashMap, HashSet};

use serde_json::{json, Value};

use super::document::{sbml_id, Document};
use super::ExportError;
use crate::model::network::Network;
use crate::model::Scenario;

/// The builder, the same for every model.
pub const BUILD_PY: &str = include_str!("build.py");
/// The JSON's format tag.
pub const MODEL_FORMAT: &str = "stickleg-neuron-model/1";

/// The exported folder's files: name → text.
pub fn folder(scenario: &Scenario) -> Result<BTreeMap<String, String>, ExportError> {
    let doc = super::document(scenario)?;
    let net = &scenario.model.network;
    let neuronal: HashSet<String> = net.state_names().iter().map(|(n, _)| sbml_id(n)).collect();
    let is_neuronal = |id: &str| neuronal.contains(id);
    let start = leg::values(&doc);
    let mut files = BTreeMap::new();
    for (i, kind) in net.kinds.iter().enumerate() {
        let name = format!("{}.mod", cells::kind_mechanism(&**kind));
        if files.contains_key(&name) {
            continue;
        }
        let text = cells::kind_text(&**kind, &net.params[i]).ok_or_else(|| ExportError::Kind {
            neuron: net.names[i].clone(),
            kind: kind.name().to_string(),
        })?;
        files.insert(name, text);
    }
    for (name, gated) in cells::SYNAPSES {
        files.insert(format!("{name}.mod"), cells::synapse_text(name, gated));
    }
    for (name, switched) in cells::DRIVES {
        files.insert(format!("{name}.mod"), cells::drive_text(name, switched));
    }
    let (leg_text, onsets) = leg::mechanism(&doc, &is_neuronal, &start);
    files.insert(format!("{}.mod", leg::MECHANISM), leg_text);
    let model = model_json(scenario, &doc, &start, &onsets);
    files.insert(
        "model.json".into(),
        serde_json::to_string_pretty(&model).expect("JSON") + "\n",
    );
    files.insert("build.py".into(), BUILD_PY.to_string());
    files.insert("README.md".into(), readme(scenario));
    Ok(files)
}

/// What build.py builds: every neuron with its parameters and start, the
/// connections, the leg's onsets and the trace's columns.
fn model_json(
    scenario: &Scenario,
    doc: &Document,
    start: &HashMap<String, f64>,
    onsets: &[leg::Onset],
) -> Value {
    let model = &scenario.model;
    let net = &model.network;
    let cells = model.closed_loop().expect("checked by the export");
    let mechanical: Vec<String> = crate::model::joint::state_names(&model.joints)
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    // Each leg variable's trace column: its stickleg name.
    let name_of = |id: &str| doc.quantity(id).map_or(id.to_string(), |q| q.name.clone());
    // The moduli and forces, which stickleg's trace.csv has after the
    // states (`k_pro`, or `front.k_pro` in a body).
    let traced: Vec<&String> = (doc.assignment_rules.iter())
        .map(|(id, _)| id)
        .filter(|id| {
            let own = name_of(id);
            let own = own.rsplit('.').next().unwrap_or("");
            own.starts_with("k_") || own.starts_with("F_")
        })
        .collect();
    // The sensors' input levels, each with its trace column.
    let sensors: Vec<(String, String)> = (cells.sensors.iter())
        .map(|s| {
            (
                super::network::input_id(&net.inputs[s.input]),
                s.name.clone(),
            )
        })
        .collect();
    let mut columns: BTreeMap<String, String> = BTreeMap::new();
    for n in &mechanical {
        columns.insert(sbml_id(n), n.clone());
    }
    for id in &traced {
        columns.insert(id.to_string(), name_of(id));
    }
    columns.extend(sensors.iter().cloned());
    json!({
        "format": MODEL_FORMAT,
        "stickleg": env!("CARGO_PKG_VERSION"),
        "scenario": scenario.file.name,
        "model": model.file.name,
        "numbers_sha256": doc.numbers_sha256,
        "t_end_ms": scenario.file.t_end_ms,
        "area_um2": 100.0,
        "neurons": neurons(net, start),
        "synapses": synapses(net),
        "drives": drives(net),
        "leg": {
            "mechanism": leg::MECHANISM,
            "states": mechanical.iter().map(|n| sbml_id(n)).collect::<Vec<_>>(),
            "rules": traced,
            "sensors": sensors.iter().map(|s| &s.0).collect::<Vec<_>>(),
            "columns": columns,
        },
        "onsets": onsets_json(net, onsets),
    })
}

/// Each neuron: its mechanism, capacitance, parameters and start.
fn neurons(net: &Network, start: &HashMap<String, f64>) -> Vec<Value> {
    let each = |((name, kind), p): ((&String, &crate::neuron::KindRef), &Vec<f64>)| {
        let parameters: BTreeMap<&str, f64> = kind
            .parameters()
            .iter()
            .zip(p)
            .skip(1)
            .map(|(f, v)| (f.name, *v))
            .collect();
        let states: Vec<Value> = kind
            .states()
            .iter()
            .map(|f| {
                let column = format!("{name}.{}", f.name);
                let start = start.get(&sbml_id(&column)).copied();
                json!({"name": f.name, "column": column, "unit": f.unit, "start": start})
            })
            .collect();
        json!({"name": name, "mechanism": cells::kind_mechanism(&**kind),
               "cm_uF_per_cm2": p[0], "parameters": parameters, "states": states})
    };
    net.names
        .iter()
        .zip(&net.kinds)
        .zip(&net.params)
        .map(each)
        .collect()
}

/// Each graded synapse with its mechanism's parameter names.
fn synapses(net: &Network) -> Vec<Value> {
    let name = |i: usize| net.names[i].clone();
    let p = cells::synapse_parameter;
    let each = |s: &crate::model::network::Synapse| {
        let mut parameters = json!({p("g"): s.g, p("reversal"): s.e_rev,
                                    p("threshold"): s.theta, p("slope"): s.sigma});
        let (mechanism, gate) = match s.gate {
            Some(g) => {
                parameters[p("gated_by.threshold")] = g.theta.into();
                parameters[p("gated_by.slope")] = g.sigma.into();
                (cells::SYNAPSES[1].0, Some(name(g.neuron)))
            }
            None => (cells::SYNAPSES[0].0, None),
        };
        json!({"mechanism": mechanism, "pre": name(s.pre), "post": name(s.post), "gate": gate,
               "parameters": parameters})
    };
    net.synapses.iter().map(each).collect()
}

/// Each drive; a switched one names the leg's variable holding its level.
fn drives(net: &Network) -> Vec<Value> {
    net.drives
        .iter()
        .map(|d| {
            let level = d.input.map(|k| super::network::input_id(&net.inputs[k]));
            let mechanism = cells::DRIVES[usize::from(level.is_some())].0;
            json!({"name": d.name, "mechanism": mechanism, "post": net.names[d.post], "level": level,
                   "parameters": {"g": d.g, "reversal": d.e_rev}})
        })
        .collect()
}

/// Each onset the leg receives: the NetCon's source, weight and threshold,
/// and the leg's counters that record accepted onsets.
fn onsets_json(net: &Network, onsets: &[leg::Onset]) -> Vec<Value> {
    onsets
        .iter()
        .map(|o| {
            let neuron = net
                .names
                .iter()
                .find(|n| sbml_id(&format!("{n}.V")) == o.voltage)
                .expect("an onset is on a neuron's V");
            json!({"neuron": neuron, "weight": o.weight, "threshold_mV": o.threshold,
                   "count": sbml_id(&format!("{neuron}.onsets")),
                   "last": sbml_id(&format!("{neuron}.last_onset"))})
        })
        .collect()
}

fn readme(scenario: &Scenario) -> String {
    format!(
        include_str!("README.md.in"),
        scenario = scenario.file.name,
        model = scenario.model.file.name,
        version = env!("CARGO_PKG_VERSION"),
        t_end = scenario.file.t_end_ms,
    )
}
