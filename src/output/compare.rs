//! Comparing two traces or two spike files: the check behind
//! `stickleg compare` and the golden-file tests.
//!
//! A trace is judged column by column. For every reference time t_i,
//! e_i = other(t_i) − ref(t_i) and w_i = 1 / (atol + rtol·|ref(t_i)|), the
//! weights of CVODE's error test. Two numbers per column: the root mean
//! square of e_i·w_i over the reference times (WRMS, a mean over time), and
//! its largest value, max_i |e_i|·w_i, which a single bad row cannot hide in
//! a mean. The other file is linearly interpolated at the reference times,
//! so the two may be sampled differently.
//!
//! [`Rules`] say what passes. The library's default for golden files is
//! WRMS ≤ 1. `stickleg compare` is strict by default:
//! - WRMS ≤ 1 and the largest weighted error ≤ 1 in every column;
//! - the other file covers the reference's time range, with no gap longer
//!   than three of its own median steps (and three reference steps);
//! - a column holding only 0 and 1 in the reference (the trigger) is
//!   compared as the times of its switches: the same number, each within
//!   the onset tolerance plus the coarser of the two files' steps there.
//!
//! Spike files are judged per neuron: the counts must agree, and the k-th
//! onsets may differ by at most the onset tolerance [ms].

use serde::Serialize;

use super::table::{SpikeTable, Table, TableError, TraceReader, TIME_COLUMN};

/// Tolerances of one column, in the column's own unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
}

/// What a trace comparison requires.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rules {
    /// The largest weighted error must be ≤ 1 too (not only the WRMS).
    pub max_weighted: bool,
    /// The other file must cover the reference's time range without gaps.
    pub coverage: bool,
    /// 0/1 columns are compared as switch times, with this tolerance [ms].
    pub events_tol_ms: Option<f64>,
}

impl Rules {
    /// WRMS ≤ 1 per column, over the rows the two files share.
    pub const WRMS: Rules = Rules {
        max_weighted: false,
        coverage: false,
        events_tol_ms: None,
    };

