//! Spike onsets compared neuron by neuron: counts and the largest shift in time.

use super::{Serialize, SpikeTable};

#[derive(Debug, Clone, Serialize)]
pub struct NeuronReport {
    pub neuron: String,
    pub count_reference: usize,
    pub count_other: usize,
    /// Largest |Δt| of the k-th onsets over the spikes both have \[ms\].
    pub max_onset_difference_ms: f64,
    /// Reference time of that onset \[ms\] (NaN when there are none).
    pub at_ms: f64,
    pub pass: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct SpikeComparison {
    pub reference: String,
    pub other: String,
    pub onset_tolerance_ms: f64,
    pub neurons: Vec<NeuronReport>,
    pub pass: bool,
}

/// Compares the onsets per neuron (every neuron of either file that
/// `select` accepts).
pub fn compare_spikes(
    reference: &SpikeTable,
    other: &SpikeTable,
    select: impl Fn(&str) -> bool,
    tol_ms: f64,
) -> SpikeComparison {
    let mut names: Vec<&String> = reference
        .onsets
        .keys()
        .chain(other.onsets.keys())
        .filter(|n| select(n))
        .collect();
    names.sort();
    names.dedup();
    let empty = Vec::new();
    let neurons: Vec<NeuronReport> = names
        .into_iter()
        .map(|n| {
            let r = reference.onsets.get(n).unwrap_or(&empty);
            let o = other.onsets.get(n).unwrap_or(&empty);
            let (mut worst, mut at_ms) = (0.0, f64::NAN);
            for (a, b) in r.iter().zip(o) {
                if (a - b).abs() > worst || at_ms.is_nan() {
                    (worst, at_ms) = ((a - b).abs(), *a);
                }
            }
            NeuronReport {
                neuron: n.clone(),
                count_reference: r.len(),
                count_other: o.len(),
                max_onset_difference_ms: worst,
                at_ms,
                pass: r.len() == o.len() && worst <= tol_ms,
            }
        })
        .collect();
    let pass = neurons.iter().all(|n| n.pass);
    SpikeComparison {
        reference: reference.label.clone(),
        other: other.label.clone(),
        onset_tolerance_ms: tol_ms,
        neurons,
        pass,
    }
}
