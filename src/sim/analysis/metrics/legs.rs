//! Step metrics of each leg of a body and the phases between its legs, from
//! the legs' triggers alone: a leg's touch-down is its trigger turning on
//! (β falling through the trigger angle, the start of a stance, D10), its
//! lift-off the trigger turning off.
//!
//! A step cycle runs from one touch-down to the next. The phase of a leg's
//! touch-down at t in the reference leg's cycle [t_ref, t_ref + T_ref) is
//! ((t − t_ref)/T_ref) mod 1 (Mendes et al. 2013); over the touch-downs
//! after the settling time the phases give a circular mean and a vector
//! strength R = |mean of exp(2πiφ)| (1: always the same phase, 0: none).

use serde::{Deserialize, Serialize};

/// One leg's steps after the settling time; times in ms. A number with
/// no cycle to average is NaN (null in run.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegSteps {
    pub leg: String,
    /// Complete cycles (touch-down to touch-down) measured.
    pub steps: usize,
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub period_ms: f64,
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub stance_ms: f64,
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub swing_ms: f64,
    /// Stance over period, the mean over the cycles.
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub duty_factor: f64,
}

/// A leg's touch-downs in the reference leg's cycles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegPhase {
    pub leg: String,
    pub reference: String,
    /// Touch-downs that fell inside a complete reference cycle.
    pub touchdowns: usize,
    /// Circular mean of the phases, in [0, 1) cycles.
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub mean_phase: f64,
    /// Vector strength R, in [0, 1].
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub vector_strength: f64,
}

/// Every leg's steps and every leg's phase in every other leg's cycle,
/// over the touch-downs at or after `settle_ms`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodySteps {
    pub settle_ms: f64,
    pub legs: Vec<LegSteps>,
    pub phases: Vec<LegPhase>,
}

/// A trigger's changes over a run: (time \[ms\], on after it), in time
/// order.
pub type Changes = Vec<(f64, bool)>;

/// A leg's trigger over a run: its name and its changes (time \[ms\], on
/// after it), in time order.
pub struct LegTrigger<'a> {
    pub leg: &'a str,
    pub changes: &'a [(f64, bool)],
}

impl LegTrigger<'_> {
    fn touchdowns(&self, from: f64) -> Vec<f64> {
        (self.changes.iter())
            .filter(|&&(t, on)| on && t >= from)
            .map(|c| c.0)
            .collect()
    }
}

