//! The whole leg as one ODE system (Decision D1): the 44 neuronal states of
//! the lowered network followed by the four mechanical ones.
//!
//! The muscle moduli are inputs, not states (Decision D2): the simulation
//! computes them in closed form from the motoneuron spikes and hands them in.

use crate::model::{Mechanics, Model, ModelError};

use super::mechanics;
use super::network::Network;

/// The mechanical states after the neuronal ones, with their units. Angles
/// are radians inside the state vector; interfaces report degrees.
pub const MECHANICAL_STATES: [(&str, &str); 4] = [
    ("alpha", "rad"),
    ("alpha_dot", "rad/s"),
    ("beta", "rad"),
    ("beta_dot", "rad/s"),
];

/// Number of states D1 prescribes for the paper's network.
pub const PAPER_STATE_COUNT: usize = 48;

/// The four elasticity moduli driving the joints [mN/mm²].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moduli {
    pub k_protractor: f64,
    pub k_retractor: f64,
    pub k_levator: f64,
    pub k_depressor: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    pub network: Network,
    pub mechanics: Mechanics,
}

impl Leg {
    /// The leg of a loaded model (whose network is lowered already).
    pub fn new(model: &Model) -> Result<Leg, ModelError> {
        Ok(Leg {
            network: model.network.clone(),
            mechanics: model.mechanics,
        })
    }

    pub fn n_states(&self) -> usize {
        self.network.n_states + MECHANICAL_STATES.len()
    }

    /// Index of α; α̇, β and β̇ follow.
    pub fn alpha_index(&self) -> usize {
        self.network.n_states
    }

    /// Every state as (name, unit) in state-vector order.
    pub fn state_names(&self) -> Vec<(String, &'static str)> {
        let mut names = self.network.state_names();
        names.extend(MECHANICAL_STATES.iter().map(|(n, u)| (n.to_string(), *u)));
        names
    }

    /// The full right-hand side [per ms]: the network with inputs at
    /// `levels`, and both joints (Eqs. 11 and 17) driven by `k`.
    pub fn rhs(&self, y: &[f64], levels: &[f64], k: &Moduli, dy: &mut [f64]) {
        let n = self.network.n_states;
        self.network.rhs(&y[..n], levels, &mut dy[..n]);
        let m = &self.mechanics;
        let (da, dad) = mechanics::pr_derivatives(
            &m.pr,
            m.inertia_scale,
            k.k_protractor,
            k.k_retractor,
            y[n],
            y[n + 1],
        );
        let (db, dbd) = mechanics::ld_derivatives(
            &m.ld,
            m.inertia_scale,
            k.k_levator,
            k.k_depressor,
            y[n + 2],
            y[n + 3],
        );
        dy[n] = da;
        dy[n + 1] = dad;
        dy[n + 2] = db;
        dy[n + 3] = dbd;
    }

    /// Muscle forces at the posture in `y` [mN]: protractor, retractor,
    /// levator, depressor.
    pub fn forces(&self, y: &[f64], k: &Moduli) -> [f64; 4] {
        let m = &self.mechanics;
        let n = self.alpha_index();
        let (l_p, l_r) = mechanics::pr_lengths(&m.pr, y[n]);
        let (l_l, l_d) = mechanics::ld_lengths(&m.ld, y[n + 2]);
        [
            mechanics::muscle_force(k.k_protractor, l_p, m.pr.l_min_protractor),
            mechanics::muscle_force(k.k_retractor, l_r, m.pr.l_min_retractor),
            mechanics::muscle_force(k.k_levator, l_l, m.ld.l_min_levator),
            mechanics::muscle_force(k.k_depressor, l_d, m.ld.l_min_depressor),
        ]
    }
}
