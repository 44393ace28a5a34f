//! Measurements on simulated activity, independent of any study: spike
//! bursts, the step metrics of a run, and target verdicts.

pub mod metrics;
pub mod target;

/// Spikes further apart than this start a new burst \[ms\].
pub const BURST_GAP_MS: f64 = 50.0;

/// Spike times split into bursts at gaps longer than [`BURST_GAP_MS`].
pub fn bursts(times: &[f64]) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    for &t in times {
        match out.last_mut() {
            Some(b) if t - b[b.len() - 1] <= BURST_GAP_MS => b.push(t),
            _ => out.push(vec![t]),
        }
    }
    out
}
