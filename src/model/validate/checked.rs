//! The checked model: the joints, the coupling and the paper's two joints'
//! numbers in their units (angles in radians), the lowered network and the
//! resolved roles.

use super::{ClosedLoopCells, CouplingRule, ModelError, ModelFile, Network, PaperCells, Roles};
use crate::model::joint::Joint;

/// The paper's two joints' numbers (the first two `joints` entries), as
/// the Fig. 5 sweeps and the closed-form mechanics read them, in the paper's units (mm, g·mm²,
/// mN/(mm/s)); angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mechanics {
    /// Factor on I in Eqs. 11 and 17 (D4): 1 = as printed, 1e-3 = SI reading.
    pub inertia_scale: f64,
    pub pr: PrJoint,
    pub ld: LdJoint,
}

/// Thoraco-coxal joint (Eqs. 8–11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrJoint {
    /// Lever arm r \[mm\].
    pub r: f64,
    /// Distance d from the joint to the muscle insertion \[mm\].
    pub d: f64,
    /// Moment of inertia I [g·mm²].
    pub inertia: f64,
    /// Viscosity b_v [mN/(mm/s)].
    pub b_v: f64,
    /// l_Pmin \[mm\].
    pub l_min_protractor: f64,
    /// l_Rmin \[mm\].
    pub l_min_retractor: f64,
    /// Anterior extreme \[rad\].
    pub alpha_protracted: f64,
    /// Posterior extreme \[rad\].
    pub alpha_retracted: f64,
}

/// Coxa-trochanteral joint (Eqs. 12–17).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LdJoint {
    pub r: f64,
    pub d: f64,
    pub inertia: f64,
    pub b_v: f64,
    pub l_min_levator: f64,
    pub l_min_depressor: f64,
    /// Lowest position \[rad\].
    pub beta_depressed: f64,
    /// Highest position \[rad\].
    pub beta_levated: f64,
    /// Sensory trigger angle \[rad\].
    pub beta_trigger: f64,
}

/// A stationary pair of moduli [mN/mm²] with its sweep time T_sw \[ms\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationaryPair {
    /// Protractor or levator modulus (the "first" muscle of the pair).
    pub k_first: f64,
    /// Retractor or depressor modulus.
    pub k_second: f64,
    pub t_sw: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Muscles {
    pub pr_retracted: StationaryPair,
    pub pr_protracted: StationaryPair,
    pub ld_levated: StationaryPair,
    pub ld_depressed: StationaryPair,
}

/// Neuromuscular coupling (Eqs. 2–4); rates in 1/ms, times in ms, V in mV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coupling {
    pub b: f64,
    pub ap_duration: f64,
    pub spike_threshold: f64,
    pub rule: CouplingRule,
}

/// A model file that passed every check, with its parsed form kept for output.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub file: ModelFile,
    pub mechanics: Mechanics,
    pub muscles: Muscles,
    pub coupling: Coupling,
    /// The leg's joints, in state-vector order (each with its mechanics,
    /// muscles, postures and trigger).
    pub joints: Vec<Joint>,
    /// The network, lowered to index tables.
    pub network: Network,
    /// The cells and inputs the commands address by role.
    pub roles: Roles,
    /// The name errors give the file.
    pub label: String,
    /// What reading the file took beyond its text (a first-format file
    /// read into the current format), for the user to see.
    pub note: Option<String>,
    /// The body this model is the whole of ([`crate::model::Body::whole`]):
    /// its legs' networks, joints and sensors as one; `file`, `mechanics`
    /// and `muscles` are then its first leg's.
    pub body: Option<Box<crate::model::Body>>,
}

impl Model {
    /// The closed loop's cells, or the error naming what the model lacks.
    pub fn closed_loop(&self) -> Result<&ClosedLoopCells, ModelError> {
        self.roles.closed_loop(&self.label)
    }

    /// Whether this is a body's whole, not a leg's model.
    pub fn is_body(&self) -> bool {
        self.body.is_some()
    }

    /// An error for a body's whole where one leg's model is needed (by
    /// `needed_by`, a study of one leg), naming the body's file.
    pub fn refuse_body(&self, needed_by: &str) -> Result<(), ModelError> {
        match &self.body {
            None => Ok(()),
            Some(b) => Err(ModelError::Invalid {
                file: b.label.clone(),
                path: "(document)".into(),
                rule: format!("is a body of legs; {needed_by} studies one leg's model"),
                got: format!("a body of {} legs", b.legs.len()),
            }),
        }
    }

    /// The paper studies' cells, or the error naming what the model lacks.
    pub fn paper_cells(&self) -> Result<&PaperCells, ModelError> {
        self.roles.paper(&self.label)
    }
}
