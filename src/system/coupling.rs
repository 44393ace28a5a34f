//! Neuromuscular coupling in closed form (Eqs. 2–4 and the Appendix;
//! Decisions D2 and D3).
//!
//! Eq. 2 is du/dt = a(t)(1 − u) − b u, with a(t) = a0 while a motoneuron
//! action potential lasts and 0 otherwise. The paper sets the modulus equal
//! to u and lets u tend to the stationary modulus k∞ of the current target
//! posture, so during an AP starting at t0
//!
//! ```text
//! k(t) = k∞ − (k∞ − k(t0)) exp(−(a0 + b)(t − t0)),   t0 ≤ t < t0 + t_AP,
//! ```
//!
//! and between APs k decays as k(t1) exp(−b (t − t1)). These are the exact
//! solutions of dk/dt = (a0 + b)(k∞ − k) and dk/dt = −b k; the moduli are
//! therefore never ODE states.
//!
//! Times in ms, rates in 1/ms, moduli in mN/mm².

use crate::model::joint::Joint;
use crate::model::{CouplingRule, Model, StationaryPair};
use crate::system::leg::Moduli;

/// The two muscles of an antagonistic pair: `First` is the protractor
/// (PR) or levator (LD), `Second` the retractor or depressor, matching
/// [`StationaryPair::k_first`] and `k_second`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    First,
    Second,
}

impl Side {
    fn index(self) -> usize {
        match self {
            Side::First => 0,
            Side::Second => 1,
        }
    }
}

/// The modulus of one muscle as a piecewise closed form, restarted at each AP
/// onset that drives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleLaw {
    /// Start of the current piece \[ms\] and the modulus there.
    t0: f64,
    k0: f64,
    /// Target of the current AP and its rate a0 + b [1/ms].
    k_inf: f64,
    rate: f64,
    /// End of the current AP \[ms\] (= t0 when no AP drives the muscle).
    t_end: f64,
    /// Modulus at `t_end`, from which k decays.
    k_end: f64,
    /// Decay rate b [1/ms].
    b: f64,
}

impl MuscleLaw {
    /// A muscle at modulus `k` at time `t`, decaying from there.
    pub fn resting(t: f64, k: f64, b: f64) -> Self {
        MuscleLaw {
            t0: t,
            k0: k,
            k_inf: k,
            rate: 0.0,
            t_end: t,
            k_end: k,
            b,
        }
    }

    /// k(t) for t ≥ the start of the current piece.
    pub fn value(&self, t: f64) -> f64 {
        if t < self.t_end {
            self.k_inf - (self.k_inf - self.k0) * (-self.rate * (t - self.t0)).exp()
        } else {
            self.k_end * (-self.b * (t - self.t_end)).exp()
        }
    }

    /// An AP starting at `t` drives the muscle toward `k_inf` with rate
    /// a0 + b for `duration`, starting from the current value.
    pub fn drive(&mut self, t: f64, k_inf: f64, a0: f64, duration: f64) {
        let k0 = self.value(t);
        let rate = a0 + self.b;
        let t_end = t + duration;
        let k_end = k_inf - (k_inf - k0) * (-rate * duration).exp();
        *self = MuscleLaw {
            t0: t,
            k0,
            k_inf,
            rate,
            t_end,
            k_end,
            b: self.b,
        };
    }

    /// The law as 7 numbers, for [`PairCoupling::to_numbers`].
    fn to_numbers(self) -> [f64; 7] {
        [
            self.t0, self.k0, self.k_inf, self.rate, self.t_end, self.k_end, self.b,
        ]
    }

    fn from_numbers(v: [f64; 7]) -> Self {
        let [t0, k0, k_inf, rate, t_end, k_end, b] = v;
        MuscleLaw {
            t0,
            k0,
            k_inf,
            rate,
            t_end,
            k_end,
            b,
        }
    }

    /// End of the AP currently driving the muscle, if one is.
    pub fn ap_end(&self, t: f64) -> Option<f64> {
        (t < self.t_end).then_some(self.t_end)
    }
}

