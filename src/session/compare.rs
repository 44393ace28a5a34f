//! Compare a trace or spike file against a reference: the use case behind
//! `stickleg compare` and `stickleg.compare`. The faces parse their own
//! arguments into a [`CompareRequest`] and render the [`Comparison`].

use std::fmt;
use std::path::PathBuf;

use serde::Serialize;

use crate::output::compare::{self, Rules, SpikeComparison, TableRows, Tolerance, TraceComparison};
use crate::output::set::{self, SetError};
use crate::output::table::{self, SpikeTable, Table, TraceReader};

/// The format tags stickleg's trace and spike files carry.
const TRACE_TAG: &str = "stickleg-trace/1";
const SPIKES_TAG: &str = "stickleg-spikes/1";

/// What to compare and how strictly.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareRequest {
    /// A trace (first column t_ms) or a spike file (neuron,t_ms).
    pub reference: PathBuf,
    /// A file of the same kind; sampled at other times it is interpolated.
    pub other: PathBuf,
    /// Relative tolerance of trace values (≥ 0).
    pub rtol: f64,
    /// Absolute tolerance of trace values, in each column's own unit (> 0).
    pub atol: f64,
    /// Largest allowed difference of matching spike onsets \[ms\] (≥ 0).
    pub onset_tol_ms: f64,
    /// Patterns of the columns (or neurons) compared; `*` matches any run
    /// of characters. Empty: every shared one.
    pub columns: Vec<String>,
    /// Accept an other trace that covers part of the reference's range.
    pub allow_partial: bool,
    /// Judge trace columns by their WRMS alone.
    pub wrms_only: bool,
}

impl CompareRequest {
    /// `reference` against `other` with the defaults `stickleg compare` has.
    pub fn new(reference: PathBuf, other: PathBuf) -> Self {
        CompareRequest {
            reference,
            other,
            rtol: 1e-3,
            atol: 1e-3,
            onset_tol_ms: 0.1,
            columns: Vec::new(),
            allow_partial: false,
            wrms_only: false,
        }
    }
}

/// Why a comparison could not be made.
#[derive(Debug, Clone, PartialEq)]
pub enum CompareError {
    /// A request value out of range: the field (snake case, as Python
    /// spells it) and the rule broken.
    Field { field: &'static str, rule: String },
    /// Unreadable, malformed or mixed files, or no column selected.
    Input(String),
    /// A file from an output folder whose folder is not one run's set.
    Set(String),
}

impl fmt::Display for CompareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CompareError::Field { field, rule } => write!(f, "{field}: {rule}"),
            CompareError::Input(m) | CompareError::Set(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for CompareError {}

/// The result of a comparison: traces column by column, or spike files
/// neuron by neuron, with what was noticed on the way.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Comparison {
    Traces(TraceComparison),
    Spikes(SpikeComparison),
}

impl Comparison {
    pub fn pass(&self) -> bool {
        match self {
            Comparison::Traces(c) => c.pass,
            Comparison::Spikes(c) => c.pass,
        }
    }
}

/// A comparison and the warnings it gave (a file compared unchecked).
#[derive(Debug, Clone)]
pub struct Compared {
    pub comparison: Comparison,
    pub warnings: Vec<String>,
}

fn at_least_zero(field: &'static str, v: f64) -> Result<f64, CompareError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(CompareError::Field {
            field,
            rule: format!("must be finite and ≥ 0, got {v}"),
        })
    }
}

/// The request's tolerances, each checked: (trace tolerance, onset
/// tolerance \[ms\]).
fn tolerances(request: &CompareRequest) -> Result<(Tolerance, f64), CompareError> {
    let rtol = at_least_zero("rtol", request.rtol)?;
    let atol = match request.atol {
        a if a.is_finite() && a > 0.0 => a,
        a => {
            return Err(CompareError::Field {
                field: "atol",
                rule: format!("must be finite and > 0, got {a}"),
            })
        }
    };
    let onset_tol = at_least_zero("onset_tol_ms", request.onset_tol_ms)?;
    Ok((Tolerance { rtol, atol }, onset_tol))
}

/// The rules of a trace comparison `request` asks for.
fn rules(request: &CompareRequest, onset_tol: f64) -> Rules {
    let mut rules = if request.wrms_only {
        Rules::WRMS
    } else {
        Rules::strict(onset_tol)
    };
    rules.coverage = !request.allow_partial;
    rules
}

