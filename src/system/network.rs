//! The neuronal network lowered from names to index tables (Decisions D1, D9).
//!
//! The model file describes neurons and connections by the paper's names;
//! this module resolves every name once, checks the description, and builds
//! flat tables the right-hand side loops over without any lookup by name.

use std::collections::{BTreeMap, HashMap};

use crate::model::{ModelError, ModelFile, NeuronKind, Param, SynapseKind};

use super::neuron::NapGating;

/// Membrane parameters of the nonspiking types A (CPG, switch) and B (INs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NapParams {
    /// Capacitance [pF].
    pub c: f64,
    /// Leak conductance [nS] and reversal [mV].
    pub g_l: f64,
    pub e_l: f64,
    /// Persistent sodium conductance [nS] and reversal [mV].
    pub g_nap: f64,
    pub e_na: f64,
    pub gating: NapGating,
}

/// Parameters of the spiking motoneurons (type C).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MnParams {
    pub c: f64,
    pub g_l: f64,
    pub e_l: f64,
    pub g_na: f64,
    pub e_na: f64,
    pub g_k: f64,
    pub e_k: f64,
    /// Temperature factor φ of the h and n kinetics [1].
    pub phi: f64,
    /// Adaptation (M-type K) conductance [nS], its gate's midpoint and slope [mV] and time constant [ms].
    pub g_m: f64,
    pub theta_q: f64,
    pub sigma_q: f64,
    pub tau_q: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NeuronParams {
    Nap(NapParams),
    Mn(MnParams),
}

/// A graded synapse after lowering: I = g s∞(V_pre) (V_post − E), optionally
/// scaled by (1 − s∞(V_gate)) for presynaptic inhibition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Synapse {
    pub pre: usize,
    pub post: usize,
    pub g: f64,
    pub e_rev: f64,
    pub theta: f64,
    pub sigma: f64,
    pub gate: Option<usize>,
}

/// A conductance input g (V − E) onto one neuron.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    pub name: String,
    pub post: usize,
    pub g: f64,
    pub e_rev: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    pub names: Vec<String>,
    pub kinds: Vec<NeuronKind>,
    pub params: Vec<NeuronParams>,
    /// Index of each neuron's first state (its V) in the state vector.
    pub offsets: Vec<usize>,
    pub synapses: Vec<Synapse>,
    pub drives: Vec<Drive>,
    /// Number of neuronal states.
    pub n_states: usize,
}

/// State variables of each kind, with units (D1: 2, 2 and 4 states).
pub fn state_variables(kind: NeuronKind) -> &'static [(&'static str, &'static str)] {
    match kind {
        NeuronKind::Cpg | NeuronKind::Interneuron => &[("V", "mV"), ("h", "1")],
        NeuronKind::Motoneuron => &[("V", "mV"), ("h_Na", "1"), ("n", "1"), ("q", "1")],
    }
}

const NAP_KEYS: [(&str, &str); 10] = [
    ("C", "pF"),
    ("g_L", "nS"),
    ("E_L", "mV"),
    ("g_NaP", "nS"),
    ("E_Na", "mV"),
    ("theta_m", "mV"),
    ("sigma_m", "mV"),
    ("theta_h", "mV"),
    ("sigma_h", "mV"),
    ("tau_h_max", "ms"),
];

const MN_KEYS: [(&str, &str); 12] = [
    ("C", "pF"),
    ("g_L", "nS"),
    ("E_L", "mV"),
    ("g_Na", "nS"),
    ("E_Na", "mV"),
    ("g_K", "nS"),
    ("E_K", "mV"),
    ("phi", "1"),
    ("g_M", "nS"),
    ("theta_q", "mV"),
    ("sigma_q", "mV"),
    ("tau_q", "ms"),
];

/// Parameters that must be > 0 (capacitances, slopes, time constants, φ);
/// conductances must be ≥ 0; reversals and midpoints may be anything finite.
fn rule_for(key: &str) -> (&'static str, fn(f64) -> bool) {
    if key == "C" || key.starts_with("sigma") || key.starts_with("tau") || key == "phi" {
        ("must be > 0", |v| v > 0.0)
    } else if key.starts_with("g_") {
        ("must be >= 0", |v| v >= 0.0)
    } else {
        ("must be finite", |_| true)
    }
}

struct Lowering<'a> {
    label: &'a str,
}

impl Lowering<'_> {
    fn invalid(&self, path: String, rule: impl Into<String>, got: impl Into<String>) -> ModelError {
        ModelError::invalid(self.label, path, rule, got)
    }

    fn params(&self, i: usize, kind: NeuronKind, given: &BTreeMap<String, Param>) -> Result<Vec<f64>, ModelError> {
        let keys: &[(&str, &str)] = match kind {
            NeuronKind::Cpg | NeuronKind::Interneuron => &NAP_KEYS,
            NeuronKind::Motoneuron => &MN_KEYS,
        };
        let kind_name = format!("{kind:?}").to_lowercase();
        if let Some(extra) = given.keys().find(|k| !keys.iter().any(|(name, _)| name == k)) {
            let names: Vec<&str> = keys.iter().map(|(n, _)| *n).collect();
            return Err(self.invalid(
                format!("neurons[{i}].parameters.{extra}"),
                format!("is not a parameter of kind {kind_name} (expected: {})", names.join(", ")),
                format!("\"{extra}\""),
            ));
        }
        keys.iter()
            .map(|(key, unit)| {
                let path = format!("neurons[{i}].parameters.{key}");
                let p = given
                    .get(*key)
                    .ok_or_else(|| self.invalid(path.clone(), format!("is required for kind {kind_name}"), "nothing"))?;
                if p.unit != *unit {
                    return Err(self.invalid(format!("{path}.unit"), format!("must be \"{unit}\""), format!("\"{}\"", p.unit)));
                }
                let (rule, ok) = rule_for(key);
                if !p.value.is_finite() || !ok(p.value) {
                    return Err(self.invalid(format!("{path}.value"), rule, p.value.to_string()));
                }
                Ok(p.value)
            })
            .collect()
    }
}

