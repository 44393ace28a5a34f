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
//! onsets may differ by at most the onset tolerance \[ms\].

use serde::Serialize;

use super::table::{SpikeTable, Table, TableError, TraceReader, TIME_COLUMN};

mod spikes;
pub use spikes::{compare_spikes, NeuronReport, SpikeComparison};

mod switches;
use switches::{coverage, switch_report, SwitchTrack};

mod stream;
use stream::{pair_columns, OtherCursor};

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
    /// 0/1 columns are compared as switch times, with this tolerance \[ms\].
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
    /// Reference time of the largest weighted error \[ms\].
    pub max_weighted_at_ms: f64,
    pub max_abs_error: f64,
    /// Reference time of the largest absolute error \[ms\].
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
    /// Largest |Δt| of the k-th switches \[ms\], and the reference time of it.
    pub max_difference_ms: f64,
    pub at_ms: f64,
    /// Whether every other value is 0 or 1 as well.
    pub other_is_binary: bool,
}

/// How well the other file covers the reference's time range.
#[derive(Debug, Clone, Serialize)]
pub struct Coverage {
    /// Reference time not covered at the start and at the end \[ms\].
    pub missing_at_start_ms: f64,
    pub missing_at_end_ms: f64,
    /// The longest step of the other file, as (from, to) \[ms\], if it is a gap.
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
    let (mut acc, only_in_reference, only_in_other) = pair_columns(&rh, &oh, select, tol);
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
    // A partial file (coverage not required) is judged only where it has
    // data: reference rows outside it, or inside one of its gaps, are
    // neither compared nor counted in the reference's switches.
    let partial = !rules.coverage;
    while reference.next_row(&mut row)? {
        let t = row[0];
        let step = rt.last().map(|&p| t - p);
        rt.push(t);
        while o.have && o.cur[0] < t {
            o.advance(&mut acc)?;
        }
        let inside = o.at(t, 0).is_some() && !(partial && o.bridges_a_gap(t, step));
        for a in acc.iter_mut() {
            a.add(t, row[a.j], o.at(t, a.k).filter(|_| inside), partial);
        }
        *if inside { &mut compared } else { &mut outside } += 1;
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
        .map(|a| a.report(compared, &rules))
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

#[cfg(test)]
mod tests;