/// The coupling of one antagonistic pair: the two moduli and the
/// Appendix's rule for the target posture.
#[derive(Debug, Clone, PartialEq)]
pub struct PairCoupling {
    /// Target postures reached after APs of the first and the second MN
    /// (PR: protracted, retracted; LD: levated, depressed).
    pub targets: [StationaryPair; 2],
    /// a0 of the first and second muscle [1/ms].
    pub a0: [f64; 2],
    pub ap_duration: f64,
    pub rule: CouplingRule,
    pub muscles: [MuscleLaw; 2],
    /// The MN whose AP came last, which fixes the current target posture.
    pub last: Option<Side>,
}

impl PairCoupling {
    /// Both muscles at rest at time 0 with moduli `k` (first, second).
    pub fn new(
        targets: [StationaryPair; 2],
        a0: [f64; 2],
        b: f64,
        ap_duration: f64,
        rule: CouplingRule,
        k: [f64; 2],
    ) -> Self {
        PairCoupling {
            targets,
            a0,
            ap_duration,
            rule,
            muscles: [
                MuscleLaw::resting(0.0, k[0], b),
                MuscleLaw::resting(0.0, k[1], b),
            ],
            last: None,
        }
    }

    /// An AP of the `side` MN begins at `t`. The target posture becomes that
    /// of this MN (a change only when the previous AP came from the
    /// antagonist; the current moduli at `t` are the new starting values).
    /// Rule `pair` drives both muscles toward it, each with its own a0;
    /// rule `own_muscle` drives only this MN's muscle, the other decays on.
    pub fn spike(&mut self, side: Side, t: f64) {
        self.last = Some(side);
        let target = self.targets[side.index()];
        let k_inf = [target.k_first, target.k_second];
        for m in [Side::First, Side::Second] {
            if self.rule == CouplingRule::Pair || m == side {
                let i = m.index();
                self.muscles[i].drive(t, k_inf[i], self.a0[i], self.ap_duration);
            }
        }
    }

    /// (k_first, k_second) at time t.
    pub fn moduli(&self, t: f64) -> [f64; 2] {
        [self.muscles[0].value(t), self.muscles[1].value(t)]
    }

    /// Writes the moduli at `t` [mN/mm²] into the leg's `k`, at the places
    /// of `joint`'s muscles (this pair's joint).
    pub fn write_moduli(&self, joint: &Joint, t: f64, k: &mut Moduli) {
        for (muscle, value) in joint.muscles.iter().zip(self.moduli(t)) {
            k[muscle.modulus] = value;
        }
    }

    /// Length of [`PairCoupling::to_numbers`].
    pub const NUMBERS: usize = 6 + 2 + 1 + 1 + 14 + 1;

    /// The whole state as numbers (exact: no decimal round trip), for a
    /// copy that crosses a process boundary (Python's pickle).
    pub fn to_numbers(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(Self::NUMBERS);
        for t in &self.targets {
            v.extend([t.k_first, t.k_second, t.t_sw]);
        }
        v.extend(self.a0);
        v.push(self.ap_duration);
        v.push(match self.rule {
            CouplingRule::Pair => 0.0,
            CouplingRule::OwnMuscle => 1.0,
        });
        for m in self.muscles {
            v.extend(m.to_numbers());
        }
        v.push(match self.last {
            None => 0.0,
            Some(Side::First) => 1.0,
            Some(Side::Second) => 2.0,
        });
        v
    }

    /// The state [`PairCoupling::to_numbers`] wrote, or `None` for numbers
    /// it cannot have written.
    pub fn from_numbers(v: &[f64]) -> Option<Self> {
        if v.len() != Self::NUMBERS {
            return None;
        }
        let pair = |i: usize| StationaryPair {
            k_first: v[i],
            k_second: v[i + 1],
            t_sw: v[i + 2],
        };
        let law = |i: usize| MuscleLaw::from_numbers(v[i..i + 7].try_into().unwrap());
        Some(PairCoupling {
            targets: [pair(0), pair(3)],
            a0: [v[6], v[7]],
            ap_duration: v[8],
            rule: match v[9] {
                0.0 => CouplingRule::Pair,
                1.0 => CouplingRule::OwnMuscle,
                _ => return None,
            },
            muscles: [law(10), law(17)],
            last: match v[24] {
                0.0 => None,
                1.0 => Some(Side::First),
                2.0 => Some(Side::Second),
                _ => return None,
            },
        })
    }

