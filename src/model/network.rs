//! The neuronal network lowered from names to index tables (Decisions D1, D9).
//!
//! The model file describes neurons and connections by the paper's names;
//! lowering resolves every name once, checks every parameter against its
//! kind's table (unit and range), and builds the flat tables the
//! right-hand side loops over (`system::network`) without any lookup by name.

use std::collections::{BTreeMap, HashMap};

use crate::model::{ModelError, ModelFile, Param, SynapseKind};
use crate::neuron::{Kind, KindRef, Registry};

/// A graded synapse after lowering: I = g s∞(V_pre) (V_post − E), optionally
/// scaled by 1 − s∞(V_gate) for presynaptic inhibition (Fig. 9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Synapse {
    pub pre: usize,
    pub post: usize,
    pub kind: SynapseKind,
    pub g: f64,
    pub e_rev: f64,
    /// Half-activation \[mV\] and slope \[mV\] of s∞(V_pre).
    pub theta: f64,
    pub sigma: f64,
    pub gate: Option<Gate>,
}

/// The presynaptic gate of a synapse: neuron index and its s∞ \[mV\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    pub neuron: usize,
    pub theta: f64,
    pub sigma: f64,
}

/// A conductance input g (V − E) onto one neuron, tonic or switched by a
/// named input.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    pub name: String,
    pub post: usize,
    pub g: f64,
    pub e_rev: f64,
    /// Index into [`Network::inputs`]; `None` for a tonic drive.
    pub input: Option<usize>,
}

/// The lowered network. Its right-hand side, Jacobian and splitting are in
/// `system::network` and `system::jacobian`.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    pub names: Vec<String>,
    pub kinds: Vec<KindRef>,
    /// Each neuron's parameters, in the order of its kind's table.
    pub params: Vec<Vec<f64>>,
    /// Index of each neuron's first state (its V) in the state vector.
    pub offsets: Vec<usize>,
    pub synapses: Vec<Synapse>,
    pub drives: Vec<Drive>,
    /// Names of the switched inputs, in order of first appearance.
    pub inputs: Vec<String>,
    /// Number of neuronal states.
    pub n_states: usize,
}

impl Network {
    /// A network of no neurons with the switched inputs `inputs`.
    pub fn empty(inputs: Vec<String>) -> Network {
        Network {
            names: Vec::new(),
            kinds: Vec::new(),
            params: Vec::new(),
            offsets: Vec::new(),
            synapses: Vec::new(),
            drives: Vec::new(),
            inputs,
            n_states: 0,
        }
    }

    /// The index of a neuron by name (for setting up, never in the RHS).
    pub fn neuron(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The index of a switched input by name.
    pub fn input(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|n| n == name)
    }

    /// Parameter `name` of neuron `i`, if its kind has one of that name.
    pub fn parameter(&self, i: usize, name: &str) -> Option<f64> {
        crate::neuron::parameter_index(&*self.kinds[i], name).map(|k| self.params[i][k])
    }
}

struct Lowering<'a> {
    label: &'a str,
    registry: &'a Registry,
}