/// Resolves names, checks the network and builds the index tables.
/// `label` names the file in errors.
pub fn lower(file: &ModelFile, label: &str) -> Result<Network, ModelError> {
    let lw = Lowering { label };
    let mut index: HashMap<&str, usize> = HashMap::new();
    let mut names = Vec::new();
    let mut kinds = Vec::new();
    let mut params = Vec::new();
    let mut offsets = Vec::new();
    let mut n_states = 0;
    for (i, n) in file.neurons.iter().enumerate() {
        if n.name.trim().is_empty() || n.name.contains(|c: char| c.is_whitespace() || c == '.' || c == ',') {
            return Err(lw.invalid(format!("neurons[{i}].name"), "must be non-empty, without spaces, dots or commas", format!("\"{}\"", n.name)));
        }
        if let Some(&j) = index.get(n.name.as_str()) {
            return Err(lw.invalid(format!("neurons[{i}].name"), format!("duplicates neurons[{j}].name"), format!("\"{}\"", n.name)));
        }
        index.insert(&n.name, i);
        let v = lw.params(i, n.kind, &n.parameters)?;
        params.push(match n.kind {
            NeuronKind::Cpg | NeuronKind::Interneuron => NeuronParams::Nap(NapParams {
                c: v[0],
                g_l: v[1],
                e_l: v[2],
                g_nap: v[3],
                e_na: v[4],
                gating: NapGating { theta_m: v[5], sigma_m: v[6], theta_h: v[7], sigma_h: v[8], tau_h_max: v[9] },
            }),
            NeuronKind::Motoneuron => NeuronParams::Mn(MnParams {
                c: v[0],
                g_l: v[1],
                e_l: v[2],
                g_na: v[3],
                e_na: v[4],
                g_k: v[5],
                e_k: v[6],
                phi: v[7],
                g_m: v[8],
                theta_q: v[9],
                sigma_q: v[10],
                tau_q: v[11],
            }),
        });
        names.push(n.name.clone());
        kinds.push(n.kind);
        offsets.push(n_states);
        n_states += state_variables(n.kind).len();
    }

    let resolve = |path: String, name: &str| {
        index.get(name).copied().ok_or_else(|| lw.invalid(path, "must name a neuron listed in `neurons`", format!("\"{name}\"")))
    };

    let mut seen: HashMap<(usize, usize, SynapseKind), usize> = HashMap::new();
    let mut synapses = Vec::new();
    for (i, s) in file.connections.iter().enumerate() {
        let pre = resolve(format!("connections[{i}].pre"), &s.pre)?;
        let post = resolve(format!("connections[{i}].post"), &s.post)?;
        if pre == post {
            return Err(lw.invalid(format!("connections[{i}].post"), "must differ from pre (no autapses in the model)", format!("\"{}\"", s.post)));
        }
        if kinds[pre] == NeuronKind::Motoneuron {
            // D9: graded synapses need a nonspiking presynaptic cell.
            return Err(lw.invalid(format!("connections[{i}].pre"), "must be a nonspiking neuron (motoneurons have no synapses onto neurons)", format!("\"{}\"", s.pre)));
        }
        if let Some(j) = seen.insert((pre, post, s.kind), i) {
            return Err(lw.invalid(format!("connections[{i}]"), format!("duplicates connections[{j}] (same pre, post and kind)"), format!("{} -> {}", s.pre, s.post)));
        }
        let gate = match &s.gated_by {
            Some(g) => Some(resolve(format!("connections[{i}].gated_by"), g)?),
            None => None,
        };
        synapses.push(Synapse { pre, post, g: s.g.value, e_rev: s.reversal.value, theta: s.threshold.value, sigma: s.slope.value, gate });
    }

    let mut drives = Vec::new();
    for (i, d) in file.drives.iter().enumerate() {
        let post = resolve(format!("drives[{i}].target"), &d.target)?;
        drives.push(Drive { name: d.name.clone(), post, g: d.g.value, e_rev: d.reversal.value });
    }

    Ok(Network { names, kinds, params, offsets, synapses, drives, n_states })
}

impl Network {
    /// Every neuronal state as (name, unit), e.g. ("C1.V", "mV"), in state-vector order.
    pub fn state_names(&self) -> Vec<(String, &'static str)> {
        self.names
            .iter()
            .zip(&self.kinds)
            .flat_map(|(n, &k)| state_variables(k).iter().map(move |(v, u)| (format!("{n}.{v}"), *u)))
            .collect()
    }

    /// The index of a neuron by name (for setting up, never in the RHS).
    pub fn neuron(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}
