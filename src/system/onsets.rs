//! The onset rule, in one place for both integrations and Python's
//! `Coupling`: which spike onsets count (none within the AP of the same
//! motoneuron) and which muscle each drives (motoneuron k drives muscle k,
//! side k mod 2 of joint k / 2).

use crate::system::coupling::{PairCoupling, Side};
use crate::system::leg::{PerMuscle, MAX_MUSCLES};

/// Accepts an onset unless it falls within the AP of the same motoneuron:
/// an upward crossing during an AP is not a new AP.
#[derive(Debug, Clone, Copy)]
pub struct OnsetFilter {
    /// The last onset of each motoneuron \[ms\] (motoneuron k drives muscle k).
    last: PerMuscle,
    ap_duration: f64,
}

impl OnsetFilter {
    /// For `motoneurons` motoneurons, none of which has spiked.
    pub fn new(motoneurons: usize, ap_duration: f64) -> Self {
        let mut last = PerMuscle::zeros(motoneurons);
        last.as_mut_slice().fill(f64::NEG_INFINITY);
        OnsetFilter { last, ap_duration }
    }

    /// Records `t` as the last onset of `mn` (when a cut step drops later ones).
    pub fn set(&mut self, mn: usize, t: f64) {
        self.last[mn] = t;
    }

    /// The last onset of each motoneuron (−∞ before the first), then the AP
    /// duration, as [`OnsetFilter::from_numbers`] takes them.
    pub fn to_numbers(&self) -> Vec<f64> {
        let mut v = self.last.as_slice().to_vec();
        v.push(self.ap_duration);
        v
    }

    /// The filter [`OnsetFilter::to_numbers`] wrote, or `None` for numbers
    /// it cannot have written (none, or more motoneurons than muscles fit).
    pub fn from_numbers(v: &[f64]) -> Option<Self> {
        let (&ap_duration, last) = v.split_last()?;
        (last.len() <= MAX_MUSCLES).then(|| OnsetFilter {
            last: PerMuscle::from_slice(last),
            ap_duration,
        })
    }

    pub fn accept(&mut self, mn: usize, t: f64) -> bool {
        if t - self.last[mn] < self.ap_duration {
            return false;
        }
        self.last[mn] = t;
        true
    }
}

/// The joint and the side of its pair a motoneuron's onsets drive:
/// motoneuron k drives muscle k, and each joint has two muscles in turn.
pub fn side_of(mn: usize) -> (usize, Side) {
    let side = if mn.is_multiple_of(2) {
        Side::First
    } else {
        Side::Second
    };
    (mn / 2, side)
}

/// Applies the onset rule to an upward threshold crossing of motoneuron
/// `mn` at `t` \[ms\]: unless `filter` rejects it, it drives its side of its
/// joint's pair in `pairs` from `t` on. Returns whether it counted.
/// (The partitioned integration applies the same two steps apart: each
/// motoneuron's instance filters, each joint's drives its pair.)
pub fn apply_onset(
    filter: &mut OnsetFilter,
    pairs: &mut [PairCoupling],
    mn: usize,
    t: f64,
) -> bool {
    if !filter.accept(mn, t) {
        return false;
    }
    let (pair, side) = side_of(mn);
    pairs[pair].spike(side, t);
    true
}
