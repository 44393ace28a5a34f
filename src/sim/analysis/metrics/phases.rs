//! Phases from sampled series: on-intervals, smoothing, turning points of
//! an angle, burst spans and trigger on-time.

use crate::sim::analysis::bursts;

use super::{SMOOTHING_MS, TURN_HYSTERESIS_DEG};

/// Centred moving average over `width` \[ms\] of a series sampled every `dt`.
pub fn smooth(x: &[f64], dt: f64, width: f64) -> Vec<f64> {
    let half = ((width / dt) / 2.0).round() as usize;
    let mut prefix = Vec::with_capacity(x.len() + 1);
    prefix.push(0.0);
    for v in x {
        prefix.push(prefix.last().unwrap() + v);
    }
    (0..x.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(x.len()));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

/// A turning point of a series: the extreme value, and the last sample
/// still within [`PLATEAU_DEG`] of it before the series turns, which is
/// where the movement away from the extreme starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    pub index: usize,
    pub value: f64,
    pub is_max: bool,
}

/// An angle creeping by less than this on a plateau is not moving \[deg\].
pub const PLATEAU_DEG: f64 = 0.5;

/// Alternating minima and maxima of a series, each confirmed once the
/// series has moved back by `hysteresis`.
pub fn turning_points(x: &[f64], hysteresis: f64) -> Vec<Turn> {
    let mut out = Vec::new();
    if x.is_empty() {
        return out;
    }
    // Extremes since the last turn, and the last sample on their plateau.
    let (mut lo, mut hi) = (0usize, 0usize);
    let (mut lo_end, mut hi_end) = (0usize, 0usize);
    let mut seeking: Option<bool> = None; // Some(true): seeking a max
    for i in 1..x.len() {
        if x[i] > x[hi] {
            hi = i;
        }
        if x[i] >= x[hi] - PLATEAU_DEG {
            hi_end = i;
        }
        if x[i] < x[lo] {
            lo = i;
        }
        if x[i] <= x[lo] + PLATEAU_DEG {
            lo_end = i;
        }
        let rising = x[i] - x[lo] >= hysteresis;
        let falling = x[hi] - x[i] >= hysteresis;
        match seeking {
            // The first extreme may be the start of the series, not a
            // turning point: only the direction is taken from it.
            None if rising => seeking = Some(true),
            None if falling => seeking = Some(false),
            Some(false) if rising => {
                out.push(Turn {
                    index: lo_end,
                    value: x[lo],
                    is_max: false,
                });
                seeking = Some(true);
            }
            Some(true) if falling => {
                out.push(Turn {
                    index: hi_end,
                    value: x[hi],
                    is_max: true,
                });
                seeking = Some(false);
            }
            _ => continue,
        }
        // A new search starts from here.
        lo = i;
        hi = i;
        lo_end = i;
        hi_end = i;
    }
    out
}

/// (onset, length) of each burst: length = last − first + mean ISI.
pub(super) fn burst_spans(spikes: &[f64]) -> Vec<(f64, f64)> {
    bursts(spikes)
        .into_iter()
        .map(|b| {
            let n = b.len();
            let span = b[n - 1] - b[0];
            let isi = if n > 1 { span / (n - 1) as f64 } else { 0.0 };
            (b[0], span + isi)
        })
        .collect()
}

/// Share of [a, b) with the trigger on.
pub(super) fn on_time(changes: &[(f64, bool)], at_start: bool, a: f64, b: f64) -> f64 {
    let mut state = at_start;
    let mut t_prev: f64 = 0.0;
    let mut on: f64 = 0.0;
    for &(t, s) in changes
        .iter()
        .chain(std::iter::once(&(f64::INFINITY, at_start)))
    {
        if state {
            on += (t.min(b) - t_prev.max(a)).max(0.0);
        }
        t_prev = t;
        state = s;
    }
    on
}

/// Phase metrics of one angle from its turning points in `window`:
/// rise fractions (minimum → next maximum over the minimum-to-minimum
/// period), the minima and maxima \[deg\], and the times of the maxima \[ms\].
pub(super) fn angle_phases(
    t: &[f64],
    x: &[f64],
    dt: f64,
    window: (f64, f64),
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let s = smooth(x, dt, SMOOTHING_MS);
    let tp: Vec<Turn> = turning_points(&s, TURN_HYSTERESIS_DEG)
        .into_iter()
        .filter(|p| t[p.index] >= window.0 && t[p.index] < window.1)
        .collect();
    let (mut rise, mut mins, mut maxs, mut max_times) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for w in tp.windows(3) {
        if !w[0].is_max && w[1].is_max && !w[2].is_max {
            rise.push((t[w[1].index] - t[w[0].index]) / (t[w[2].index] - t[w[0].index]));
        }
    }
    for p in &tp {
        if p.is_max {
            maxs.push(p.value);
            max_times.push(t[p.index]);
        } else {
            mins.push(p.value);
        }
    }
    (rise, mins, maxs, max_times)
}
