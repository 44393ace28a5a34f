//! The network's part of the export: each neuron's states and rate rules
//! from its kind's expressions, the synapses and the drives, written over
//! the model file's parameter ids.

use crate::expr::{self, named, Expr, Var};
use crate::model::{Model, ModelFile};

use super::document::{sbml_id, Document, Quantity};
use super::ExportError;

/// The id of parameter `key` of neuron `i`: where the model file gives it
/// (the neuron's own, else its kind's entry in `neuron_types`), or the
/// kind's built-in default.
pub fn neuron_param_id(file: &ModelFile, i: usize, kind: &str, key: &str) -> String {
    let n = &file.neurons[i];
    if n.parameters.contains_key(key) {
        sbml_id(&format!("neurons.{}.parameters.{key}", n.name))
    } else if file.neuron_types.of(kind).contains_key(key) {
        sbml_id(&format!("neuron_types.{kind}.{key}"))
    } else {
        sbml_id(&format!("kind_defaults.{kind}.{key}"))
    }
}

/// The id of the switched input `name`'s level (0 off, 1 on).
pub fn input_id(name: &str) -> String {
    sbml_id(&format!("input.{name}"))
}

/// Every neuron's rate rules (and its kind's built-in defaults as
/// parameters); `rest` also writes the rest start as initial assignments.
pub fn add(model: &Model, doc: &mut Document, rest: bool) -> Result<(), ExportError> {
    let net = &model.network;
    let file = &model.file;
    for (i, kind) in net.kinds.iter().enumerate() {
        let name = &net.names[i];
        let ex = kind.expressions().ok_or_else(|| ExportError::Kind {
            neuron: name.clone(),
            kind: kind.name().to_string(),
        })?;
        let states: Vec<String> = kind
            .states()
            .iter()
            .map(|f| sbml_id(&format!("{name}.{}", f.name)))
            .collect();
        let params: Vec<String> = kind
            .parameters()
            .iter()
            .map(|f| neuron_param_id(file, i, kind.name(), f.name))
            .collect();
        for (k, f) in kind.parameters().iter().enumerate() {
            if params[k].starts_with("kind_defaults_") && doc.quantity(&params[k]).is_none() {
                doc.quantities.push(Quantity {
                    id: params[k].clone(),
                    name: format!("{}: default of kind {}", f.name, kind.name()),
                    unit: f.unit,
                    value: Some(net.params[i][k]),
                    constant: true,
                    notes: format!("the built-in default of kind {}", kind.name()),
                });
            }
        }
        let local = |v: &Var| match v {
            Var::State(k) => named(states[*k].clone()),
            Var::Param(k) => named(params[*k].clone()),
            other => Expr::Var(other.clone()),
        };
        let mut dv = ex.current.substitute(&local);
        for (s_index, s) in net.synapses.iter().enumerate().filter(|(_, s)| s.post == i) {
            dv = dv - synaptic_current(model, s_index, s);
        }
        for d in net.drives.iter().filter(|d| d.post == i) {
            let g = named(sbml_id(&format!("drives.{}.g", d.name)));
            let e = named(sbml_id(&format!("drives.{}.reversal", d.name)));
            let level = d.input.map(|k| named(input_id(&net.inputs[k])));
            dv = dv - drive_current(g, e, level, named(states[0].clone()));
        }
        doc.rate_rules
            .push((states[0].clone(), dv / named(params[0].clone())));
        for (k, rate) in ex.rates.iter().enumerate() {
            doc.rate_rules
                .push((states[k + 1].clone(), rate.substitute(&local)));
        }
        if rest {
            for (k, value) in ex.rest.iter().enumerate() {
                doc.initial_assignments
                    .push((states[k].clone(), value.substitute(&local)));
            }
        }
    }
    Ok(())
}

/// g s∞(V_pre) [1 − s∞(V_gate)] (V_post − E) of synapse `index` \[pA\].
fn synaptic_current(model: &Model, index: usize, s: &crate::system::network::Synapse) -> Expr {
    let net = &model.network;
    let p = |key: &str| named(sbml_id(&format!("connections[{index}].{key}")));
    let v = |n: usize| named(sbml_id(&format!("{}.V", net.names[n])));
    synapse_current(&p, v(s.pre), s.gate.map(|g| v(g.neuron)), v(s.post))
}

/// A graded synapse's current g s∞(V_pre) [1 − s∞(V_gate)] (V_post − E)
/// \[pA\], `p` giving its parameters by model-file key (`g`, `threshold`,
/// `slope`, `reversal`, `gated_by.threshold`, `gated_by.slope`).
pub fn synapse_current(
    p: &dyn Fn(&str) -> Expr,
    v_pre: Expr,
    v_gate: Option<Expr>,
    v_post: Expr,
) -> Expr {
    let mut act = expr::boltzmann(v_pre, p("threshold"), p("slope"));
    if let Some(v_gate) = v_gate {
        act = act
            * (expr::one(1.0)
                - expr::boltzmann(v_gate, p("gated_by.threshold"), p("gated_by.slope")));
    }
    p("g") * act * (v_post - p("reversal"))
}

/// A drive's current g · level · (V − E) \[pA\]; a tonic drive has no level.
pub fn drive_current(g: Expr, reversal: Expr, level: Option<Expr>, v: Expr) -> Expr {
    let g = match level {
        Some(level) => g * level,
        None => g,
    };
    g * (v - reversal)
}
