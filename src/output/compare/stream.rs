//! The streaming comparison's state: one accumulator per shared column and a cursor over the other trace's rows.

use super::{
    switch_report, ColumnReport, Rows, Rules, SwitchTrack, TableError, Tolerance, TIME_COLUMN,
};

/// Per compared column: the running sums and extremes.
pub(super) struct Accumulator {
    pub(super) name: String,
    pub(super) j: usize,
    pub(super) k: usize,
    pub(super) tol: Tolerance,
    pub(super) sum: f64,
    pub(super) max_w: (f64, f64),
    pub(super) max_abs: (f64, f64),
    pub(super) reference: SwitchTrack,
    pub(super) other: SwitchTrack,
}

/// The other file's side of the walk: the rows just before and at or
/// after the current reference time, and every time seen (for coverage).
pub(super) struct OtherCursor<'a> {
    pub(super) rows: &'a mut dyn Rows,
    pub(super) prev: Vec<f64>,
    pub(super) cur: Vec<f64>,
    pub(super) have: bool,
    pub(super) times: Vec<f64>,
}

impl OtherCursor<'_> {
    pub(super) fn advance(&mut self, acc: &mut [Accumulator]) -> Result<(), TableError> {
        std::mem::swap(&mut self.prev, &mut self.cur);
        self.have = self.rows.next_row(&mut self.cur)?;
        if self.have {
            self.times.push(self.cur[0]);
            for a in acc.iter_mut() {
                a.other.push(self.cur[0], self.cur[a.k]);
            }
        }
        Ok(())
    }

    /// Whether the value at `t` would be interpolated across a gap of the
    /// other file: its two rows around `t` more than three steps apart
    /// (the larger of its own step before them and `reference_step`).
    pub(super) fn bridges_a_gap(&self, t: f64, reference_step: Option<f64>) -> bool {
        let n = self.times.len();
        if !self.have || self.cur[0] == t || n < 2 {
            return false;
        }
        let span = self.cur[0] - self.prev[0];
        let own = if n >= 3 {
            self.times[n - 2] - self.times[n - 3]
        } else {
            span
        };
        let step = own.max(reference_step.unwrap_or(0.0));
        span > 3.0 * step * (1.0 + 1e-9)
    }

    /// Column `k` at reference time `t` by linear interpolation, once the
    /// cursor stands on the first row at or after `t`; `None` outside.
    pub(super) fn at(&self, t: f64, k: usize) -> Option<f64> {
        if !self.have {
            return None;
        }
        if self.cur[0] == t {
            return Some(self.cur[k]);
        }
        if self.times.len() < 2 {
            return None; // before the other's first row
        }
        let w = (t - self.prev[0]) / (self.cur[0] - self.prev[0]);
        Some(self.prev[k] + w * (self.cur[k] - self.prev[k]))
    }
}

/// The selected columns the two headers share, as accumulators, and the
/// selected ones only one side has: (shared, only in the reference, only
/// in the other).
pub(super) fn pair_columns(
    rh: &[String],
    oh: &[String],
    select: impl Fn(&str) -> bool,
    tol: impl Fn(&str) -> Tolerance,
) -> (Vec<Accumulator>, Vec<String>, Vec<String>) {
    let selected = |h: &&String| h.as_str() != TIME_COLUMN && select(h);
    let mut acc = Vec::new();
    let mut only_in_reference = Vec::new();
    for (j, name) in rh.iter().enumerate().filter(|(_, h)| selected(h)) {
        match oh.iter().position(|h| h == name) {
            Some(k) => acc.push(Accumulator {
                name: name.clone(),
                j,
                k,
                tol: tol(name),
                sum: 0.0,
                max_w: (0.0, f64::NAN),
                max_abs: (0.0, f64::NAN),
                reference: SwitchTrack::new(),
                other: SwitchTrack::new(),
            }),
            None => only_in_reference.push(name.clone()),
        }
    }
    let only_in_other: Vec<String> = oh
        .iter()
        .filter(|h| selected(h) && !rh.contains(h))
        .cloned()
        .collect();
    (acc, only_in_reference, only_in_other)
}

impl Accumulator {
    /// Adds the reference's value `r` at `t` and the other's value there,
    /// if the other covers `t`; with `partial`, a row the other does not
    /// cover is left out of the reference's switches too.
    pub(super) fn add(&mut self, t: f64, r: f64, other: Option<f64>, partial: bool) {
        if partial && other.is_none() {
            return;
        }
        self.reference.push(t, r);
        let Some(v) = other else { return };
        let e = (v - r).abs();
        let w = e / (self.tol.atol + self.tol.rtol * r.abs());
        self.sum += w * w;
        if w > self.max_w.0 || self.max_w.1.is_nan() {
            self.max_w = (w, t);
        }
        if e > self.max_abs.0 || self.max_abs.1.is_nan() {
            self.max_abs = (e, t);
        }
    }

    /// The column's report over `compared` rows.
    pub(super) fn report(self, compared: usize, rules: &Rules) -> ColumnReport {
        let wrms = (self.sum / compared as f64).sqrt();
        let (switches, pass) = match rules.events_tol_ms {
            Some(tol_ms) if self.reference.binary => {
                let (report, pass) = switch_report(&self.reference, &self.other, tol_ms);
                (Some(report), pass)
            }
            _ => (
                None,
                wrms <= 1.0 && (!rules.max_weighted || self.max_w.0 <= 1.0),
            ),
        };
        ColumnReport {
            column: self.name,
            rtol: self.tol.rtol,
            atol: self.tol.atol,
            wrms,
            max_weighted: self.max_w.0,
            max_weighted_at_ms: self.max_w.1,
            max_abs_error: self.max_abs.0,
            at_ms: self.max_abs.1,
            switches,
            pass,
        }
    }
}
