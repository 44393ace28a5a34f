//! A run held in memory (a Python `Result`) written as the folder `stickleg
//! run --out` writes: its rows replayed through the same trace and spike
//! writers, and its run.json last with the files' sha256.

use std::collections::BTreeMap;
use std::path::Path;

use super::{io_error, FolderError};
use crate::model::joint::column_of;
use crate::output::set;
use crate::output::trace::{Layout, Row, Sink, SpikeWriter, TraceWriter};

/// A run's columns and onsets as held in memory: the trace's header, one
/// column of numbers per header entry, and each motoneuron's onsets \[ms\].
pub struct Held<'a> {
    pub header: &'a [String],
    pub columns: &'a [Vec<f64>],
    pub onsets: &'a BTreeMap<String, Vec<f64>>,
}

/// Why held data are no run's.
fn not_a_run(why: &str) -> FolderError {
    FolderError::NotARun(why.to_string())
}

/// The motoneurons in the muscles' order (the trace's `k_{column}`
/// columns), as a run's spikes.csv names them; onsets of any other name
/// after them, by name.
fn motoneurons<'a>(layout: &Layout, onsets: &'a BTreeMap<String, Vec<f64>>) -> Vec<&'a str> {
    let mut names: Vec<&str> = layout
        .muscles
        .iter()
        .filter_map(|m| onsets.keys().find(|k| column_of(k) == m))
        .map(String::as_str)
        .collect();
    let rest: Vec<&str> = onsets
        .keys()
        .map(String::as_str)
        .filter(|k| !names.contains(k))
        .collect();
    names.extend(rest);
    names
}

/// Writes `held` and `record` (run.json's contents, its `files` list made
/// anew) into the staging folder `out`, which messages call `shown`.
pub fn write_held(
    held: &Held<'_>,
    record: serde_json::Value,
    (out, shown): (&Path, &Path),
) -> Result<(), FolderError> {
    let Held {
        header,
        columns,
        onsets,
    } = *held;
    let layout = Layout::from_header(header)
        .filter(|_| columns.len() == header.len())
        .ok_or_else(|| not_a_run("its trace columns do not fit"))?;
    let rows = columns[0].len();
    if columns.iter().any(|c| c.len() != rows) {
        return Err(not_a_run("its trace columns differ in length"));
    }
    let mut record = record;
    match record.as_object_mut() {
        Some(fields) => drop(fields.remove("files")),
        None => return Err(not_a_run("its record is not a JSON object")),
    }
    let (trace_path, spikes_path) = (shown.join("trace.csv"), shown.join("spikes.csv"));
    let mut trace = TraceWriter::create(&out.join("trace.csv"), &trace_path, &layout)
        .map_err(io_error(&trace_path))?;
    let motoneurons = motoneurons(&layout, onsets);
    let mut spikes = SpikeWriter::create(&out.join("spikes.csv"), &spikes_path, &motoneurons)
        .map_err(io_error(&spikes_path))?;
    // Every onset, in time order, handed to the first row at or after it.
    let mut all: Vec<(usize, f64)> = motoneurons
        .iter()
        .enumerate()
        .flat_map(|(i, n)| onsets[*n].iter().map(move |&t| (i, t)))
        .collect();
    all.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let (n, first, m) = (
        layout.states.len(),
        1 + layout.angles.len(),
        layout.muscles.len(),
    );
    let mut y = vec![0.0; n];
    let mut next = 0;
    for (i, &t) in columns[0].iter().enumerate() {
        for (k, v) in y.iter_mut().enumerate() {
            *v = columns[first + k][i];
        }
        let upto = next + all[next..].iter().take_while(|s| s.1 <= t).count();
        let base = first + n;
        let tail: Vec<f64> = (base..base + 2 * m).map(|c| columns[c][i]).collect();
        let sensors: Vec<bool> = (0..layout.sensors.len())
            .map(|s| columns[base + 2 * m + s][i] != 0.0)
            .collect();
        let row = Row {
            t_ms: t,
            y: &y,
            moduli: &tail[..m],
            forces: &tail[m..],
            sensors: &sensors,
            new_spikes: &all[next..upto],
        };
        next = upto;
        trace.step(&row).map_err(io_error(&trace_path))?;
        spikes.step(&row).map_err(io_error(&spikes_path))?;
    }
    trace.commit().map_err(io_error(&trace_path))?;
    spikes.commit().map_err(io_error(&spikes_path))?;
    let record_path = shown.join("run.json");
    set::write_record(out, "run.json", record).map_err(io_error(&record_path))
}