impl Lowering<'_> {
    fn invalid(&self, path: String, rule: impl Into<String>, got: impl Into<String>) -> ModelError {
        ModelError::invalid(self.label, path, rule, got)
    }

    fn kind(&self, path: String, name: &str) -> Result<KindRef, ModelError> {
        self.registry.find(name).ok_or_else(|| {
            self.invalid(
                path,
                format!(
                    "must be a neuron kind ({})",
                    self.registry.names().join(", ")
                ),
                format!("\"{name}\""),
            )
        })
    }

    /// Refuses a parameter set with a name the kind does not have.
    fn foreign(
        &self,
        kind: &dyn Kind,
        set: &BTreeMap<String, Param>,
        prefix: String,
    ) -> Result<(), ModelError> {
        let table = kind.parameters();
        match set.keys().find(|k| !table.iter().any(|f| f.name == *k)) {
            Some(extra) => {
                let names: Vec<&str> = table.iter().map(|f| f.name).collect();
                Err(self.invalid(
                    format!("{prefix}.{extra}"),
                    format!(
                        "is not a parameter of kind {} (expected: {})",
                        kind.name(),
                        names.join(", ")
                    ),
                    format!("\"{extra}\""),
                ))
            }
            None => Ok(()),
        }
    }

    /// The parameters of neuron `i`: its own, else its kind's defaults in
    /// the file, else the kind's built-in default; each checked for unit
    /// and range.
    fn params(
        &self,
        i: usize,
        kind: &dyn Kind,
        defaults: &BTreeMap<String, Param>,
        given: &BTreeMap<String, Param>,
    ) -> Result<Vec<f64>, ModelError> {
        let kn = kind.name();
        self.foreign(kind, defaults, format!("neuron_types.{kn}"))?;
        self.foreign(kind, given, format!("neurons[{i}].parameters"))?;
        let mut values = Vec::with_capacity(kind.parameters().len());
        for f in kind.parameters() {
            let key = f.name;
            let (path, p) = match (given.get(key), defaults.get(key), f.default) {
                (Some(p), _, _) => (format!("neurons[{i}].parameters.{key}"), p),
                (None, Some(p), _) => (format!("neuron_types.{kn}.{key}"), p),
                (None, None, Some(v)) => {
                    values.push(v);
                    continue;
                }
                (None, None, None) => {
                    return Err(self.invalid(
                        format!("neurons[{i}].parameters.{key}"),
                        format!("is required for kind {kn} (here or in neuron_types.{kn})"),
                        "nothing",
                    ))
                }
            };
            if p.unit != f.unit {
                return Err(self.invalid(
                    format!("{path}.unit"),
                    format!("must be \"{}\"", f.unit),
                    format!("\"{}\"", p.unit),
                ));
            }
            if !f.range.admits(p.value) {
                return Err(self.invalid(
                    format!("{path}.value"),
                    f.range.rule(),
                    p.value.to_string(),
                ));
            }
            // As every other number of the file (validate.rs, `num`).
            if p.source.trim().is_empty() {
                return Err(self.invalid(
                    format!("{path}.source"),
                    "must say where the value comes from",
                    "an empty string",
                ));
            }
            values.push(p.value);
        }
        Ok(values)
    }

    /// Names, kinds, parameters and state offsets of the neurons, and the
    /// index by name.
    fn neurons<'f>(
        &self,
        file: &'f ModelFile,
        net: &mut Network,
    ) -> Result<HashMap<&'f str, usize>, ModelError> {
        for name in file.neuron_types.0.keys() {
            self.kind(format!("neuron_types.{name}"), name)?;
        }
        let mut index: HashMap<&str, usize> = HashMap::new();
        for (i, n) in file.neurons.iter().enumerate() {
            if n.name.trim().is_empty()
                || n.name
                    .contains(|c: char| c.is_whitespace() || c == '.' || c == ',')
            {
                return Err(self.invalid(
                    format!("neurons[{i}].name"),
                    "must be non-empty, without spaces, dots or commas",
                    format!("\"{}\"", n.name),
                ));
            }
            if let Some(&j) = index.get(n.name.as_str()) {
                return Err(self.invalid(
                    format!("neurons[{i}].name"),
                    format!("duplicates neurons[{j}].name"),
                    format!("\"{}\"", n.name),
                ));
            }
            index.insert(&n.name, i);
            let kind = self.kind(format!("neurons[{i}].kind"), &n.kind)?;
            let defaults = file.neuron_types.of(kind.name());
            net.params
                .push(self.params(i, &*kind, defaults, &n.parameters)?);
            net.names.push(n.name.clone());
            net.kinds.push(kind);
            net.offsets.push(net.n_states);
            net.n_states += kind.states().len();
        }
        Ok(index)
    }
}

/// Resolves names, checks the network against the standard neuron kinds
/// and builds the index tables. `label` names the file in errors.
pub fn lower(file: &ModelFile, label: &str) -> Result<Network, ModelError> {
    lower_with(file, label, &Registry::standard())
}

/// [`lower`] with the kinds of `registry`.
pub fn lower_with(
    file: &ModelFile,
    label: &str,
    registry: &Registry,
) -> Result<Network, ModelError> {
    let lw = Lowering { label, registry };
    let mut net = Network::empty(Vec::new());
    let index = lw.neurons(file, &mut net)?;
    let resolve = |path: String, name: &str| {
        index.get(name).copied().ok_or_else(|| {
            lw.invalid(
                path,
                "must name a neuron listed in `neurons`",
                format!("\"{name}\""),
            )
        })
    };
    net.synapses = synapses(&lw, file, &net.kinds, &resolve)?;
    (net.drives, net.inputs) = drives(&lw, file, &resolve)?;
    Ok(net)
}

