//! A run held in memory, column by column, as trace.csv and spikes.csv
//! hold it: the same columns and the same f64 values the files read back.

use std::collections::BTreeMap;
use std::io;

use super::trace::{row_values, Layout, Row, Sink};

/// The in-memory sink: trace columns in trace.csv's order and the spike
/// onsets of each motoneuron.
#[derive(Debug, Clone, Default)]
pub struct Arrays {
    /// trace.csv's column names.
    pub header: Vec<String>,
    /// One vector per column, one value per output step.
    pub columns: Vec<Vec<f64>>,
    /// Onset times \[ms\] of each motoneuron, by index.
    pub onsets: Vec<Vec<f64>>,
    motoneurons: Vec<String>,
    layout: Layout,
}

impl Arrays {
    /// `layout`: the trace's columns; `motoneurons`: their names, by index.
    pub fn new(layout: &Layout, motoneurons: &[String]) -> Self {
        let header: Vec<String> = layout.header().split(',').map(String::from).collect();
        Arrays {
            columns: vec![Vec::new(); header.len()],
            header,
            onsets: vec![Vec::new(); motoneurons.len()],
            motoneurons: motoneurons.to_vec(),
            layout: layout.clone(),
        }
    }

    /// The onsets keyed by motoneuron name.
    pub fn onsets_by_name(&self) -> BTreeMap<String, Vec<f64>> {
        self.motoneurons
            .iter()
            .cloned()
            .zip(self.onsets.iter().cloned())
            .collect()
    }
}

impl Sink for Arrays {
    fn step(&mut self, row: &Row<'_>) -> io::Result<()> {
        for (column, v) in self.columns.iter_mut().zip(row_values(row, &self.layout)) {
            column.push(v);
        }
        for &(i, t) in row.new_spikes {
            self.onsets[i].push(t);
        }
        Ok(())
    }
}