    /// The earliest end of an AP still driving a muscle after `t`.
    pub fn next_ap_end(&self, t: f64) -> Option<f64> {
        self.muscles
            .iter()
            .filter_map(|m| m.ap_end(t))
            .reduce(f64::min)
    }
}

/// Each joint's coupling, in the joints' order. `angles`: each joint's
/// start angle \[rad\]; `start`: the moduli of a settled start, one per
/// muscle in the moduli's order. Without it each pair starts at rest at the
/// stationary moduli of the posture nearer its start angle.
pub fn couplings(
    model: &Model,
    joints: &[Joint],
    angles: &[f64],
    start: Option<&[f64]>,
) -> Vec<PairCoupling> {
    let c = &model.coupling;
    joints
        .iter()
        .zip(angles)
        .map(|(joint, &angle)| {
            let k = match start {
                Some(k) => joint.muscles.each_ref().map(|m| k[m.modulus]),
                None => {
                    let at = joint.nearer_posture(angle).moduli;
                    [at.k_first, at.k_second]
                }
            };
            PairCoupling::new(
                joint.postures.each_ref().map(|p| p.moduli),
                joint.muscles.each_ref().map(|m| m.a0),
                c.b,
                c.ap_duration,
                c.rule,
                k,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(rule: CouplingRule) -> PairCoupling {
        let targets = [
            StationaryPair {
                k_first: 1808.1,
                k_second: 160.0,
                t_sw: 187.5,
            },
            StationaryPair {
                k_first: 879.21,
                k_second: 800.0,
                t_sw: 312.5,
            },
        ];
        PairCoupling::new(targets, [15.0, 5.0], 0.01, 1.0, rule, [0.0, 0.0])
    }

    #[test]
    fn the_state_as_numbers_restores_the_same_coupling() {
        let mut p = pair(CouplingRule::OwnMuscle);
        p.spike(Side::Second, 3.0);
        p.spike(Side::First, 40.25);
        let v = p.to_numbers();
        assert_eq!(v.len(), PairCoupling::NUMBERS);
        assert_eq!(PairCoupling::from_numbers(&v), Some(p.clone()));
        assert_eq!(PairCoupling::from_numbers(&v[1..]), None);
        let mut bad = v.clone();
        bad[24] = 7.0;
        assert_eq!(PairCoupling::from_numbers(&bad), None);
    }

    #[test]
    fn a_resting_muscle_decays_with_b() {
        let m = MuscleLaw::resting(0.0, 100.0, 0.01);
        assert!((m.value(100.0) - 100.0 * (-1.0_f64).exp()).abs() < 1e-12);
        assert_eq!(m.ap_end(0.0), None);
    }

    #[test]
    fn the_law_is_continuous_at_the_end_of_an_ap() {
        let mut m = MuscleLaw::resting(0.0, 10.0, 0.01);
        m.drive(5.0, 800.0, 5.0, 1.0);
        let before = m.value(6.0 - 1e-12);
        let after = m.value(6.0);
        assert!((before - after).abs() < 1e-8, "{before} {after}");
        assert_eq!(m.ap_end(5.5), Some(6.0));
        assert_eq!(m.ap_end(6.0), None);
    }

    #[test]
    fn the_target_posture_follows_the_last_mn_and_own_muscle_spares_the_antagonist() {
        let mut p = pair(CouplingRule::Pair);
        p.spike(Side::Second, 0.0);
        let k = p.moduli(1.0);
        // Both moduli rose toward the depressed posture (879.21, 800).
        assert!(k[0] > 870.0 && k[1] > 790.0, "{k:?}");
        p.spike(Side::First, 50.0);
        assert_eq!(p.last, Some(Side::First));
        let k = p.moduli(51.0);
        assert!(k[0] > 1700.0 && (k[1] - 160.0).abs() < 10.0, "{k:?}");

        let mut q = pair(CouplingRule::OwnMuscle);
        q.spike(Side::Second, 0.0);
        let k = q.moduli(1.0);
        assert_eq!(k[0], 0.0);
        assert!(k[1] > 790.0);
    }
}
