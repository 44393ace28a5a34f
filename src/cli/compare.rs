//! `stickleg compare REF OTHER`: a trace or spike file against a reference.

use std::path::PathBuf;

use super::{print_stdout, CliError};
use crate::output::compare;
use crate::session::{
    self,
    compare::{CompareError, CompareRequest, Comparison},
};

#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Reference file: a trace (first column t_ms) or a spike file (neuron,t_ms).
    pub reference: PathBuf,
    /// File to check, of the same kind; sampled at other times it is interpolated.
    pub other: PathBuf,
    /// Relative tolerance of trace values (≥ 0).
    #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Absolute tolerance of trace values, in each column's own unit (> 0).
    #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
    pub atol: f64,
    /// Largest allowed difference of matching spike onsets \[ms\] (≥ 0).
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    pub onset_tol_ms: f64,
    /// Columns (or neurons, for spike files) to compare, comma-separated;
    /// `*` matches any run of characters (`alpha_deg,beta_deg,*.V`). Default: all shared.
    #[arg(long, value_delimiter = ',')]
    pub columns: Vec<String>,
    /// Print the result as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Accept an other trace that covers only part of the reference's time
    /// range, or has gaps (by default that fails).
    #[arg(long)]
    pub allow_partial: bool,
    /// Judge trace columns by their WRMS alone, as the golden-file tests
    /// do (by default the largest weighted error must be ≤ 1 as well, and
    /// 0/1 columns are compared as switch times).
    #[arg(long)]
    pub wrms_only: bool,
}

impl CompareArgs {
    /// The flags as the library's request.
    pub fn request(&self) -> CompareRequest {
        CompareRequest {
            reference: self.reference.clone(),
            other: self.other.clone(),
            rtol: self.rtol,
            atol: self.atol,
            onset_tol_ms: self.onset_tol_ms,
            columns: self.columns.clone(),
            allow_partial: self.allow_partial,
            wrms_only: self.wrms_only,
        }
    }
}

/// What a comparison prints, whether it passed, and its one-line verdict.
pub type Compared = (String, bool, String);

/// The comparison `args` ask for: the table (or its JSON with `--json`),
/// whether everything passed, and the one-line verdict. Bad input (flags,
/// unreadable or mixed files) is an error; a difference is not; a folder
/// that is not one run's set exits 1.
pub fn compare(args: &CompareArgs) -> Result<Compared, CliError> {
    let done = session::compare::compare(&args.request()).map_err(|e| match e {
        CompareError::Field { field, rule } => {
            CliError::input(format!("--{}: {rule}", field.replace('_', "-")))
        }
        CompareError::Input(m) => CliError::input(m),
        CompareError::Set(m) => CliError::Mismatch(m),
    })?;
    for w in &done.warnings {
        eprintln!("warning: {w}");
    }
    let pass = done.comparison.pass();
    let (text, summary) = match &done.comparison {
        Comparison::Spikes(c) => {
            let failed = c.neurons.iter().filter(|n| !n.pass).count();
            (
                if args.json { json(c)? } else { spike_table(c) },
                format!("{failed} of {} neurons beyond tolerance", c.neurons.len()),
            )
        }
        Comparison::Traces(c) => {
            let failed = c.columns.iter().filter(|x| !x.pass).count();
            let mut summary = format!("{failed} of {} columns beyond tolerance", c.columns.len());
            if c.rules.coverage && !c.coverage.complete {
                summary.push_str(&format!("; {}", coverage_text(&c.coverage, &c.other)));
            }
            (if args.json { json(c)? } else { trace_table(c) }, summary)
        }
    };
    Ok((text, pass, summary))
}

pub fn run(args: &CompareArgs) -> Result<(), CliError> {
    let (text, pass, summary) = compare(args)?;
    print_stdout(&text)?;
    if pass {
        Ok(())
    } else {
        Err(CliError::Mismatch(summary))
    }
}

fn json<T: serde::Serialize>(value: &T) -> Result<String, CliError> {
    let mut s = serde_json::to_string_pretty(value).map_err(|e| CliError::Run(e.into()))?;
    s.push('\n');
    Ok(s)
}

