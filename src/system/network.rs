//! The neuronal network lowered from names to index tables (Decisions D1, D9).
//!
//! The model file describes neurons and connections by the paper's names;
//! this module resolves every name once, checks the description, and builds
//! flat tables the right-hand side loops over without any lookup by name.

use std::collections::{BTreeMap, HashMap};

use crate::model::{ModelError, ModelFile, NeuronKind, Param, SynapseKind};

use super::neuron::{boltzmann, wang_buzsaki as wb, NapGating};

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
/// scaled by 1 − s∞(V_gate) for presynaptic inhibition (Fig. 9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Synapse {
    pub pre: usize,
    pub post: usize,
    pub kind: SynapseKind,
    pub g: f64,
    pub e_rev: f64,
    /// Half-activation [mV] and slope [mV] of s∞(V_pre).
    pub theta: f64,
    pub sigma: f64,
    pub gate: Option<Gate>,
}

/// The presynaptic gate of a synapse: neuron index and its s∞ [mV].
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

#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    pub names: Vec<String>,
    pub kinds: Vec<NeuronKind>,
    pub params: Vec<NeuronParams>,
    /// Index of each neuron's first state (its V) in the state vector.
    pub offsets: Vec<usize>,
    pub synapses: Vec<Synapse>,
    pub drives: Vec<Drive>,
    /// Names of the switched inputs, in order of first appearance.
    pub inputs: Vec<String>,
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

    /// The parameters of neuron `i`: its own, else its kind's defaults.
    fn params(
        &self,
        i: usize,
        kind: NeuronKind,
        defaults: &BTreeMap<String, Param>,
        given: &BTreeMap<String, Param>,
    ) -> Result<Vec<f64>, ModelError> {
        let keys: &[(&str, &str)] = match kind {
            NeuronKind::Cpg | NeuronKind::Interneuron => &NAP_KEYS,
            NeuronKind::Motoneuron => &MN_KEYS,
        };
        let kind_name = kind_name(kind);
        let foreign = |set: &BTreeMap<String, Param>, prefix: String| -> Result<(), ModelError> {
            match set.keys().find(|k| !keys.iter().any(|(name, _)| name == k)) {
                Some(extra) => {
                    let names: Vec<&str> = keys.iter().map(|(n, _)| *n).collect();
                    Err(self.invalid(
                        format!("{prefix}.{extra}"),
                        format!(
                            "is not a parameter of kind {kind_name} (expected: {})",
                            names.join(", ")
                        ),
                        format!("\"{extra}\""),
                    ))
                }
                None => Ok(()),
            }
        };
        foreign(defaults, format!("neuron_types.{kind_name}"))?;
        foreign(given, format!("neurons[{i}].parameters"))?;
        keys.iter()
            .map(|(key, unit)| {
                let (path, p) = match (given.get(*key), defaults.get(*key)) {
                    (Some(p), _) => (format!("neurons[{i}].parameters.{key}"), p),
                    (None, Some(p)) => (format!("neuron_types.{kind_name}.{key}"), p),
                    (None, None) => {
                        return Err(self.invalid(
                            format!("neurons[{i}].parameters.{key}"),
                            format!("is required for kind {kind_name} (here or in neuron_types.{kind_name})"),
                            "nothing",
                        ))
                    }
                };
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

fn kind_name(kind: NeuronKind) -> &'static str {
    match kind {
        NeuronKind::Cpg => "cpg",
        NeuronKind::Interneuron => "interneuron",
        NeuronKind::Motoneuron => "motoneuron",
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
        if n.name.trim().is_empty()
            || n.name
                .contains(|c: char| c.is_whitespace() || c == '.' || c == ',')
        {
            return Err(lw.invalid(
                format!("neurons[{i}].name"),
                "must be non-empty, without spaces, dots or commas",
                format!("\"{}\"", n.name),
            ));
        }
        if let Some(&j) = index.get(n.name.as_str()) {
            return Err(lw.invalid(
                format!("neurons[{i}].name"),
                format!("duplicates neurons[{j}].name"),
                format!("\"{}\"", n.name),
            ));
        }
        index.insert(&n.name, i);
        let v = lw.params(i, n.kind, file.neuron_types.of(n.kind), &n.parameters)?;
        params.push(match n.kind {
            NeuronKind::Cpg | NeuronKind::Interneuron => NeuronParams::Nap(NapParams {
                c: v[0],
                g_l: v[1],
                e_l: v[2],
                g_nap: v[3],
                e_na: v[4],
                gating: NapGating {
                    theta_m: v[5],
                    sigma_m: v[6],
                    theta_h: v[7],
                    sigma_h: v[8],
                    tau_h_max: v[9],
                },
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
        index.get(name).copied().ok_or_else(|| {
            lw.invalid(
                path,
                "must name a neuron listed in `neurons`",
                format!("\"{name}\""),
            )
        })
    };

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
        if kinds[pre] == NeuronKind::Motoneuron {
            // D9: graded synapses need a nonspiking presynaptic cell.
            return Err(lw.invalid(
                format!("connections[{i}].pre"),
                "must be a nonspiking neuron (motoneurons have no synapses onto neurons)",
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

    let mut drives = Vec::new();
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
            if drives
                .iter()
                .any(|e: &Drive| e.name == d.name && e.post == post)
            {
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

    Ok(Network {
        names,
        kinds,
        params,
        offsets,
        synapses,
        drives,
        inputs,
        n_states,
    })
}

impl Network {
    /// Every neuronal state as (name, unit), e.g. ("C1.V", "mV"), in state-vector order.
    pub fn state_names(&self) -> Vec<(String, &'static str)> {
        self.names
            .iter()
            .zip(&self.kinds)
            .flat_map(|(n, &k)| {
                state_variables(k)
                    .iter()
                    .map(move |(v, u)| (format!("{n}.{v}"), *u))
            })
            .collect()
    }

    /// The index of a neuron by name (for setting up, never in the RHS).
    pub fn neuron(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The index of a switched input by name.
    pub fn input(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|n| n == name)
    }

    /// Membrane voltage of neuron `i` in the state `y` [mV].
    pub fn voltage(&self, y: &[f64], i: usize) -> f64 {
        y[self.offsets[i]]
    }

    /// The starting state: every V at its leak reversal, every gate at its
    /// steady state there. A documented, neutral choice; runs that need
    /// another start give it explicitly.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut y = vec![0.0; self.n_states];
        for (i, p) in self.params.iter().enumerate() {
            let o = self.offsets[i];
            match p {
                NeuronParams::Nap(p) => {
                    y[o] = p.e_l;
                    y[o + 1] = p.gating.h_inf(p.e_l);
                }
                NeuronParams::Mn(p) => {
                    let v = p.e_l;
                    y[o] = v;
                    y[o + 1] = wb::alpha_h(v) / (wb::alpha_h(v) + wb::beta_h(v));
                    y[o + 2] = wb::alpha_n(v) / (wb::alpha_n(v) + wb::beta_n(v));
                    y[o + 3] = boltzmann(v, p.theta_q, p.sigma_q);
                }
            }
        }
        y
    }

    /// The neuronal right-hand side: writes dy/dt [per ms] for the state `y`
    /// with the switched inputs at `levels` (one per [`Network::inputs`],
    /// 0 = off, 1 = on). Loops over the index tables only; no allocation.
    ///
    /// Membrane equations are C dV/dt = −Σ I with currents in pA
    /// (nS · mV), so dV/dt comes out in mV/ms (Decision D8).
    pub fn rhs(&self, y: &[f64], levels: &[f64], dy: &mut [f64]) {
        debug_assert_eq!(y.len(), self.n_states);
        debug_assert_eq!(levels.len(), self.inputs.len());
        // First pass: intrinsic currents into dy[V] (as −I, in pA) and the gates.
        for (p, &o) in self.params.iter().zip(&self.offsets) {
            p.intrinsic(&y[o..], &mut dy[o..]);
        }
        for s in &self.synapses {
            let act = s.activation(self, y);
            let o = self.offsets[s.post];
            dy[o] -= s.g * act * (y[o] - s.e_rev);
        }
        for d in &self.drives {
            let level = d.input.map_or(1.0, |k| levels[k]);
            let o = self.offsets[d.post];
            dy[o] -= d.g * level * (y[o] - d.e_rev);
        }
        for (p, &o) in self.params.iter().zip(&self.offsets) {
            dy[o] /= p.capacitance();
        }
    }

    /// Splits off `followers` (neuron indices) as cells of their own, for the
    /// partitioned integration (Decision D12): the rest stays one network,
    /// and each follower reads its presynaptic voltages from that network's
    /// states. Refused if a follower drives any other cell (is presynaptic or
    /// a gate), since then the coupling would not be one-way.
    pub fn split(&self, followers: &[usize]) -> Result<Split, String> {
        for &f in followers {
            if let Some(s) = self
                .synapses
                .iter()
                .find(|s| s.pre == f || s.gate.is_some_and(|g| g.neuron == f))
            {
                return Err(format!(
                    "{} drives {} (as presynaptic cell or gate): the partitioned solver needs cells with no outgoing synapses",
                    self.names[f], self.names[s.post]
                ));
            }
        }
        let keep: Vec<bool> = (0..self.names.len())
            .map(|i| !followers.contains(&i))
            .collect();
        let leader = self.subnetwork(&keep);
        // Offsets of the kept neurons in the leader's state vector.
        let mut leader_offset = vec![usize::MAX; self.names.len()];
        for (k, i) in (0..self.names.len()).filter(|&i| keep[i]).enumerate() {
            leader_offset[i] = leader.offsets[k];
        }
        let cells = followers
            .iter()
            .map(|&f| Cell {
                name: self.names[f].clone(),
                params: self.params[f],
                synapses: self
                    .synapses
                    .iter()
                    .filter(|s| s.post == f)
                    .map(|s| InputSynapse {
                        pre: leader_offset[s.pre],
                        g: s.g,
                        e_rev: s.e_rev,
                        theta: s.theta,
                        sigma: s.sigma,
                        gate: s.gate.map(|g| (leader_offset[g.neuron], g.theta, g.sigma)),
                    })
                    .collect(),
                drives: self
                    .drives
                    .iter()
                    .filter(|d| d.post == f)
                    .map(|d| (d.g, d.e_rev, d.input))
                    .collect(),
            })
            .collect();
        Ok(Split {
            leader,
            leader_offset,
            cells,
        })
    }

    /// The network restricted to the neurons with `keep[i]`: synapses and
    /// drives onto or from removed neurons are dropped, and a gate whose
    /// gating neuron is removed is dropped with it (the synapse stays, ungated).
    /// Used to study parts in isolation, e.g. one interneuron on its own.
    pub fn subnetwork(&self, keep: &[bool]) -> Network {
        assert_eq!(keep.len(), self.names.len());
        let mut new_index = vec![usize::MAX; keep.len()];
        let mut net = Network {
            names: Vec::new(),
            kinds: Vec::new(),
            params: Vec::new(),
            offsets: Vec::new(),
            synapses: Vec::new(),
            drives: Vec::new(),
            inputs: self.inputs.clone(),
            n_states: 0,
        };
        for i in (0..keep.len()).filter(|&i| keep[i]) {
            new_index[i] = net.names.len();
            net.names.push(self.names[i].clone());
            net.kinds.push(self.kinds[i]);
            net.params.push(self.params[i]);
            net.offsets.push(net.n_states);
            net.n_states += state_variables(self.kinds[i]).len();
        }
        for s in self.synapses.iter().filter(|s| keep[s.pre] && keep[s.post]) {
            let gate = s.gate.filter(|g| keep[g.neuron]).map(|g| Gate {
                neuron: new_index[g.neuron],
                ..g
            });
            net.synapses.push(Synapse {
                pre: new_index[s.pre],
                post: new_index[s.post],
                gate,
                ..*s
            });
        }
        for d in self.drives.iter().filter(|d| keep[d.post]) {
            net.drives.push(Drive {
                post: new_index[d.post],
                ..d.clone()
            });
        }
        net
    }
}

/// A network split for partitioned integration ([`Network::split`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Split {
    /// Every neuron but the followers, as one network.
    pub leader: Network,
    /// Per neuron of the whole network: the offset of its V in the leader's
    /// state vector (`usize::MAX` for the followers).
    pub leader_offset: Vec<usize>,
    /// The followers, in the order asked for.
    pub cells: Vec<Cell>,
}

/// A synapse onto a split-off cell; its presynaptic voltage (and its gate's)
/// is read from the leader's state vector at `pre`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputSynapse {
    pub pre: usize,
    pub g: f64,
    pub e_rev: f64,
    pub theta: f64,
    pub sigma: f64,
    /// (offset in the leader's states, θ, σ) of the presynaptic gate.
    pub gate: Option<(usize, f64, f64)>,
}

/// One neuron on its own, driven by voltages it is handed.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub name: String,
    pub params: NeuronParams,
    pub synapses: Vec<InputSynapse>,
    /// (g [nS], reversal [mV], switched input) of each drive onto it.
    pub drives: Vec<(f64, f64, Option<usize>)>,
}

impl Cell {
    pub fn n_states(&self) -> usize {
        match self.params {
            NeuronParams::Nap(_) => 2,
            NeuronParams::Mn(_) => 4,
        }
    }

    /// The cell's right-hand side [per ms]; `source(k)` is the leader's
    /// state k at this time. Equal term by term to [`Network::rhs`] for
    /// this neuron when `source` gives the same voltages.
    pub fn rhs(&self, y: &[f64], source: impl Fn(usize) -> f64, levels: &[f64], dy: &mut [f64]) {
        self.params.intrinsic(y, dy);
        let v = y[0];
        for s in &self.synapses {
            let act = release(
                source(s.pre),
                s.theta,
                s.sigma,
                s.gate.map(|(o, th, sg)| (source(o), th, sg)),
            );
            dy[0] -= s.g * act * (v - s.e_rev);
        }
        for &(g, e, input) in &self.drives {
            dy[0] -= g * input.map_or(1.0, |k| levels[k]) * (v - e);
        }
        dy[0] /= self.params.capacitance();
    }
}

impl Synapse {
    /// Transmitter release in [0, 1]: s∞(V_pre), times 1 − s∞(V_gate) if gated.
    pub fn activation(&self, net: &Network, y: &[f64]) -> f64 {
        release(
            y[net.offsets[self.pre]],
            self.theta,
            self.sigma,
            self.gate
                .map(|g| (y[net.offsets[g.neuron]], g.theta, g.sigma)),
        )
    }
}

/// Transmitter release in [0, 1] at presynaptic voltage `v_pre` [mV]:
/// s∞(V_pre), times 1 − s∞(V_gate) for a gate given as (V_gate, θ, σ).
pub fn release(v_pre: f64, theta: f64, sigma: f64, gate: Option<(f64, f64, f64)>) -> f64 {
    let act = boltzmann(v_pre, theta, sigma);
    match gate {
        Some((v, th, sg)) => act * (1.0 - boltzmann(v, th, sg)),
        None => act,
    }
}

impl NeuronParams {
    /// The cell's own currents and gates, from its states `y` (V first):
    /// writes −ΣI of its intrinsic currents [pA] into `dy[0]` and the gates'
    /// rates [1/ms] into the slots after it.
    pub fn intrinsic(&self, y: &[f64], dy: &mut [f64]) {
        let v = y[0];
        match self {
            NeuronParams::Nap(p) => {
                let h = y[1];
                let i_nap = p.g_nap * p.gating.m_inf(v) * h * (v - p.e_na);
                dy[0] = -(i_nap + p.g_l * (v - p.e_l));
                dy[1] = (p.gating.h_inf(v) - h) / p.gating.tau_h(v);
            }
            NeuronParams::Mn(p) => {
                let (h, n, q) = (y[1], y[2], y[3]);
                let m = wb::m_inf(v);
                let i_na = p.g_na * m * m * m * h * (v - p.e_na);
                let n2 = n * n;
                let i_k = p.g_k * n2 * n2 * (v - p.e_k);
                let i_m = p.g_m * q * (v - p.e_k);
                dy[0] = -(i_na + i_k + i_m + p.g_l * (v - p.e_l));
                dy[1] = wb::gate_rate(p.phi, wb::alpha_h(v), wb::beta_h(v), h);
                dy[2] = wb::gate_rate(p.phi, wb::alpha_n(v), wb::beta_n(v), n);
                dy[3] = (boltzmann(v, p.theta_q, p.sigma_q) - q) / p.tau_q;
            }
        }
    }

    /// Membrane capacitance [pF].
    pub fn capacitance(&self) -> f64 {
        match self {
            NeuronParams::Nap(p) => p.c,
            NeuronParams::Mn(p) => p.c,
        }
    }
}