/// A run held in memory: its trace as a table (trace.csv's columns) and
/// its spike onsets.
pub struct InMemory<'a> {
    pub trace: &'a Table,
    pub spikes: &'a SpikeTable,
}

/// Compares two runs held in memory (the request's paths are not used):
/// the traces column by column and the onsets neuron by neuron, by the
/// same rules as two folders' files.
pub fn compare_runs(
    request: &CompareRequest,
    reference: InMemory<'_>,
    other: InMemory<'_>,
) -> Result<(TraceComparison, SpikeComparison), CompareError> {
    let (tol, onset_tol) = tolerances(request)?;
    let traces = compare::compare_rows(
        &mut TableRows::new(reference.trace),
        &mut TableRows::new(other.trace),
        selected(request),
        |_| tol,
        rules(request, onset_tol),
    )
    .map_err(|e| CompareError::Input(e.to_string()))?;
    let spikes =
        compare::compare_spikes(reference.spikes, other.spikes, selected(request), onset_tol);
    Ok((traces, spikes))
}

/// Compares the two files of `request`. Bad input (values, unreadable or
/// mixed files) is an error; a difference is not.
pub fn compare(request: &CompareRequest) -> Result<Compared, CompareError> {
    let (Tolerance { rtol, atol }, onset_tol) = tolerances(request)?;
    let mut warnings = Vec::new();
    for p in [&request.reference, &request.other] {
        match set::verify_file(p) {
            Ok(_) => {}
            Err(e @ SetError::NoManifest { .. }) => {
                warnings.push(format!("{e}; {} is compared unchecked", p.display()))
            }
            Err(e) => return Err(CompareError::Set(e.to_string())),
        }
    }
    let kind = |p: &PathBuf| {
        table::is_spike_path(p)
            .map_err(|e| CompareError::Input(format!("{}: cannot read: {e}", p.display())))
    };
    let comparison = match (kind(&request.reference)?, kind(&request.other)?) {
        (true, true) => Comparison::Spikes(spikes(request, onset_tol)?),
        (false, false) => Comparison::Traces(traces(request, Tolerance { rtol, atol }, onset_tol)?),
        (r, _) => {
            let kind = |spikes: bool| if spikes { "a spike file" } else { "a trace" };
            return Err(CompareError::Input(format!(
                "{} is {} but {} is {}: compare files of one kind",
                request.reference.display(),
                kind(r),
                request.other.display(),
                kind(!r)
            )));
        }
    };
    Ok(Compared {
        comparison,
        warnings,
    })
}

/// Every column, or those matching one of the patterns.
fn selected(request: &CompareRequest) -> impl Fn(&str) -> bool + '_ {
    |name: &str| {
        request.columns.is_empty() || request.columns.iter().any(|p| compare::matches(p, name))
    }
}

fn table_error(e: table::TableError) -> CompareError {
    CompareError::Input(e.to_string())
}

/// Two spike files, neuron by neuron.
fn spikes(request: &CompareRequest, onset_tol: f64) -> Result<SpikeComparison, CompareError> {
    let r = SpikeTable::read(&request.reference).map_err(table_error)?;
    let o = SpikeTable::read(&request.other).map_err(table_error)?;
    for t in [&r, &o] {
        table::check_format_tag(&t.comments, SPIKES_TAG, &t.label).map_err(table_error)?;
    }
    let c = compare::compare_spikes(&r, &o, selected(request), onset_tol);
    if c.neurons.is_empty() {
        return Err(CompareError::Field {
            field: "columns",
            rule: "no neuron of either spike file is selected".into(),
        });
    }
    Ok(c)
}

/// Two traces, streamed: two rows of the other file in memory.
fn traces(
    request: &CompareRequest,
    tol: Tolerance,
    onset_tol: f64,
) -> Result<TraceComparison, CompareError> {
    let mut r = TraceReader::open(&request.reference).map_err(table_error)?;
    let mut o = TraceReader::open(&request.other).map_err(table_error)?;
    for t in [&r, &o] {
        table::check_format_tag(&t.comments, TRACE_TAG, t.label()).map_err(table_error)?;
    }
    compare::compare_rows(
        &mut r,
        &mut o,
        selected(request),
        |_| tol,
        rules(request, onset_tol),
    )
    .map_err(|e| CompareError::Input(e.to_string()))
}
