//! The right-hand side of the lowered network, and its splitting into a
//! leader and one-way driven cells for the partitioned integration.
//!
//! The network's tables are built by `model::network`; everything
//! kind-specific is asked of the neuron's kind (`crate::neuron`).

pub use crate::model::network::{lower, Drive, Gate, Network, Synapse};
use crate::neuron::channels::boltzmann;
use crate::neuron::KindRef;

impl Network {
    /// Every neuronal state as (name, unit), e.g. ("C1.V", "mV"), in state-vector order.
    pub fn state_names(&self) -> Vec<(String, &'static str)> {
        self.names
            .iter()
            .zip(&self.kinds)
            .flat_map(|(n, k)| {
                k.states()
                    .iter()
                    .map(move |f| (format!("{n}.{}", f.name), f.unit))
            })
            .collect()
    }

    /// Membrane voltage of neuron `i` in the state `y` \[mV\].
    pub fn voltage(&self, y: &[f64], i: usize) -> f64 {
        y[self.offsets[i]]
    }

    /// The starting state: every V at its leak reversal, every gate at its
    /// steady state there. A documented, neutral choice; runs that need
    /// another start give it explicitly.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut y = vec![0.0; self.n_states];
        for (i, k) in self.kinds.iter().enumerate() {
            let o = self.offsets[i];
            k.rest(&self.params[i], &mut y[o..o + k.states().len()]);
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
        for ((k, p), &o) in self.kinds.iter().zip(&self.params).zip(&self.offsets) {
            k.currents(p, &y[o..], &mut dy[o..]);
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
        for ((k, p), &o) in self.kinds.iter().zip(&self.params).zip(&self.offsets) {
            dy[o] /= k.capacitance(p);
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
                kind: self.kinds[f],
                params: self.params[f].clone(),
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

    /// The index neuron `i` of this network has in
    /// [`subnetwork`](Self::subnetwork)`(keep)`, if it is kept.
    pub fn kept_index(keep: &[bool], i: usize) -> Option<usize> {
        keep[i].then(|| keep[..i].iter().filter(|&&k| k).count())
    }

    /// The network restricted to the neurons with `keep[i]`: synapses and
    /// drives onto or from removed neurons are dropped, and a gate whose
    /// gating neuron is removed is dropped with it (the synapse stays, ungated).
    /// Used to study parts in isolation, e.g. one interneuron on its own.
    pub fn subnetwork(&self, keep: &[bool]) -> Network {
        assert_eq!(keep.len(), self.names.len());
        let mut new_index = vec![usize::MAX; keep.len()];
        let mut net = Network::empty(self.inputs.clone());
        for i in (0..keep.len()).filter(|&i| keep[i]) {
            new_index[i] = net.names.len();
            net.names.push(self.names[i].clone());
            net.kinds.push(self.kinds[i]);
            net.params.push(self.params[i].clone());
            net.offsets.push(net.n_states);
            net.n_states += self.kinds[i].states().len();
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
    pub kind: KindRef,
    pub params: Vec<f64>,
    pub synapses: Vec<InputSynapse>,
    /// (g \[nS\], reversal \[mV\], switched input) of each drive onto it.
    pub drives: Vec<(f64, f64, Option<usize>)>,
}

impl Cell {
    pub fn n_states(&self) -> usize {
        self.kind.states().len()
    }

    /// The cell's right-hand side [per ms]; `source(k)` is the leader's
    /// state k at this time. Equal term by term to [`Network::rhs`] for
    /// this neuron when `source` gives the same voltages.
    pub fn rhs(&self, y: &[f64], source: impl Fn(usize) -> f64, levels: &[f64], dy: &mut [f64]) {
        self.kind.currents(&self.params, y, dy);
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
        dy[0] /= self.kind.capacitance(&self.params);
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

/// Transmitter release in [0, 1] at presynaptic voltage `v_pre` \[mV\]:
/// s∞(V_pre), times 1 − s∞(V_gate) for a gate given as (V_gate, θ, σ).
pub fn release(v_pre: f64, theta: f64, sigma: f64, gate: Option<(f64, f64, f64)>) -> f64 {
    let act = boltzmann(v_pre, theta, sigma);
    match gate {
        Some((v, th, sg)) => act * (1.0 - boltzmann(v, th, sg)),
        None => act,
    }
}
