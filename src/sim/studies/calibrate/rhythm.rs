//! Rhythms from threshold crossings: active intervals, their overlaps, the period and the share of its first half.

use super::Crossing;

/// Timing of a half-centre pair from the sign changes of V_a − V_b.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Rhythm {
    pub cycles: usize,
    pub period_mean: f64,
    pub period_min: f64,
    pub period_max: f64,
    /// Mean share of the period in which cell a is the more depolarised.
    pub share_a: f64,
}

/// Intervals in which V_a > V_b, from the crossings of one difference probe
/// (sorted by time), clipped to [0, t_end].
pub(super) fn active_intervals(crossings: &[&Crossing], t_end: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = match crossings.first() {
        Some(c) if !c.rising => Some(0.0),
        _ => None,
    };
    for c in crossings {
        match (c.rising, start) {
            (true, None) => start = Some(c.t),
            (false, Some(s)) => {
                out.push((s, c.t));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, t_end));
    }
    out
}

pub(super) fn overlap(intervals: &[(f64, f64)], from: f64, to: f64) -> f64 {
    intervals
        .iter()
        .map(|&(a, b)| (b.min(to) - a.max(from)).max(0.0))
        .sum()
}

pub(super) fn of_probe(crossings: &[Crossing], probe: usize) -> Vec<&Crossing> {
    crossings.iter().filter(|c| c.probe == probe).collect()
}

/// Period and share of a half-centre from the rising crossings after `from`.
pub(super) fn rhythm(crossings: &[&Crossing], from: f64) -> Option<Rhythm> {
    let rises: Vec<f64> = crossings
        .iter()
        .filter(|c| c.rising && c.t >= from)
        .map(|c| c.t)
        .collect();
    if rises.len() < 3 {
        return None;
    }
    let mut periods = Vec::new();
    let mut shares = Vec::new();
    for w in rises.windows(2) {
        let period = w[1] - w[0];
        let fall = crossings
            .iter()
            .find(|c| !c.rising && c.t > w[0] && c.t < w[1])?;
        periods.push(period);
        shares.push((fall.t - w[0]) / period);
    }
    let n = periods.len() as f64;
    Some(Rhythm {
        cycles: periods.len(),
        period_mean: periods.iter().sum::<f64>() / n,
        period_min: periods.iter().copied().fold(f64::INFINITY, f64::min),
        period_max: periods.iter().copied().fold(0.0, f64::max),
        share_a: shares.iter().sum::<f64>() / n,
    })
}

pub(super) fn range(values: impl Iterator<Item = f64>) -> f64 {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    hi - lo
}