    /// Everything checked; `onset_tol_ms` for the switches of 0/1 columns.
    pub fn strict(onset_tol_ms: f64) -> Rules {
        Rules {
            max_weighted: true,
            coverage: true,
            events_tol_ms: Some(onset_tol_ms),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct ColumnReport {
    pub column: String,
    pub rtol: f64,
    pub atol: f64,
    pub wrms: f64,
    /// Largest |e_i|·w_i over the reference times.
    pub max_weighted: f64,
    /// Reference time of the largest weighted error [ms].
    pub max_weighted_at_ms: f64,
    pub max_abs_error: f64,
    /// Reference time of the largest absolute error [ms].
    pub at_ms: f64,
    /// For a 0/1 column compared as events: its switches.
    pub switches: Option<SwitchReport>,
    pub pass: bool,
}

/// The switches of a 0/1 column (time of the first row with the new value).
#[derive(Debug, Clone, Serialize)]
pub struct SwitchReport {
    pub count_reference: usize,
    pub count_other: usize,
    /// Largest |Δt| of the k-th switches [ms], and the reference time of it.
    pub max_difference_ms: f64,
    pub at_ms: f64,
    /// Whether every other value is 0 or 1 as well.
    pub other_is_binary: bool,
}

/// How well the other file covers the reference's time range.
#[derive(Debug, Clone, Serialize)]
pub struct Coverage {
    /// Reference time not covered at the start and at the end [ms].
    pub missing_at_start_ms: f64,
    pub missing_at_end_ms: f64,
    /// The longest step of the other file, as (from, to) [ms], if it is a gap.
    pub gap: Option<(f64, f64)>,
    pub complete: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct TraceComparison {
    pub reference: String,
    pub other: String,
    pub rows_compared: usize,
    pub rows_outside: usize,
    pub coverage: Coverage,
    pub rules: Rules,
    pub columns: Vec<ColumnReport>,
    /// Selected columns found in only one of the files (not compared).
    pub only_in_reference: Vec<String>,
    pub only_in_other: Vec<String>,
    pub pass: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("{reference} and {other} share no time: {reference} covers [{r0}, {r1}] ms, {other} [{o0}, {o1}] ms")]
    NoOverlap {
        reference: String,
        other: String,
        r0: f64,
        r1: f64,
        o0: f64,
        o1: f64,
    },
    #[error("no column to compare: the selection matches none of the columns the two files share")]
    NoColumns,
}

/// Whether `name` matches a pattern: exact, or with one `*` standing for
/// any run of characters (`*.V`, `MN_*`, `k_*`).
pub fn matches(pattern: &str, name: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == name,
        Some((head, tail)) => {
            name.len() >= head.len() + tail.len() && name.starts_with(head) && name.ends_with(tail)
        }
    }
}

/// Compares every column that both files have and `select` accepts (the
/// time column excepted), with the tolerances `tol` gives per column, by
/// [`Rules::WRMS`].
pub fn compare_traces(
    reference: &Table,
    other: &Table,
    select: impl Fn(&str) -> bool,
    tol: impl Fn(&str) -> Tolerance,
) -> Result<TraceComparison, CompareError> {
    compare_traces_with(reference, other, select, tol, Rules::WRMS)
}

fn median_step(t: &[f64]) -> f64 {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if d.is_empty() {
        return 0.0;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

fn coverage(reference: &[f64], other: &[f64]) -> Coverage {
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

/// A source of trace rows in time order: a [`Table`] in memory or a
/// [`TraceReader`] over a file, so that a comparison never needs a whole
/// file in memory (it keeps two rows of the other file, the time columns
/// and the switch times of 0/1 columns).
pub trait Rows {
    fn label(&self) -> &str;
    fn header(&self) -> &[String];
    /// The next row into `row`; `false` at the end.
    fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, TableError>;
}

impl<R: std::io::BufRead> Rows for TraceReader<R> {
    fn label(&self) -> &str {
        TraceReader::label(self)
    }
    fn header(&self) -> &[String] {
        &self.header
    }
    fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, TableError> {
        TraceReader::next_row(self, row)
    }
}

/// A [`Table`] read row by row.
pub struct TableRows<'a> {
    table: &'a Table,
    next: usize,
}

impl<'a> TableRows<'a> {
    pub fn new(table: &'a Table) -> Self {
        TableRows { table, next: 0 }
    }
}

impl Rows for TableRows<'_> {
    fn label(&self) -> &str {
        &self.table.label
    }
    fn header(&self) -> &[String] {
        &self.table.header
    }
    fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool, TableError> {
        if self.next >= self.table.rows() {
            return Ok(false);
        }
        row.clear();
        row.extend(self.table.columns.iter().map(|c| c[self.next]));
        self.next += 1;
        Ok(true)
    }
}

/// The switches of a 0/1 column as its rows go by: the time of each row
/// whose value differs from the row before, with the step that led to it.
/// The list is kept only while every value is 0 or 1.
#[derive(Default)]
struct SwitchTrack {
    last: Option<(f64, f64)>,
    binary: bool,
    changes: usize,
    switches: Vec<(f64, f64)>,
}

impl SwitchTrack {
    fn new() -> Self {
        SwitchTrack {
            binary: true,
            ..Default::default()
        }
    }

    fn push(&mut self, t: f64, v: f64) {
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

fn switch_report(r: &SwitchTrack, o: &SwitchTrack, tol_ms: f64) -> (SwitchReport, bool) {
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

/// Per compared column: the running sums and extremes.
struct Accumulator {
    name: String,
    j: usize,
    k: usize,
    tol: Tolerance,
    sum: f64,
    max_w: (f64, f64),
    max_abs: (f64, f64),
    reference: SwitchTrack,
    other: SwitchTrack,
}

/// The other file's side of the walk: the rows just before and at or
/// after the current reference time, and every time seen (for coverage).
struct OtherCursor<'a> {
    rows: &'a mut dyn Rows,
    prev: Vec<f64>,
    cur: Vec<f64>,
    have: bool,
    times: Vec<f64>,
}

impl OtherCursor<'_> {
    fn advance(&mut self, acc: &mut [Accumulator]) -> Result<(), TableError> {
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

    /// Column `k` at reference time `t` by linear interpolation, once the
    /// cursor stands on the first row at or after `t`; `None` outside.
    fn at(&self, t: f64, k: usize) -> Option<f64> {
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

/// Why a streamed comparison stopped: a malformed file or no common ground.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    #[error(transparent)]
    Table(#[from] TableError),
    #[error(transparent)]
    Compare(#[from] CompareError),
}

/// As [`compare_traces`], by the given rules.
pub fn compare_traces_with(
    reference: &Table,
    other: &Table,
    select: impl Fn(&str) -> bool,
    tol: impl Fn(&str) -> Tolerance,
    rules: Rules,
) -> Result<TraceComparison, CompareError> {
    compare_rows(
        &mut TableRows::new(reference),
        &mut TableRows::new(other),
        select,
        tol,
        rules,
    )
    .map_err(|e| match e {
        StreamError::Compare(e) => e,
        StreamError::Table(e) => unreachable!("a parsed table reads back: {e}"),
    })
}

/// The comparison itself, one pass over both sources in time order.
pub fn compare_rows(
    reference: &mut dyn Rows,
    other: &mut dyn Rows,
    select: impl Fn(&str) -> bool,
    tol: impl Fn(&str) -> Tolerance,
    rules: Rules,
) -> Result<TraceComparison, StreamError> {
    let (rh, oh) = (reference.header().to_vec(), other.header().to_vec());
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
    if acc.is_empty() {
        return Err(CompareError::NoColumns.into());
    }

    let mut rt = Vec::new();
    let mut row = Vec::new();
    let mut o = OtherCursor {
        rows: other,
        prev: Vec::new(),
        cur: Vec::new(),
        have: false,
        times: Vec::new(),
    };
    o.advance(&mut acc)?;
    let (mut compared, mut outside) = (0usize, 0usize);
    while reference.next_row(&mut row)? {
        let t = row[0];
        rt.push(t);
        while o.have && o.cur[0] < t {
            o.advance(&mut acc)?;
        }
        let inside = o.at(t, 0).is_some();
        for a in acc.iter_mut() {
            let r = row[a.j];
            a.reference.push(t, r);
            let Some(v) = o.at(t, a.k) else { continue };
            let e = (v - r).abs();
            let w = e / (a.tol.atol + a.tol.rtol * r.abs());
            a.sum += w * w;
            if w > a.max_w.0 || a.max_w.1.is_nan() {
                a.max_w = (w, t);
            }
            if e > a.max_abs.0 || a.max_abs.1.is_nan() {
                a.max_abs = (e, t);
            }
        }
        if inside {
            compared += 1;
        } else {
            outside += 1;
        }
    }
    while o.have {
        o.advance(&mut acc)?;
    }
    let ot = o.times;
    let other = o.rows;
    if compared == 0 {
        return Err(CompareError::NoOverlap {
            reference: reference.label().to_string(),
            other: other.label().to_string(),
            r0: rt[0],
            r1: rt[rt.len() - 1],
            o0: ot[0],
            o1: ot[ot.len() - 1],
        }
        .into());
    }
    let columns: Vec<ColumnReport> = acc
        .into_iter()
        .map(|a| {
            let wrms = (a.sum / compared as f64).sqrt();
            let (switches, pass) = match rules.events_tol_ms {
                Some(tol_ms) if a.reference.binary => {
                    let (report, pass) = switch_report(&a.reference, &a.other, tol_ms);
                    (Some(report), pass)
                }
                _ => (
                    None,
                    wrms <= 1.0 && (!rules.max_weighted || a.max_w.0 <= 1.0),
                ),
            };
            ColumnReport {
                column: a.name,
                rtol: a.tol.rtol,
                atol: a.tol.atol,
                wrms,
                max_weighted: a.max_w.0,
                max_weighted_at_ms: a.max_w.1,
                max_abs_error: a.max_abs.0,
                at_ms: a.max_abs.1,
                switches,
                pass,
            }
        })
        .collect();
    let coverage = coverage(&rt, &ot);
    let pass = columns.iter().all(|c| c.pass) && (!rules.coverage || coverage.complete);
    Ok(TraceComparison {
        reference: reference.label().to_string(),
        other: other.label().to_string(),
        rows_compared: compared,
        rows_outside: outside,
        coverage,
        rules,
        columns,
        only_in_reference,
        only_in_other,
        pass,
    })
}

#[derive(Debug, Clone, Serialize)]
pub struct NeuronReport {
    pub neuron: String,
    pub count_reference: usize,
    pub count_other: usize,
    /// Largest |Δt| of the k-th onsets over the spikes both have [ms].
    pub max_onset_difference_ms: f64,
    /// Reference time of that onset [ms] (NaN when there are none).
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

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        Table::parse(text, "t").unwrap()
    }

    #[test]
    fn wrms_of_a_constant_offset_is_offset_over_weight() {
        let a = table("t_ms,x\n0,10\n1,10\n2,10\n");
        let b = table("t_ms,x\n0,10.2\n1,10.2\n2,10.2\n");
        let c = compare_traces(
            &a,
            &b,
            |_| true,
            |_| Tolerance {
                rtol: 0.0,
                atol: 0.1,
            },
        )
        .unwrap();
        assert!((c.columns[0].wrms - 2.0).abs() < 1e-9);
        assert!(!c.pass);
        let c = compare_traces(
            &a,
            &b,
            |_| true,
            |_| Tolerance {
                rtol: 0.01,
                atol: 0.1,
            },
        )
        .unwrap();
        assert!(
            (c.columns[0].wrms - 1.0).abs() < 1e-9,
            "{}",
            c.columns[0].wrms
        );
    }

    #[test]
    fn the_other_file_is_interpolated_at_the_reference_times() {
        // A line sampled on two grids agrees exactly; a row of the
        // reference beyond the other's range is skipped.
        let a = table("t_ms,x\n0,0\n0.5,1\n1,2\n3,6\n");
        let b = table("t_ms,x,y\n0,0,0\n1,2,0\n2,4,0\n");
        let c = compare_traces(
            &a,
            &b,
            |_| true,
            |_| Tolerance {
                rtol: 0.0,
                atol: 1e-12,
            },
        )
        .unwrap();
        assert_eq!(c.columns.len(), 1);
        assert_eq!(c.columns[0].wrms, 0.0);
        assert_eq!((c.rows_compared, c.rows_outside), (3, 1));
        assert_eq!(c.only_in_other, ["y"]);
    }

    #[test]
    fn largest_error_and_its_time() {
        let a = table("t_ms,x\n0,0\n1,0\n2,0\n");
        let b = table("t_ms,x\n0,0\n1,-3\n2,1\n");
        let c = compare_traces(
            &a,
            &b,
            |_| true,
            |_| Tolerance {
                rtol: 0.0,
                atol: 1.0,
            },
        )
        .unwrap();
        assert_eq!((c.columns[0].max_abs_error, c.columns[0].at_ms), (3.0, 1.0));
    }

    #[test]
    fn disjoint_times_and_empty_selections_are_errors() {
        let a = table("t_ms,x\n0,0\n1,0\n");
        let b = table("t_ms,x\n5,0\n6,0\n");
        assert!(matches!(
            compare_traces(
                &a,
                &b,
                |_| true,
                |_| Tolerance {
                    rtol: 0.0,
                    atol: 1.0
                }
            ),
            Err(CompareError::NoOverlap { .. })
        ));
        assert!(matches!(
            compare_traces(
                &a,
                &a,
                |_| false,
                |_| Tolerance {
                    rtol: 0.0,
                    atol: 1.0
                }
            ),
            Err(CompareError::NoColumns)
        ));
    }

    #[test]
    fn patterns() {
        assert!(matches("*.V", "C1.V"));
        assert!(!matches("*.V", "C1.h"));
        assert!(matches("MN_*", "MN_pro"));
        assert!(matches("alpha_deg", "alpha_deg"));
        assert!(!matches("a*a", "a"));
    }

    #[test]
    fn spikes_pair_by_order_and_count() {
        let a = SpikeTable::parse("neuron,t_ms\nA,1\nA,2\nB,5\n", "a").unwrap();
        let b = SpikeTable::parse("neuron,t_ms\nA,1.01\nA,2.05\nB,5\nB,6\n", "b").unwrap();
        let c = compare_spikes(&a, &b, |_| true, 0.1);
        assert!(c.neurons[0].pass);
        assert!((c.neurons[0].max_onset_difference_ms - 0.05).abs() < 1e-12);
        assert_eq!(c.neurons[0].at_ms, 2.0);
        assert!(!c.neurons[1].pass, "count differs");
        assert!(!c.pass);
        assert!(!compare_spikes(&a, &b, |n| n == "A", 0.01).pass);
        assert!(compare_spikes(&a, &b, |n| n == "A", 0.05 + 1e-9).pass);
    }
}