/// [`BodySteps`] of `legs`: the phases of every leg in every other leg's
/// cycle, the references in the legs' order (the first leg's first).
pub fn compute(legs: &[LegTrigger<'_>], settle_ms: f64) -> BodySteps {
    let steps = legs.iter().map(|l| leg_steps(l, settle_ms)).collect();
    let mut phases = Vec::new();
    for (i, r) in legs.iter().enumerate() {
        for (j, l) in legs.iter().enumerate() {
            if j != i {
                phases.push(phase_in(l, r, settle_ms, None));
            }
        }
    }
    BodySteps {
        settle_ms,
        legs: steps,
        phases,
    }
}

/// [`BodySteps`] of a run of a body's whole `model` (`None` for a leg's
/// model): each leg's trigger is its sensor `{leg}.trigger`.
pub fn of_run(
    model: &crate::model::Model,
    outcome: &crate::sim::outcome::Outcome,
    settle_ms: f64,
) -> Option<BodySteps> {
    let changes = trigger_changes(model, outcome)?;
    let legs: Vec<LegTrigger<'_>> = (changes.iter())
        .map(|(leg, c)| LegTrigger { leg, changes: c })
        .collect();
    Some(compute(&legs, settle_ms))
}

/// Each leg's name and its trigger's changes over a run of a body's whole
/// `model` (`None` for a leg's model), for [`LegTrigger`]s.
pub fn trigger_changes(
    model: &crate::model::Model,
    outcome: &crate::sim::outcome::Outcome,
) -> Option<Vec<(String, Changes)>> {
    let body = model.body.as_deref()?;
    let sensors = &model.closed_loop().ok()?.sensors;
    let of = |leg: &str| {
        let name = format!("{leg}.trigger");
        let i = sensors.iter().position(|s| s.name == name);
        i.map(|i| outcome.changes_of(i)).unwrap_or_default()
    };
    Some(
        body.legs
            .iter()
            .map(|l| (l.name.clone(), of(&l.name)))
            .collect(),
    )
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn leg_steps(l: &LegTrigger<'_>, settle_ms: f64) -> LegSteps {
    let td = l.touchdowns(settle_ms);
    let lift_offs: Vec<f64> = (l.changes.iter())
        .filter(|&&(t, on)| !on && t >= settle_ms)
        .map(|c| c.0)
        .collect();
    let (mut periods, mut stances, mut duties) = (Vec::new(), Vec::new(), Vec::new());
    for w in td.windows(2) {
        let period = w[1] - w[0];
        // The cycle's lift-off: the first after its touch-down.
        let Some(&off) = lift_offs.iter().find(|&&t| t > w[0] && t < w[1]) else {
            continue;
        };
        periods.push(period);
        stances.push(off - w[0]);
        duties.push((off - w[0]) / period);
    }
    let (period, stance) = (mean(&periods), mean(&stances));
    LegSteps {
        leg: l.leg.to_string(),
        steps: periods.len(),
        period_ms: period,
        stance_ms: stance,
        swing_ms: mean(
            &(periods.iter().zip(&stances))
                .map(|(p, s)| p - s)
                .collect::<Vec<_>>(),
        ),
        duty_factor: mean(&duties),
    }
}

/// The phases of `l`'s touch-downs at or after `from` in `reference`'s
/// complete cycles; with `last`, of the last that many of them only.
pub fn phase_in(
    l: &LegTrigger<'_>,
    reference: &LegTrigger<'_>,
    from: f64,
    last: Option<usize>,
) -> LegPhase {
    let cycles = reference.touchdowns(from);
    let mut phases: Vec<f64> = (l.touchdowns(from).into_iter())
        .filter_map(|t| {
            let k = cycles.windows(2).position(|w| w[0] <= t && t < w[1])?;
            let (t0, t1) = (cycles[k], cycles[k + 1]);
            Some(((t - t0) / (t1 - t0)).rem_euclid(1.0))
        })
        .collect();
    if let Some(n) = last {
        phases.drain(..phases.len().saturating_sub(n));
    }
    let (mean_phase, vector_strength) = circular(&phases);
    LegPhase {
        leg: l.leg.to_string(),
        reference: reference.leg.to_string(),
        touchdowns: phases.len(),
        mean_phase,
        vector_strength,
    }
}

/// Circular mean (in [0, 1)) and vector strength of phases in cycles;
/// NaN for none.
pub fn circular(phases: &[f64]) -> (f64, f64) {
    if phases.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let tau = std::f64::consts::TAU;
    let n = phases.len() as f64;
    let c = phases.iter().map(|p| (tau * p).cos()).sum::<f64>() / n;
    let s = phases.iter().map(|p| (tau * p).sin()).sum::<f64>() / n;
    ((s.atan2(c) / tau).rem_euclid(1.0), c.hypot(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_statistics_of_known_phases() {
        let (m, r) = circular(&[0.25, 0.25, 0.25]);
        assert!((m - 0.25).abs() < 1e-12 && (r - 1.0).abs() < 1e-12);
        // Across the wrap: 0.95 and 0.05 average to 0, not 0.5.
        let (m, r) = circular(&[0.95, 0.05]);
        assert!(m.min(1.0 - m) < 1e-12, "{m}");
        assert!((r - (std::f64::consts::TAU * 0.05).cos()).abs() < 1e-12);
        // Opposite phases cancel.
        assert!(circular(&[0.0, 0.5]).1 < 1e-12);
    }

    /// Ten steps: touch-downs every 500 ms from `lag`, lift-offs 300 ms
    /// after each.
    fn steps_from(lag: f64) -> Vec<(f64, bool)> {
        (0..10)
            .flat_map(|k| {
                let t = lag + 500.0 * k as f64;
                [(t, true), (t + 300.0, false)]
            })
            .collect()
    }

    /// A front and a hind leg of these changes.
    fn front_and_hind<'a>(a: &'a [(f64, bool)], b: &'a [(f64, bool)]) -> [LegTrigger<'a>; 2] {
        [
            LegTrigger {
                leg: "front",
                changes: a,
            },
            LegTrigger {
                leg: "hind",
                changes: b,
            },
        ]
    }

    #[test]
    fn steps_and_phases_of_two_legs_half_a_cycle_apart() {
        // The second leg 250 ms behind the first.
        let (a, b) = (steps_from(0.0), steps_from(250.0));
        let s = compute(&front_and_hind(&a, &b), 1000.0);
        let f = &s.legs[0];
        assert_eq!(f.steps, 7);
        assert!((f.period_ms - 500.0).abs() < 1e-9 && (f.stance_ms - 300.0).abs() < 1e-9);
        assert!((f.swing_ms - 200.0).abs() < 1e-9 && (f.duty_factor - 0.6).abs() < 1e-12);
        let p = &s.phases[0];
        assert_eq!((p.leg.as_str(), p.reference.as_str()), ("hind", "front"));
        assert!((p.mean_phase - 0.5).abs() < 1e-9, "{}", p.mean_phase);
        assert!((p.vector_strength - 1.0).abs() < 1e-9);
        assert_eq!(p.touchdowns, 7);
    }

    #[test]
    fn every_leg_in_every_other_legs_cycle_and_a_window_of_the_last() {
        // The second leg 100 ms (0.2 cycle) behind the first, so the first
        // is 0.8 cycle behind the second.
        let (a, b) = (steps_from(0.0), steps_from(100.0));
        let s = compute(&front_and_hind(&a, &b), 1000.0);
        let pairs: Vec<(&str, &str, f64)> = (s.phases.iter())
            .map(|p| (p.leg.as_str(), p.reference.as_str(), p.mean_phase))
            .collect();
        assert_eq!(pairs.len(), 2);
        assert_eq!((pairs[0].0, pairs[0].1), ("hind", "front"));
        assert!((pairs[0].2 - 0.2).abs() < 1e-9, "{pairs:?}");
        assert_eq!((pairs[1].0, pairs[1].1), ("front", "hind"));
        assert!((pairs[1].2 - 0.8).abs() < 1e-9, "{pairs:?}");
        let [front, hind] = front_and_hind(&a, &b);
        let last = phase_in(&hind, &front, 0.0, Some(3));
        // The last touch-down (4600 ms) has no complete front cycle: the
        // window holds the three before it.
        assert_eq!(last.touchdowns, 3);
        assert!((last.mean_phase - 0.2).abs() < 1e-9);
        assert_eq!(phase_in(&hind, &front, 0.0, None).touchdowns, 9);
    }

    #[test]
    fn no_cycle_gives_nan_that_reads_back_from_json() {
        let legs = [LegTrigger {
            leg: "front",
            changes: &[(100.0, true)],
        }];
        let s = compute(&legs, 1000.0);
        assert!(s.legs[0].period_ms.is_nan() && s.legs[0].steps == 0);
        let text = serde_json::to_string(&s).unwrap();
        let back: BodySteps = serde_json::from_str(&text).unwrap();
        assert!(back.legs[0].duty_factor.is_nan());
    }
}