/// Where the other file falls short of the reference's time range.
fn coverage_text(c: &compare::Coverage, other: &str) -> String {
    let mut parts = Vec::new();
    if c.missing_at_start_ms > 0.0 {
        parts.push(format!(
            "{other} starts {:.6} ms after the reference",
            c.missing_at_start_ms
        ));
    }
    if c.missing_at_end_ms > 0.0 {
        parts.push(format!(
            "{other} ends {:.6} ms before the reference",
            c.missing_at_end_ms
        ));
    }
    if let Some((a, b)) = c.gap {
        parts.push(format!("{other} has a gap from {a} to {b} ms"));
    }
    format!("{} (--allow-partial accepts that)", parts.join("; "))
}

fn trace_table(c: &compare::TraceComparison) -> String {
    let mut s = format!(
        "{} vs {}: {} rows compared, {} reference rows outside the other's time range\n",
        c.reference, c.other, c.rows_compared, c.rows_outside
    );
    if !c.coverage.complete {
        s.push_str(&format!(
            "coverage: {}{}\n",
            coverage_text(&c.coverage, &c.other),
            if c.rules.coverage { "" } else { " (accepted)" }
        ));
    }
    s.push_str(&format!(
        "{:<14} {:>10} {:>10} {:>12} {:>12} {:>14} {:>12}  {}\n",
        "column", "rtol", "atol", "WRMS", "max weighted", "max |error|", "at t [ms]", "result"
    ));
    for x in &c.columns {
        let result = if x.pass { "pass" } else { "FAIL" };
        if let Some(sw) = &x.switches {
            s.push_str(&format!(
                "{:<14} switches: {} vs {}, largest |dt| {:.6} ms at {:.3} ms{}  {result}\n",
                x.column,
                sw.count_reference,
                sw.count_other,
                sw.max_difference_ms,
                sw.at_ms,
                if sw.other_is_binary {
                    ""
                } else {
                    ", other not 0/1"
                }
            ));
            continue;
        }
        s.push_str(&format!(
            "{:<14} {:>10.3e} {:>10.3e} {:>12.4e} {:>12.4e} {:>14.6e} {:>12.3}  {result}\n",
            x.column, x.rtol, x.atol, x.wrms, x.max_weighted, x.max_abs_error, x.at_ms
        ));
    }
    for (names, file) in [
        (&c.only_in_reference, &c.reference),
        (&c.only_in_other, &c.other),
    ] {
        if !names.is_empty() {
            s.push_str(&format!(
                "only in {file} (not compared): {}\n",
                names.join(", ")
            ));
        }
    }
    s.push_str(if c.rules.max_weighted {
        "weighted error = |other - ref| / (atol + rtol |ref|) at each reference time; a column passes when its RMS over time (WRMS) <= 1 and its largest value <= 1\n0/1 columns: the same switches, each within --onset-tol-ms plus the coarser sampling step there\n"
    } else {
        "weighted error = |other - ref| / (atol + rtol |ref|) at each reference time; a column passes when its RMS over time (WRMS) <= 1 (--wrms-only)\n"
    });
    s
}

fn spike_table(c: &compare::SpikeComparison) -> String {
    let mut s = format!(
        "{} vs {}: spike onsets, tolerance {} ms\n",
        c.reference, c.other, c.onset_tolerance_ms
    );
    s.push_str(&format!(
        "{:<10} {:>8} {:>8} {:>8} {:>18} {:>12}  {}\n",
        "neuron", "n ref", "n other", "n diff", "max |dt| [ms]", "at t [ms]", "result"
    ));
    for n in &c.neurons {
        s.push_str(&format!(
            "{:<10} {:>8} {:>8} {:>+8} {:>18.6e} {:>12.3}  {}\n",
            n.neuron,
            n.count_reference,
            n.count_other,
            n.count_other as i64 - n.count_reference as i64,
            n.max_onset_difference_ms,
            n.at_ms,
            if n.pass { "pass" } else { "FAIL" }
        ));
    }
    s.push_str("a neuron passes when both files have the same number of onsets and the k-th onsets differ by <= the tolerance\n");
    s
}