fn synapses(
    lw: &Lowering,
    file: &ModelFile,
    kinds: &[KindRef],
    resolve: &dyn Fn(String, &str) -> Result<usize, ModelError>,
) -> Result<Vec<Synapse>, ModelError> {
    let mut seen: HashMap<(usize, usize, SynapseKind), usize> = HashMap::new();
    let mut synapses = Vec::new();
    for (i, s) in file.connections.iter().enumerate() {
        let pre = resolve(format!("connections[{i}].pre"), &s.pre)?;
        let post = resolve(format!("connections[{i}].post"), &s.post)?;
        if pre == post {
            return Err(lw.invalid(
                format!("connections[{i}].post"),
                "must differ from pre (no autapses in the model)",
                format!("\"{}\"", s.post),
            ));
        }
        if kinds[pre].spiking() {
            // D9: graded synapses need a nonspiking presynaptic cell.
            return Err(lw.invalid(
                format!("connections[{i}].pre"),
                "must be a nonspiking neuron (spiking kinds have no synapses onto neurons)",
                format!("\"{}\"", s.pre),
            ));
        }
        if let Some(j) = seen.insert((pre, post, s.kind), i) {
            return Err(lw.invalid(
                format!("connections[{i}]"),
                format!("duplicates connections[{j}] (same pre, post and kind)"),
                format!("{} -> {}", s.pre, s.post),
            ));
        }
        let gate = match &s.gated_by {
            Some(g) => {
                let neuron = resolve(format!("connections[{i}].gated_by.neuron"), &g.neuron)?;
                if neuron == pre || neuron == post {
                    return Err(lw.invalid(
                        format!("connections[{i}].gated_by.neuron"),
                        "must be a third neuron, neither pre nor post",
                        format!("\"{}\"", g.neuron),
                    ));
                }
                Some(Gate {
                    neuron,
                    theta: g.threshold.value,
                    sigma: g.slope.value,
                })
            }
            None => None,
        };
        synapses.push(Synapse {
            pre,
            post,
            kind: s.kind,
            g: s.g.value,
            e_rev: s.reversal.value,
            theta: s.threshold.value,
            sigma: s.slope.value,
            gate,
        });
    }
    Ok(synapses)
}

type Drives = (Vec<Drive>, Vec<String>);

fn drives(
    lw: &Lowering,
    file: &ModelFile,
    resolve: &dyn Fn(String, &str) -> Result<usize, ModelError>,
) -> Result<Drives, ModelError> {
    let mut drives: Vec<Drive> = Vec::new();
    let mut inputs: Vec<String> = Vec::new();
    let mut drive_names: HashMap<&str, usize> = HashMap::new();
    for (i, d) in file.drives.iter().enumerate() {
        if let Some(j) = drive_names.insert(&d.name, i) {
            return Err(lw.invalid(
                format!("drives[{i}].name"),
                format!("duplicates drives[{j}].name"),
                format!("\"{}\"", d.name),
            ));
        }
        if d.targets.is_empty() {
            return Err(lw.invalid(
                format!("drives[{i}].targets"),
                "must name at least one neuron",
                "[]",
            ));
        }
        let input = d
            .input
            .as_ref()
            .map(|name| match inputs.iter().position(|n| n == name) {
                Some(k) => k,
                None => {
                    inputs.push(name.clone());
                    inputs.len() - 1
                }
            });
        for (j, target) in d.targets.iter().enumerate() {
            let post = resolve(format!("drives[{i}].targets[{j}]"), target)?;
            if drives.iter().any(|e| e.name == d.name && e.post == post) {
                return Err(lw.invalid(
                    format!("drives[{i}].targets[{j}]"),
                    "names a neuron twice in one drive",
                    format!("\"{target}\""),
                ));
            }
            drives.push(Drive {
                name: d.name.clone(),
                post,
                g: d.g.value,
                e_rev: d.reversal.value,
                input,
            });
        }
    }
    Ok((drives, inputs))
}
