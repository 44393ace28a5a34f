//! Comparing two traces or two spike files: the check behind
//! `stickleg compare` and the golden-file tests.
//!
//! A trace is judged column by column with the weighted RMS norm CVODE
//! itself uses for its error test: for every reference time t_i,
//! e_i = other(t_i) − ref(t_i), w_i = 1 / (atol + rtol·|ref(t_i)|), and
//! WRMS = sqrt(mean((e_i·w_i)²)). A column passes when WRMS ≤ 1. The other
//! file is linearly interpolated at the reference times, so the two may be
//! sampled differently; reference rows outside the other's time range are
//! skipped and counted.
//!
//! Spike files are judged per neuron: the counts must agree, and the k-th
//! onsets may differ by at most the onset tolerance [ms].

use serde::Serialize;

use super::table::{SpikeTable, Table, TIME_COLUMN};

/// Tolerances of one column, in the column's own unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ColumnReport {
    pub column: String,
    pub rtol: f64,
    pub atol: f64,
    pub wrms: f64,
    pub max_abs_error: f64,
    /// Reference time of the largest absolute error [ms].
    pub at_ms: f64,
    pub pass: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct TraceComparison {
    pub reference: String,
    pub other: String,
    pub rows_compared: usize,
    pub rows_outside: usize,
    pub columns: Vec<ColumnReport>,
    /// Selected columns found in only one of the files (not compared).
    pub only_in_reference: Vec<String>,
    pub only_in_other: Vec<String>,
    pub pass: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("{reference} and {other} share no time: {reference} covers [{r0}, {r1}] ms, {other} [{o0}, {o1}] ms")]
    NoOverlap { reference: String, other: String, r0: f64, r1: f64, o0: f64, o1: f64 },
    #[error("no column to compare: the selection matches none of the columns the two files share")]
    NoColumns,
}

/// Whether `name` matches a pattern: exact, or with one `*` standing for
/// any run of characters (`*.V`, `MN_*`, `k_*`).
pub fn matches(pattern: &str, name: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == name,
        Some((head, tail)) => name.len() >= head.len() + tail.len() && name.starts_with(head) && name.ends_with(tail),
    }
}

/// Compares every column that both files have and `select` accepts (the
/// time column excepted), with the tolerances `tol` gives per column.
pub fn compare_traces(
    reference: &Table,
    other: &Table,
    select: impl Fn(&str) -> bool,
    tol: impl Fn(&str) -> Tolerance,
) -> Result<TraceComparison, CompareError> {
    let t = reference.time();
    let (o0, o1) = (other.time()[0], other.time()[other.rows() - 1]);
    let inside: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= o0 && t[i] <= o1).collect();
    if inside.is_empty() {
        return Err(CompareError::NoOverlap {
            reference: reference.label.clone(),
            other: other.label.clone(),
            r0: t[0],
            r1: t[t.len() - 1],
            o0,
            o1,
        });
    }
    let selected = |h: &&String| h.as_str() != TIME_COLUMN && select(h);
    let mut columns = Vec::new();
    let mut only_in_reference = Vec::new();
    for (j, name) in reference.header.iter().enumerate().filter(|(_, h)| selected(h)) {
        let Some(k) = other.header.iter().position(|h| h == name) else {
            only_in_reference.push(name.clone());
            continue;
        };
        let Tolerance { rtol, atol } = tol(name);
        let (mut sum, mut max_abs, mut at_ms) = (0.0, 0.0, t[inside[0]]);
        for &i in &inside {
            let r = reference.columns[j][i];
            let o = other.interpolate(k, t[i]).expect("inside the other's range");
            let e = (o - r).abs();
            sum += (e / (atol + rtol * r.abs())).powi(2);
            if e > max_abs {
                (max_abs, at_ms) = (e, t[i]);
            }
        }
        let wrms = (sum / inside.len() as f64).sqrt();
        columns.push(ColumnReport { column: name.clone(), rtol, atol, wrms, max_abs_error: max_abs, at_ms, pass: wrms <= 1.0 });
    }
    if columns.is_empty() {
        return Err(CompareError::NoColumns);
    }
    let only_in_other = other.header.iter().filter(|h| selected(h) && !reference.header.contains(h)).cloned().collect();
    let pass = columns.iter().all(|c| c.pass);
    Ok(TraceComparison {
        reference: reference.label.clone(),
        other: other.label.clone(),
        rows_compared: inside.len(),
        rows_outside: t.len() - inside.len(),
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
pub fn compare_spikes(reference: &SpikeTable, other: &SpikeTable, select: impl Fn(&str) -> bool, tol_ms: f64) -> SpikeComparison {
    let mut names: Vec<&String> = reference.onsets.keys().chain(other.onsets.keys()).filter(|n| select(n)).collect();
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
    SpikeComparison { reference: reference.label.clone(), other: other.label.clone(), onset_tolerance_ms: tol_ms, neurons, pass }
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
        let c = compare_traces(&a, &b, |_| true, |_| Tolerance { rtol: 0.0, atol: 0.1 }).unwrap();
        assert!((c.columns[0].wrms - 2.0).abs() < 1e-9);
        assert!(!c.pass);
        let c = compare_traces(&a, &b, |_| true, |_| Tolerance { rtol: 0.01, atol: 0.1 }).unwrap();
        assert!((c.columns[0].wrms - 1.0).abs() < 1e-9, "{}", c.columns[0].wrms);
    }

    #[test]
    fn the_other_file_is_interpolated_at_the_reference_times() {
        // A line sampled on two grids agrees exactly; a row of the
        // reference beyond the other's range is skipped.
        let a = table("t_ms,x\n0,0\n0.5,1\n1,2\n3,6\n");
        let b = table("t_ms,x,y\n0,0,0\n1,2,0\n2,4,0\n");
        let c = compare_traces(&a, &b, |_| true, |_| Tolerance { rtol: 0.0, atol: 1e-12 }).unwrap();
        assert_eq!(c.columns.len(), 1);
        assert_eq!(c.columns[0].wrms, 0.0);
        assert_eq!((c.rows_compared, c.rows_outside), (3, 1));
        assert_eq!(c.only_in_other, ["y"]);
    }

    #[test]
    fn largest_error_and_its_time() {
        let a = table("t_ms,x\n0,0\n1,0\n2,0\n");
        let b = table("t_ms,x\n0,0\n1,-3\n2,1\n");
        let c = compare_traces(&a, &b, |_| true, |_| Tolerance { rtol: 0.0, atol: 1.0 }).unwrap();
        assert_eq!((c.columns[0].max_abs_error, c.columns[0].at_ms), (3.0, 1.0));
    }

    #[test]
    fn disjoint_times_and_empty_selections_are_errors() {
        let a = table("t_ms,x\n0,0\n1,0\n");
        let b = table("t_ms,x\n5,0\n6,0\n");
        assert!(matches!(compare_traces(&a, &b, |_| true, |_| Tolerance { rtol: 0.0, atol: 1.0 }), Err(CompareError::NoOverlap { .. })));
        assert!(matches!(compare_traces(&a, &a, |_| false, |_| Tolerance { rtol: 0.0, atol: 1.0 }), Err(CompareError::NoColumns)));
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
