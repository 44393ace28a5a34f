//! 0/1 columns compared as lists of switch times, and the time coverage of two traces.

use super::{Coverage, SwitchReport};

pub(super) fn median_step(t: &[f64]) -> f64 {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if d.is_empty() {
        return 0.0;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

pub(super) fn coverage(reference: &[f64], other: &[f64]) -> Coverage {
    let slack = |t: f64| 1e-9 * t.abs().max(1.0);
    let (r0, r1) = (reference[0], reference[reference.len() - 1]);
    let (o0, o1) = (other[0], other[other.len() - 1]);
    let missing_at_start_ms = if o0 > r0 + slack(r0) { o0 - r0 } else { 0.0 };
    let missing_at_end_ms = if o1 < r1 - slack(r1) { r1 - o1 } else { 0.0 };
    let limit = 3.0 * median_step(other).max(median_step(reference));
    let gap = other
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|(a, b)| b - a > limit + slack(*b))
        .max_by(|x, y| (x.1 - x.0).total_cmp(&(y.1 - y.0)));
    Coverage {
        missing_at_start_ms,
        missing_at_end_ms,
        gap,
        complete: missing_at_start_ms == 0.0 && missing_at_end_ms == 0.0 && gap.is_none(),
    }
}

/// The switches of a 0/1 column as its rows go by: the time of each row
/// whose value differs from the row before, with the step that led to it.
/// The list is kept only while every value is 0 or 1.
#[derive(Default)]
pub(super) struct SwitchTrack {
    pub(super) last: Option<(f64, f64)>,
    pub(super) binary: bool,
    pub(super) changes: usize,
    pub(super) switches: Vec<(f64, f64)>,
}

impl SwitchTrack {
    pub(super) fn new() -> Self {
        SwitchTrack {
            binary: true,
            ..Default::default()
        }
    }

    pub(super) fn push(&mut self, t: f64, v: f64) {
        if let Some((t0, v0)) = self.last {
            if v != v0 {
                self.changes += 1;
                if self.binary {
                    self.switches.push((t, t - t0));
                }
            }
        }
        if v != 0.0 && v != 1.0 && self.binary {
            self.binary = false;
            self.switches = Vec::new();
        }
        self.last = Some((t, v));
    }
}

pub(super) fn switch_report(r: &SwitchTrack, o: &SwitchTrack, tol_ms: f64) -> (SwitchReport, bool) {
    let (mut worst, mut at_ms, mut within) = (0.0f64, f64::NAN, true);
    for (a, b) in r.switches.iter().zip(&o.switches) {
        let d = (a.0 - b.0).abs();
        within &= d <= tol_ms + a.1.max(b.1);
        if d > worst || at_ms.is_nan() {
            (worst, at_ms) = (d, a.0);
        }
    }
    let pass = within && r.switches.len() == o.changes && o.binary;
    (
        SwitchReport {
            count_reference: r.switches.len(),
            count_other: o.changes,
            max_difference_ms: worst,
            at_ms,
            other_is_binary: o.binary,
        },
        pass,
    )
}
