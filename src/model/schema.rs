//! The model file as serde types. Parsing rejects unknown fields; the rules
//! on values (finite, physical ranges, units) are checked in `validate`.
//!
//! The format covers the whole model of the paper: the joints with their
//! mechanics, muscles and postures (the first two used by the Fig. 5
//! sweeps), the neuromuscular coupling, and the neuronal network with its
//! drives. What happens when (start posture, commands, duration) is a
//! scenario, in its own file (see `scenario`). Files of the first format,
//! which wrote the paper's two joints in blocks of their own, are read
//! through [`v1`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::param::Param;

pub mod v1;

/// The version tag every model file carries in `format`.
pub const FORMAT: &str = "stickleg-model/2";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Must be [`FORMAT`].
    pub format: String,
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub mechanics: MechanicsSpec,
    /// The leg's joints in state-vector order: the paper's PR joint (a
    /// hinge) and LD joint (a lever, with the sensory trigger), then any
    /// further joint.
    pub joints: Vec<JointSpec>,
    pub coupling: CouplingSpec,
    /// Parameters shared by every neuron of a kind; a neuron's own
    /// `parameters` override them key by key.
    #[serde(default)]
    pub neuron_types: NeuronTypesSpec,
    /// Neurons by the paper's names (C1…C4, IN1…IN7, INCS, SF, SB, MN_pro…).
    #[serde(default)]
    pub neurons: Vec<NeuronSpec>,
    /// Synapses between named neurons.
    #[serde(default)]
    pub connections: Vec<ConnectionSpec>,
    /// Tonic conductance inputs (gapp1…4, gd1…, gMN, gappCS, the β trigger).
    #[serde(default)]
    pub drives: Vec<DriveSpec>,
}

/// A joint as a table entry: its mechanics (a descriptor of
/// [`crate::joint`], by name) with that descriptor's parameters, its two
/// muscles and the two postures their motoneurons' APs drive toward.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Names the joint in errors, records and the exports (`fti`).
    pub name: String,
    /// The angle's state and trace name (`gamma`: `gamma_deg`, `gamma_dot`).
    pub angle: String,
    #[serde(default)]
    pub description: String,
    /// A mechanics descriptor's name (`hinge`, `lever`).
    pub mechanics: String,
    /// The descriptor's parameters by name, each in the unit its table
    /// requires.
    pub parameters: BTreeMap<String, Param>,
    /// The muscle that pulls the angle down, then the one that pulls it up.
    pub muscles: [JointMuscleSpec; 2],
    /// The posture an AP of each muscle's motoneuron drives toward, in the
    /// muscles' order.
    pub postures: [PostureSpec; 2],
    /// The angle \[deg\] below which the sensory input `beta_trigger` is on
    /// (Decision D10): the LD joint's, and only its.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trigger: Option<Param>,
}

/// One muscle of a [`JointSpec`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointMuscleSpec {
    pub name: String,
    /// The motoneuron whose spike onsets drive the muscle (Eqs. 2–4); its
    /// name after `MN_` names the muscle's trace columns (`k_flx`, `F_flx`).
    pub motoneuron: String,
    /// Rest length l_min of Eq. 1 \[mm\].
    pub l_min: Param,
    /// Activation rate a0 of Eq. 2 while the motoneuron's AP lasts [1/ms].
    pub a0: Param,
}

/// An end position of a [`JointSpec`]: its angle and the stationary moduli
/// that hold the joint there, with the time allowed to reach it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureSpec {
    pub name: String,
    /// \[deg\], strictly between 0 and 180.
    pub angle: Param,
    /// Each muscle's stationary modulus by the muscle's name [mN/mm^2].
    pub k: BTreeMap<String, Param>,
    /// T_sw: time to sweep to this posture from the other \[ms\].
    pub t_sw: Param,
}

/// What the joints' mechanics share.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MechanicsSpec {
    /// Factor on the moment of inertia in Eqs. 11 and 17 (Decision D4):
    /// 1 reads the equations as printed (t in s); 1e-3 is the SI reading.
    pub inertia_scale: Param,
}

/// Neuromuscular coupling, Eqs. 2–4 and the Appendix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingSpec {
    /// Decay rate b of Eq. 2, common to all muscles.
    pub b: Param,
    /// Duration of a motoneuron action potential ("otap").
    pub ap_duration: Param,
    /// Upward crossing of this voltage marks a spike onset.
    pub spike_threshold: Param,
    /// Which moduli an AP drives (Decision D3).
    pub rule: CouplingRule,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CouplingRule {
    /// Every AP of either MN of a pair drives both moduli of the pair.
    Pair,
    /// An AP drives only its own muscle; the antagonist decays.
    OwnMuscle,
}

/// Default parameter sets by neuron kind (types A, B and C of the paper:
/// `cpg`, `interneuron`, `motoneuron`); the kinds and their parameters are
/// checked against the neuron registry when the network is lowered.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct NeuronTypesSpec(pub BTreeMap<String, BTreeMap<String, Param>>);

impl NeuronTypesSpec {
    /// The defaults of the kind named `kind` (empty if none are given).
    pub fn of(&self, kind: &str) -> &BTreeMap<String, Param> {
        static EMPTY: BTreeMap<String, Param> = BTreeMap::new();
        self.0.get(kind).unwrap_or(&EMPTY)
    }

    pub fn of_mut(&mut self, kind: &str) -> &mut BTreeMap<String, Param> {
        self.0.entry(kind.to_string()).or_default()
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeuronSpec {
    pub name: String,
    /// A kind of the neuron registry: `cpg`, `interneuron` or `motoneuron`
    /// for the paper's types A, B and C.
    pub kind: String,
    /// Membrane and channel parameters by name, overriding the kind's
    /// defaults in `neuron_types`; the names each kind needs are checked
    /// when the network is lowered.
    #[serde(default)]
    pub parameters: BTreeMap<String, Param>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SynapseKind {
    Excitatory,
    Inhibitory,
}

/// A graded synapse `pre → post` (Decision D9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConnectionSpec {
    pub pre: String,
    pub post: String,
    pub kind: SynapseKind,
    pub g: Param,
    pub reversal: Param,
    /// Half-activation θ_s of the graded release s∞(V_pre) \[mV\].
    pub threshold: Param,
    /// Slope σ_s of s∞ \[mV\].
    pub slope: Param,
    /// Neuron whose activity presynaptically blocks this synapse (SF or SB, Fig. 9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gated_by: Option<GateSpec>,
}

/// Presynaptic inhibition: the synapse's conductance is scaled by
/// 1 − s∞(V_gate), with s∞ a rising Boltzmann function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateSpec {
    pub neuron: String,
    pub threshold: Param,
    pub slope: Param,
}

/// A conductance input g·(V − E) onto one or more neurons (one value for
/// all of them, as gMN is for the four motoneurons).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// The paper's name where it has one (gapp1, gd5, gMN, …).
    pub name: String,
    pub targets: Vec<String>,
    pub g: Param,
    pub reversal: Param,
    /// A named switch (the β trigger, the walking-direction command) that
    /// turns this input on and off; without one the input is tonic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<String>,
}
