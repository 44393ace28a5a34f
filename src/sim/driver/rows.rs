//! The output grid and the rows a step produces, with what else it reports.

use super::{time_eq, Moduli};

/// The output grid k·dt, k = 1, 2, …, closed by the end of the run: when dt
/// does not divide it, the end is the last output time all the same.
#[derive(Debug, Clone, Copy)]
pub struct OutputGrid {
    pub dt: f64,
    /// Index of the next output time not yet produced.
    pub next: usize,
    /// The last output time (∞: none).
    pub end: f64,
}

impl OutputGrid {
    /// Index of the last output time, the end.
    pub(super) fn last(&self) -> usize {
        if self.end.is_finite() {
            // The end, unless k·dt hits it to rounding.
            let k = (self.end / self.dt).floor() as usize;
            if time_eq(k as f64 * self.dt, self.end) {
                k
            } else {
                k + 1
            }
        } else {
            usize::MAX
        }
    }

    pub fn time(&self, k: usize) -> f64 {
        if k >= self.last() {
            self.end
        } else {
            k as f64 * self.dt
        }
    }

    /// The output times up to `until` (to the last bits: a time that is
    /// `until` but for rounding counts), from `next` on.
    pub fn times_until(&self, until: f64) -> impl Iterator<Item = f64> + '_ {
        let slack = 1e-12 * until.abs().max(1.0);
        (self.next..=self.last())
            .map(|k| self.time(k))
            .take_while(move |&t| t <= until + slack)
    }
}

/// Output rows of one step: time, full state (in the monolithic layout) and
/// moduli, in flat storage reused from step to step.
#[derive(Debug, Default)]
pub struct Rows {
    pub n: usize,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
    pub k: Vec<Moduli>,
}

impl Rows {
    pub fn clear(&mut self) {
        self.t.clear();
        self.y.clear();
        self.k.clear();
    }

    /// Drops the rows after `t`.
    pub fn truncate_after(&mut self, t: f64) {
        let keep = self
            .t
            .iter()
            .position(|&r| r > t && !time_eq(r, t))
            .unwrap_or(self.t.len());
        self.t.truncate(keep);
        self.y.truncate(keep * self.n);
        self.k.truncate(keep);
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    pub fn state(&self, row: usize) -> &[f64] {
        &self.y[row * self.n..(row + 1) * self.n]
    }
}

/// What one step of an integration found.
#[derive(Debug, Default)]
pub struct StepReport {
    /// Time every instance stands at now.
    pub reached: f64,
    /// Accepted spike onsets in the step: (motoneuron, time), in time order.
    pub onsets: Vec<(usize, f64)>,
    /// Sensor crossings at `reached`: (sensor, on after it).
    pub crossings: Vec<(usize, bool)>,
    /// States at the output times passed.
    pub rows: Rows,
}

impl StepReport {
    /// Empty, for the states of a leg of `n` states.
    pub fn for_states(n: usize) -> StepReport {
        StepReport {
            rows: Rows {
                n,
                ..Rows::default()
            },
            ..StepReport::default()
        }
    }

    /// Cleared for the next step.
    pub fn clear(&mut self) {
        self.onsets.clear();
        self.crossings.clear();
        self.rows.clear();
    }
}
