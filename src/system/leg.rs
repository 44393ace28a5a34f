//! The whole leg as one ODE system (Decision D1): the 44 neuronal states of
//! the lowered network followed by the four mechanical ones.
//!
//! The muscle moduli are inputs, not states (Decision D2): the simulation
//! computes them in closed form from the motoneuron spikes and hands them in.

use crate::joint;
use crate::model::joint::Joint;
use crate::model::{Mechanics, Model, ModelError};

use super::network::Network;

/// Number of states D1 prescribes for the paper's network.
pub const PAPER_STATE_COUNT: usize = 48;

/// The most muscles a model may have: two per joint of each leg of a
/// body; [`Moduli`] and [`Forces`] hold this many numbers on the stack,
/// so the right-hand side allocates nothing.
pub const MAX_MUSCLES: usize = 2 * crate::model::joint::MAX_JOINTS * crate::model::body::MAX_LEGS;

/// One number per muscle, in the order of the joints' muscles (each
/// joint's pair in turn: the paper's protractor, retractor, levator,
/// depressor). A [`JointMuscle::modulus`](crate::model::joint::JointMuscle)
/// indexes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerMuscle {
    values: [f64; MAX_MUSCLES],
    len: usize,
}

/// The elasticity moduli driving the muscles [mN/mm²].
pub type Moduli = PerMuscle;
/// The muscles' forces \[mN\].
pub type Forces = PerMuscle;

impl PerMuscle {
    /// `len` zeros; `len` must not exceed [`MAX_MUSCLES`].
    pub fn zeros(len: usize) -> Self {
        assert!(len <= MAX_MUSCLES, "{len} muscles, at most {MAX_MUSCLES}");
        PerMuscle {
            values: [0.0; MAX_MUSCLES],
            len,
        }
    }

    /// The values of a slice, in its order.
    pub fn from_slice(v: &[f64]) -> Self {
        let mut out = PerMuscle::zeros(v.len());
        out.values[..v.len()].copy_from_slice(v);
        out
    }

    #[inline]
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }

    #[inline]
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.values[..self.len]
    }
}

impl FromIterator<f64> for PerMuscle {
    /// At most [`MAX_MUSCLES`] values, in the iterator's order.
    fn from_iter<I: IntoIterator<Item = f64>>(values: I) -> Self {
        let mut out = PerMuscle::zeros(0);
        for v in values {
            assert!(out.len < MAX_MUSCLES, "more than {MAX_MUSCLES} muscles");
            out.values[out.len] = v;
            out.len += 1;
        }
        out
    }
}

impl std::ops::Index<usize> for PerMuscle {
    type Output = f64;
    #[inline]
    fn index(&self, i: usize) -> &f64 {
        &self.as_slice()[i]
    }
}

impl std::ops::IndexMut<usize> for PerMuscle {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.as_mut_slice()[i]
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    pub network: Network,
    pub mechanics: Mechanics,
    /// The joints, in state-vector order after the network.
    pub joints: Vec<Joint>,
}

impl Leg {
    /// The leg of a loaded model (whose network is lowered already).
    pub fn new(model: &Model) -> Result<Leg, ModelError> {
        Ok(Leg {
            network: model.network.clone(),
            mechanics: model.mechanics,
            joints: model.joints.clone(),
        })
    }

    pub fn n_states(&self) -> usize {
        self.network.n_states + 2 * self.joints.len()
    }

    /// Index of α; α̇, β and β̇ follow.
    pub fn alpha_index(&self) -> usize {
        self.network.n_states
    }

    /// Every state as (name, unit) in state-vector order: each joint's
    /// angle \[rad\] and its angular velocity `{angle}_dot` [rad/s].
    pub fn state_names(&self) -> Vec<(String, &'static str)> {
        let mut names = self.network.state_names();
        names.extend(crate::model::joint::state_names(&self.joints));
        names
    }

    /// The full right-hand side [per ms]: the network with inputs at
    /// `levels`, and every joint (Eqs. 11 and 17) driven by `k`.
    pub fn rhs(&self, y: &[f64], levels: &[f64], k: &Moduli, dy: &mut [f64]) {
        let n = self.network.n_states;
        self.network.rhs(&y[..n], levels, &mut dy[..n]);
        let k = k.as_slice();
        let scale = self.mechanics.inertia_scale;
        for (j, joint) in self.joints.iter().enumerate() {
            let o = n + 2 * j;
            let (d_angle, d_velocity) = joint::derivatives(
                &*joint.mechanics,
                &joint.params,
                scale,
                joint.muscles_at(k),
                y[o],
                y[o + 1],
            );
            dy[o] = d_angle;
            dy[o + 1] = d_velocity;
        }
    }

    /// How many muscles the joints have: two each.
    pub fn n_muscles(&self) -> usize {
        2 * self.joints.len()
    }

    /// Muscle forces at the posture in `y` \[mN\], in the moduli's order
    /// (the paper's: protractor, retractor, levator, depressor).
    pub fn forces(&self, y: &[f64], k: &Moduli) -> Forces {
        let n = self.alpha_index();
        let k = k.as_slice();
        let mut out = Forces::zeros(self.n_muscles());
        for (j, joint) in self.joints.iter().enumerate() {
            let lengths = joint.mechanics.lengths(&joint.params, y[n + 2 * j]);
            for ((m, l), muscle) in joint
                .muscles_at(k)
                .into_iter()
                .zip(lengths)
                .zip(&joint.muscles)
            {
                out[muscle.modulus] = joint::force(m, l);
            }
        }
        out
    }
}
