//! A body as one model: its legs' networks merged ([`Body::network`]), their
//! joints one after another, each leg's sensor (its trigger) and each
//! sensory pathway a sensor of the whole. The simulation runs this model as
//! it runs a leg's; every name carries its leg (`front.alpha`, `front.MN_pro`,
//! `front.trigger`).

use super::body::{Body, Pathway, Test};
use super::joint::Joint;
use super::roles::{ClosedLoopCells, LegInputs, Roles, Sensor};
use super::{Model, ModelError};

impl Body {
    /// The body as one [`Model`]. Its legs must share what a run holds once:
    /// the inertia scale of the joints (D4) and the coupling (Eqs. 2–4: b,
    /// the AP length, the spike threshold, the rule); `file`, `mechanics`
    /// and `muscles` are the first leg's, `body` is this body.
    pub fn whole(&self) -> Result<Model, ModelError> {
        self.check_shared()?;
        let first = &self.legs[0].model;
        let network = self.network();
        let mut joints: Vec<Joint> = Vec::new();
        let mut cells = ClosedLoopCells {
            motoneurons: Vec::new(),
            sensors: Vec::new(),
            legs: Vec::new(),
        };
        let (mut neurons, mut inputs) = (0, 0);
        // Each leg's first joint in the whole.
        let mut first_joint = Vec::new();
        for leg in &self.legs {
            let m = &leg.model;
            let own = m.closed_loop()?;
            let j0 = joints.len();
            first_joint.push(j0);
            // The moduli of the legs before, one per muscle of their joints.
            let muscles: usize = joints.iter().map(|j| j.muscles.len()).sum();
            joints.extend(m.joints.iter().map(|j| renamed(j, &leg.name, muscles)));
            cells
                .motoneurons
                .extend(own.motoneurons.iter().map(|&n| n + neurons));
            cells.sensors.extend(own.sensors.iter().map(|s| Sensor {
                name: format!("{}.{}", leg.name, s.name),
                joint: s.joint + j0,
                input: s.input + inputs,
                ..s.clone()
            }));
            cells.legs.extend(own.legs.iter().map(|l| LegInputs {
                beta_trigger: l.beta_trigger + inputs,
                forward: l.forward + inputs,
                backward: l.backward + inputs,
            }));
            neurons += m.network.names.len();
            inputs += m.network.inputs.len();
        }
        let sensory = self.pathway_sensors(&joints, &first_joint, inputs);
        cells.sensors.extend(sensory);
        Ok(Model {
            file: first.file.clone(),
            mechanics: first.mechanics,
            muscles: first.muscles,
            coupling: first.coupling,
            joints,
            network,
            roles: Roles::body(cells),
            label: self.label.clone(),
            note: None,
            body: Some(Box::new(self.clone())),
        })
    }

    /// What the legs must share, checked: the inertia scale and the coupling.
    fn check_shared(&self) -> Result<(), ModelError> {
        let first = &self.legs[0].model;
        for (i, leg) in self.legs.iter().enumerate().skip(1) {
            let m = &leg.model;
            let differs = |what: &str, got: String| ModelError::Invalid {
                file: self.label.clone(),
                path: format!("legs[{i}].model"),
                rule: format!(
                    "must have the first leg's {what} (a body's legs run with one), which is {}",
                    self.legs[0].model_path.display()
                ),
                got,
            };
            if m.mechanics.inertia_scale != first.mechanics.inertia_scale {
                let got = format!("inertia_scale {}", m.mechanics.inertia_scale);
                return Err(differs("mechanics.inertia_scale", got));
            }
            if m.coupling != first.coupling {
                return Err(differs("coupling", format!("{:?}", m.coupling)));
            }
        }
        Ok(())
    }

    /// Each sensory pathway as a sensor of the whole, given its `joints`,
    /// each leg's first joint there and the number of the legs' `inputs`.
    fn pathway_sensors(
        &self,
        joints: &[Joint],
        first_joint: &[usize],
        inputs: usize,
    ) -> Vec<Sensor> {
        let mut out = Vec::new();
        // Body::network appends each sensory pathway's input after the legs'.
        let sensory = self.pathways.iter().filter_map(|p| match p {
            Pathway::Sensory {
                name, joint, test, ..
            } => Some((name, joint, test)),
            Pathway::Central { .. } => None,
        });
        for (k, (name, &(leg, j), test)) in sensory.enumerate() {
            let joint = first_joint[leg] + j;
            let (angle, below) = match *test {
                Test::Trigger => (
                    joints[joint]
                        .trigger
                        .expect("checked: the joint has a trigger"),
                    true,
                ),
                Test::AngleBelow(a) => (a, true),
                Test::AngleAbove(a) => (a, false),
            };
            out.push(Sensor {
                name: name.clone(),
                joint,
                angle,
                below,
                input: inputs + k,
            });
        }
        out
    }
}

/// Joint `j` of leg `leg` in the whole: its names and its muscles'
/// motoneurons carry the leg (`front.pr`, `front.alpha`, `front.MN_pro`),
/// and its moduli follow the `muscles` of the legs before. Its number
/// paths stay those of its leg's model file.
fn renamed(j: &Joint, leg: &str, muscles: usize) -> Joint {
    let mut out = j.clone();
    out.name = format!("{leg}.{}", j.name);
    out.angle = format!("{leg}.{}", j.angle);
    for m in &mut out.muscles {
        m.name = format!("{leg}.{}", m.name);
        m.column = format!("{leg}.{}", m.column);
        m.motoneuron = format!("{leg}.{}", m.motoneuron);
        m.modulus += muscles;
    }
    out
}
