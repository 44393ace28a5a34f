//! The cells and inputs the simulation addresses by their role in the
//! paper, resolved once when the model is loaded. Nothing below `model`
//! looks a cell up by name.
//!
//! A model may lack them (a test network, a model of part of the leg): it
//! still loads, and every command that needs a role refuses it at load,
//! naming what is missing, before anything runs or is written.

use super::joint::Joint;
use super::network::Network;
use super::ModelError;

/// The paper's motoneurons in the order its joints' muscles name them: pro,
/// ret, lev, dep (a model's own order is its joints', [`super::joint::motoneurons`]).
pub const MOTONEURONS: [&str; 4] = ["MN_pro", "MN_ret", "MN_lev", "MN_dep"];
/// The CPG neurons: C1, C2 (PR), C3, C4 (LD).
pub const CPG: [&str; 4] = ["C1", "C2", "C3", "C4"];
/// The switched inputs: the β trigger (D10) and the two direction commands.
pub const INPUTS: [&str; 3] = ["beta_trigger", "forward", "backward"];

/// A sensor: a joint's angle against a threshold, switching an input on
/// while the test holds (the paper's β trigger, D10, is one: β below 38°
/// turns `beta_trigger` on). A body's sensory pathways are sensors too.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Its name in outputs: `trigger` for a leg's own, `front.trigger` in
    /// a body, a pathway's name for a pathway's.
    pub name: String,
    /// The joint watched (index into the model's joints).
    pub joint: usize,
    /// The threshold angle \[rad\].
    pub angle: f64,
    /// On while the angle is below the threshold (else while above).
    pub below: bool,
    /// The input switched (index into the network's inputs).
    pub input: usize,
}

impl Sensor {
    /// Whether the sensor is on at `angle` \[rad\].
    pub fn on_at(&self, angle: f64) -> bool {
        if self.below {
            angle < self.angle
        } else {
            angle > self.angle
        }
    }
}

/// What the closed loop needs: the motoneurons whose spikes drive the
/// muscles, the sensors it watches and the direction inputs it sets.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopCells {
    /// Neuron index of each joint muscle's motoneuron, in the muscles'
    /// order (the paper's MN_pro, MN_ret, MN_lev, MN_dep).
    pub motoneurons: Vec<usize>,
    /// The sensors; a leg's own trigger first (a body's legs' in the legs'
    /// order, then its sensory pathways').
    pub sensors: Vec<Sensor>,
    /// Per leg (one for a leg model), its switched inputs.
    pub legs: Vec<LegInputs>,
}

/// A leg's switched inputs: indices of `beta_trigger`, `forward` and
/// `backward` in the network's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LegInputs {
    pub beta_trigger: usize,
    pub forward: usize,
    pub backward: usize,
}

impl ClosedLoopCells {
    /// The first leg's `beta_trigger` input (a single leg's).
    pub fn beta_trigger(&self) -> usize {
        self.legs[0].beta_trigger
    }

    /// The first leg's `forward` input (a single leg's).
    pub fn forward(&self) -> usize {
        self.legs[0].forward
    }

    /// The first leg's `backward` input (a single leg's).
    pub fn backward(&self) -> usize {
        self.legs[0].backward
    }
}

/// What the paper's studies (calibration, the switch bench, the phase
/// study) look at besides the closed loop's cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PaperCells {
    /// Neuron indices of C1–C4.
    pub cpg: [usize; 4],
    /// The switching interneurons IN1 (onto MN_pro) and IN2 (onto MN_ret).
    pub in1: usize,
    pub in2: usize,
}

/// Both sets, or the names each lacks.
#[derive(Debug, Clone, PartialEq)]
pub struct Roles {
    closed_loop: Result<ClosedLoopCells, Vec<String>>,
    paper: Result<PaperCells, Vec<String>>,
}

impl Roles {
    /// The roles in `net` of a leg whose muscles the `motoneurons` named
    /// drive (in the muscles' order); each of the `joints` with a trigger
    /// switches `beta_trigger` (none for a network without its joints).
    pub fn resolve(net: &Network, motoneurons: &[&str], joints: &[Joint]) -> Roles {
        let mut missing = Vec::new();
        let neuron = |name: &str, missing: &mut Vec<String>| {
            net.neuron(name).unwrap_or_else(|| {
                missing.push(format!("neuron {name}"));
                usize::MAX
            })
        };
        let motoneurons = (motoneurons.iter())
            .map(|n| neuron(n, &mut missing))
            .collect();
        let [beta_trigger, forward, backward] = INPUTS.map(|n| {
            net.input(n).unwrap_or_else(|| {
                missing.push(format!("a drive with input \"{n}\""));
                usize::MAX
            })
        });
        let sensors = (joints.iter().enumerate())
            .filter_map(|(j, joint)| {
                joint.trigger.map(|angle| Sensor {
                    name: "trigger".into(),
                    joint: j,
                    angle,
                    below: true,
                    input: beta_trigger,
                })
            })
            .collect();
        let closed_loop = if missing.is_empty() {
            Ok(ClosedLoopCells {
                motoneurons,
                sensors,
                legs: vec![LegInputs {
                    beta_trigger,
                    forward,
                    backward,
                }],
            })
        } else {
            Err(std::mem::take(&mut missing))
        };
        let cpg = CPG.map(|n| neuron(n, &mut missing));
        let (in1, in2) = (neuron("IN1", &mut missing), neuron("IN2", &mut missing));
        let paper = if missing.is_empty() {
            Ok(PaperCells { cpg, in1, in2 })
        } else {
            Err(missing)
        };
        Roles { closed_loop, paper }
    }

    /// The roles of a body: its closed loop's cells; the paper's studies
    /// look at one leg and refuse it.
    pub fn body(closed_loop: ClosedLoopCells) -> Roles {
        Roles {
            closed_loop: Ok(closed_loop),
            paper: Err(vec!["one leg (this is a body of legs)".into()]),
        }
    }

    /// The closed loop's cells, or an error naming every one the model lacks.
    pub fn closed_loop(&self, file: &str) -> Result<&ClosedLoopCells, ModelError> {
        self.closed_loop
            .as_ref()
            .map_err(|missing| lacking(file, "the closed loop", missing))
    }

    /// The studies' cells, or an error naming every one the model lacks.
    pub fn paper(&self, file: &str) -> Result<&PaperCells, ModelError> {
        self.paper
            .as_ref()
            .map_err(|missing| lacking(file, "the paper's studies", missing))
    }
}

fn lacking(file: &str, what: &str, missing: &[String]) -> ModelError {
    ModelError::Lacks {
        file: file.to_string(),
        needed_by: what.to_string(),
        missing: missing.join(", "),
    }
}
