//! Each joint's step metrics, from the model's joints table: the angle's
//! extremes per step and, for each muscle, how many onsets its motoneuron
//! fires per step, what share of them fall in stance and where in the step
//! its burst starts. The steps are the sensory trigger's (a touch-down, β
//! falling through the trigger angle, to the next), so a further joint's
//! rhythm is measured against the paper's stance and swing.

use serde::{Deserialize, Serialize};

use super::phases::burst_spans;
use super::{trigger_at, Record, Stat, SKIP_MS};
use crate::model::joint::Joint;

/// One joint's metrics over the steps after [`SKIP_MS`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointMetrics {
    pub joint: String,
    pub angle: String,
    /// Complete steps measured (touch-down to touch-down).
    pub steps: usize,
    /// The angle's smallest and largest value per step \[deg\].
    pub angle_min_deg: Stat,
    pub angle_max_deg: Stat,
    pub muscles: Vec<MuscleMetrics>,
}

/// One muscle's motoneuron over the same steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MuscleMetrics {
    pub muscle: String,
    pub motoneuron: String,
    /// Spike onsets per step \[1\].
    pub onsets_per_step: Stat,
    /// Share of those onsets with the trigger on (stance) \[1\].
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub share_in_stance: f64,
    /// Onset of the step's first burst after the touch-down, over the step
    /// period \[1\].
    pub burst_onset_phase: Stat,
}

/// The steps: each touch-down (the trigger turning on) after [`SKIP_MS`]
/// to the next.
fn steps(r: &Record) -> Vec<(f64, f64)> {
    let downs: Vec<f64> = (r.trigger_changes.iter())
        .filter(|c| c.1 && c.0 >= SKIP_MS)
        .map(|c| c.0)
        .collect();
    downs.windows(2).map(|w| (w[0], w[1])).collect()
}

/// Every joint's metrics, in the joints' order; muscle m of joint j is
/// driven by motoneuron 2j + m, as the run's spikes number them.
pub fn compute(r: &Record, joints: &[Joint]) -> Vec<JointMetrics> {
    let steps = steps(r);
    (joints.iter().enumerate())
        .map(|(j, joint)| {
            let angle = r.angle_deg(j);
            let extremes = |pick: fn(f64, f64) -> f64, start: f64| -> Vec<f64> {
                (steps.iter())
                    .map(|&(a, b)| {
                        (r.t.iter().zip(angle))
                            .filter(|(t, _)| **t >= a && **t < b)
                            .fold(start, |x, (_, v)| pick(x, *v))
                    })
                    .collect()
            };
            JointMetrics {
                joint: joint.name.clone(),
                angle: joint.angle.clone(),
                steps: steps.len(),
                angle_min_deg: Stat::of(&extremes(f64::min, f64::INFINITY)),
                angle_max_deg: Stat::of(&extremes(f64::max, f64::NEG_INFINITY)),
                muscles: (joint.muscles.iter())
                    .map(|m| muscle(r, &steps, m, r.onsets(m.modulus)))
                    .collect(),
            }
        })
        .collect()
}

fn muscle(
    r: &Record,
    steps: &[(f64, f64)],
    m: &crate::model::joint::JointMuscle,
    onsets: &[f64],
) -> MuscleMetrics {
    let bursts = burst_spans(onsets);
    let (mut stance, mut total) = (0usize, 0usize);
    let mut per_step = Vec::with_capacity(steps.len());
    let mut phases = Vec::new();
    for &(a, b) in steps {
        let inside: Vec<f64> = onsets
            .iter()
            .copied()
            .filter(|t| *t >= a && *t < b)
            .collect();
        stance += inside.iter().filter(|t| trigger_at(r, **t)).count();
        total += inside.len();
        per_step.push(inside.len() as f64);
        if let Some(first) = bursts.iter().find(|s| s.0 >= a && s.0 < b) {
            phases.push((first.0 - a) / (b - a));
        }
    }
    MuscleMetrics {
        muscle: m.name.clone(),
        motoneuron: m.motoneuron.clone(),
        onsets_per_step: Stat::of(&per_step),
        share_in_stance: stance as f64 / total as f64,
        burst_onset_phase: Stat::of(&phases),
    }
}
