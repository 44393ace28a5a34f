//! `stickleg compare REF OTHER`: a trace or spike file against a reference.

use std::path::PathBuf;

use super::{print_stdout, CliError};
use crate::output::compare::{self, Tolerance};
use crate::output::table::{self, SpikeTable, TraceReader};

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
    /// Largest allowed difference of matching spike onsets [ms] (≥ 0).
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

fn non_negative(flag: &str, v: f64) -> Result<f64, CliError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(CliError::input(format!(
            "{flag}: must be finite and ≥ 0, got {v}"
        )))
    }
}

/// What a comparison prints, whether it passed, and its one-line verdict.
pub type Compared = (String, bool, String);

/// The comparison `args` ask for: the table (or its JSON with `--json`),
/// whether everything passed, and the one-line verdict. Bad input (flags,
/// unreadable or mixed files) is an error; a difference is not.
pub fn compare(args: &CompareArgs) -> Result<Compared, CliError> {
    let rtol = non_negative("--rtol", args.rtol)?;
    let atol = super::positive("--atol", args.atol)?;
    let onset_tol = non_negative("--onset-tol-ms", args.onset_tol_ms)?;
    for p in [&args.reference, &args.other] {
        check_set(p)?;
    }
    let kind = |p: &PathBuf| {
        table::is_spike_path(p)
            .map_err(|e| CliError::input(format!("{}: cannot read: {e}", p.display())))
    };
    match (kind(&args.reference)?, kind(&args.other)?) {
        (true, true) => spikes(args, onset_tol),
        (false, false) => traces(args, Tolerance { rtol, atol }, onset_tol),
        (r, _) => {
            let kind = |spikes: bool| if spikes { "a spike file" } else { "a trace" };
            Err(CliError::input(format!(
                "{} is {} but {} is {}: compare files of one kind",
                args.reference.display(),
                kind(r),
                args.other.display(),
                kind(!r)
            )))
        }
    }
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

/// `--columns`: every column, or those matching one of the patterns.
fn selected(args: &CompareArgs) -> impl Fn(&str) -> bool + '_ {
    |name: &str| args.columns.is_empty() || args.columns.iter().any(|p| compare::matches(p, name))
}

/// The format tags stickleg's trace and spike files carry.
const TRACE_TAG: &str = "stickleg-trace/1";
const SPIKES_TAG: &str = "stickleg-spikes/1";

fn table_error(e: table::TableError) -> CliError {
    CliError::input(e.to_string())
}

/// Two spike files, neuron by neuron.
fn spikes(args: &CompareArgs, onset_tol: f64) -> Result<Compared, CliError> {
    let r = SpikeTable::read(&args.reference).map_err(table_error)?;
    let o = SpikeTable::read(&args.other).map_err(table_error)?;
    for t in [&r, &o] {
        table::check_format_tag(&t.comments, SPIKES_TAG, &t.label).map_err(table_error)?;
    }
    let c = compare::compare_spikes(&r, &o, selected(args), onset_tol);
    if c.neurons.is_empty() {
        return Err(CliError::input(
            "--columns: no neuron of either spike file is selected",
        ));
    }
    let failed = c.neurons.iter().filter(|n| !n.pass).count();
    let text = if args.json {
        json(&c)?
    } else {
        spike_table(&c)
    };
    Ok((
        text,
        c.pass,
        format!("{failed} of {} neurons beyond tolerance", c.neurons.len()),
    ))
}

/// Two traces, streamed: two rows of the other file in memory.
fn traces(args: &CompareArgs, tol: Tolerance, onset_tol: f64) -> Result<Compared, CliError> {
    let mut r = TraceReader::open(&args.reference).map_err(table_error)?;
    let mut o = TraceReader::open(&args.other).map_err(table_error)?;
    for t in [&r, &o] {
        table::check_format_tag(&t.comments, TRACE_TAG, t.label()).map_err(table_error)?;
    }
    let mut rules = if args.wrms_only {
        compare::Rules::WRMS
    } else {
        compare::Rules::strict(onset_tol)
    };
    rules.coverage = !args.allow_partial;
    let c = compare::compare_rows(&mut r, &mut o, selected(args), |_| tol, rules)
        .map_err(|e| CliError::input(e.to_string()))?;
    let failed = c.columns.iter().filter(|x| !x.pass).count();
    let text = if args.json {
        json(&c)?
    } else {
        trace_table(&c)
    };
    let mut summary = format!("{failed} of {} columns beyond tolerance", c.columns.len());
    if rules.coverage && !c.coverage.complete {
        summary.push_str(&format!("; {}", coverage_text(&c.coverage, &c.other)));
    }
    Ok((text, c.pass, summary))
}

/// A file from a stickleg output folder is compared only if its folder
/// holds one run's set (its record's sha256 list matches): exit 1 if not.
fn check_set(path: &std::path::Path) -> Result<(), CliError> {
    use crate::output::set::{self, SetError};
    match set::verify_file(path) {
        Ok(_) => Ok(()),
        Err(e @ SetError::NoManifest { .. }) => {
            eprintln!("warning: {e}; {} is compared unchecked", path.display());
            Ok(())
        }
        Err(e) => Err(CliError::Mismatch(e.to_string())),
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
