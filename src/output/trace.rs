//! The closed-loop trace and spike files, streamed row by row.

use std::io::{self, Write};
use std::path::Path;

use super::atomic::AtomicFile;
use crate::model::joint::{muscle_column, muscle_of_column};

/// One output step as a sink sees it: plain numbers, no solver types.
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    pub t_ms: f64,
    /// The state vector, in the model's state order.
    pub y: &'a [f64],
    /// The muscles' moduli [mN/mm²], the joints' pairs in turn (the
    /// paper's: protractor, retractor, levator, depressor).
    pub moduli: &'a [f64],
    /// The same muscles' forces \[mN\].
    pub forces: &'a [f64],
    /// Each sensor's state, in the layout's sensors' order.
    pub sensors: &'a [bool],
    /// Spike onsets since the previous row: (motoneuron index, time \[ms\]).
    pub new_spikes: &'a [(usize, f64)],
}

/// Where a run's output steps go: a file format, or memory. A sink's error
/// stops the run (a full disk, a caller's interrupt).
pub trait Sink {
    fn step(&mut self, row: &Row<'_>) -> io::Result<()>;
}

/// The format line each CSV file begins with (readers skip `#` lines).
pub const TRACE_FORMAT: &str = "# format stickleg-trace/1";
pub const SPIKES_FORMAT: &str = "# format stickleg-spikes/1";

/// The paper's trace columns after the state names: its four muscles'
/// moduli and forces, and the trigger.
pub const TRACE_TAIL: [&str; 9] = [
    "k_pro", "k_ret", "k_lev", "k_dep", "F_pro", "F_ret", "F_lev", "F_dep", "trigger",
];

/// What a trace's columns are, from the leg they record: `t_ms`, each
/// joint's angle in degrees (`{angle}_deg`), every state by name, each
/// muscle's modulus (`k_{muscle}`) [mN/mm²], each muscle's force
/// (`F_{muscle}`) \[mN\] and each sensor's state (0/1): a leg's `trigger`;
/// a body's legs' triggers (`front.trigger`) and its sensory pathways.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    /// The state names, in state-vector order.
    pub states: Vec<String>,
    /// Each joint's angle: its state name and its index among the states.
    pub angles: Vec<(String, usize)>,
    /// Each muscle's column name, in the moduli's order.
    pub muscles: Vec<String>,
    /// The sensors' column names.
    pub sensors: Vec<String>,
}

impl Layout {
    /// The header line (without newline).
    pub fn header(&self) -> String {
        let mut h = vec!["t_ms".to_string()];
        h.extend(self.angles.iter().map(|(name, _)| format!("{name}_deg")));
        h.extend(self.states.iter().cloned());
        h.extend(self.muscles.iter().map(|m| muscle_column("k", m)));
        h.extend(self.muscles.iter().map(|m| muscle_column("F", m)));
        h.extend(self.sensors.iter().cloned());
        h.join(",")
    }

    /// The layout a header line names (a trace's columns read back): the
    /// `_deg` columns after `t_ms` are the joints' angles, each joint has
    /// two muscles, and the sensors follow the last force (`F_`) column,
    /// one at least. `None` for a header that is not a trace's.
    pub fn from_header(header: &[String]) -> Option<Layout> {
        let joints = header
            .iter()
            .skip(1)
            .take_while(|c| c.ends_with("_deg"))
            .count();
        let muscles = 2 * joints;
        let n_sensors = header
            .iter()
            .rev()
            .take_while(|c| muscle_of_column("F", c).is_none())
            .count();
        let states_end = header.len().checked_sub(2 * muscles + n_sensors)?;
        if header.first()? != "t_ms" || n_sensors == 0 || states_end < 1 + joints {
            return None;
        }
        let states = header[1 + joints..states_end].to_vec();
        let angles = header[1..1 + joints]
            .iter()
            .map(|c| {
                let name = c.strip_suffix("_deg").expect("counted above");
                let index = states.iter().position(|s| s == name)?;
                Some((name.to_string(), index))
            })
            .collect::<Option<_>>()?;
        let muscles = header[states_end..states_end + muscles]
            .iter()
            .map(|c| muscle_of_column("k", c))
            .collect::<Option<_>>()?;
        Some(Layout {
            states,
            angles,
            muscles,
            sensors: header[header.len() - n_sensors..].to_vec(),
        })
    }
}

/// trace.csv: the columns of a [`Layout`], one row per output step.
pub struct TraceWriter {
    file: AtomicFile,
    layout: Layout,
    /// Named in an I/O error.
    shown: String,
}

impl TraceWriter {
    /// `layout`: the columns; `shown` is the path an I/O error names.
    pub fn create(path: &Path, shown: &Path, layout: &Layout) -> io::Result<Self> {
        let shown = shown.display().to_string();
        let mut file = AtomicFile::create(path).map_err(|e| named(&shown, e))?;
        writeln!(file, "{TRACE_FORMAT}\n{}", layout.header()).map_err(|e| named(&shown, e))?;
        Ok(TraceWriter {
            file,
            layout: layout.clone(),
            shown,
        })
    }

    pub fn commit(self) -> io::Result<()> {
        self.file.commit()
    }

    /// Keeps what was written under `path` (for a run that failed).
    pub fn commit_as(self, path: &Path) -> io::Result<()> {
        self.file.commit_as(path)
    }
}

impl Sink for TraceWriter {
    fn step(&mut self, row: &Row<'_>) -> io::Result<()> {
        write_row(&mut self.file, row, &self.layout).map_err(|e| named(&self.shown, e))
    }
}

/// An I/O error that names the file it hit.
fn named(path: &str, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("{path}: {e}"))
}

/// A trace row's numbers, in the header's order: t, the joints' angles in
/// degrees, the states, the moduli, the forces and the sensors (0 or 1).
pub fn row_values<'a>(row: &'a Row<'_>, layout: &'a Layout) -> impl Iterator<Item = f64> + 'a {
    std::iter::once(row.t_ms)
        .chain(layout.angles.iter().map(|&(_, i)| row.y[i].to_degrees()))
        .chain(row.y.iter().copied())
        .chain(row.moduli.iter().copied())
        .chain(row.forces.iter().copied())
        .chain(row.sensors.iter().map(|&on| f64::from(u8::from(on))))
}

/// One trace row: [`row_values`], comma-separated. Numbers use Rust's
/// shortest round-trip form, so the file read back gives the same f64
/// values (a sensor's 0.0 and 1.0 print as `0` and `1`).
pub fn write_row(f: &mut impl Write, row: &Row<'_>, layout: &Layout) -> io::Result<()> {
    for (i, v) in row_values(row, layout).enumerate() {
        if i > 0 {
            f.write_all(b",")?;
        }
        write!(f, "{v}")?;
    }
    writeln!(f)
}

/// spikes.csv: `neuron,t_ms`, one row per motoneuron spike onset, in time
/// order, streamed as the run goes.
pub struct SpikeWriter {
    file: AtomicFile,
    /// The motoneurons' names, by index.
    names: Vec<String>,
    shown: String,
}

impl SpikeWriter {
    /// `names`: the motoneurons by index; `shown`: the path an error names.
    pub fn create(path: &Path, shown: &Path, names: &[impl AsRef<str>]) -> io::Result<Self> {
        let shown = shown.display().to_string();
        let mut file = AtomicFile::create(path).map_err(|e| named(&shown, e))?;
        writeln!(file, "{SPIKES_FORMAT}\nneuron,t_ms").map_err(|e| named(&shown, e))?;
        Ok(SpikeWriter {
            file,
            names: names.iter().map(|n| n.as_ref().to_string()).collect(),
            shown,
        })
    }

    pub fn commit(self) -> io::Result<()> {
        self.file.commit()
    }

    /// Keeps what was written under `path` (for a run that failed).
    pub fn commit_as(self, path: &Path) -> io::Result<()> {
        self.file.commit_as(path)
    }
}

impl Sink for SpikeWriter {
    fn step(&mut self, row: &Row<'_>) -> io::Result<()> {
        for &(i, t) in row.new_spikes {
            writeln!(self.file, "{},{t}", self.names[i]).map_err(|e| named(&self.shown, e))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_header_read_back_gives_its_layout() {
        let layout = Layout {
            states: ["C1_V", "alpha", "alpha_dot", "gamma", "gamma_dot"]
                .map(String::from)
                .to_vec(),
            angles: vec![("alpha".into(), 1), ("gamma".into(), 3)],
            muscles: ["pro", "ret", "flx", "ext"].map(String::from).to_vec(),
            sensors: vec!["trigger".into()],
        };
        let header: Vec<String> = layout.header().split(',').map(String::from).collect();
        assert_eq!(header[..3], ["t_ms", "alpha_deg", "gamma_deg"]);
        assert_eq!(header.len(), 1 + 2 + 5 + 8 + 1);
        assert_eq!(Layout::from_header(&header), Some(layout));
        // Not a trace's: no sensor last, or an angle that is no state.
        assert_eq!(Layout::from_header(&header[..header.len() - 1]), None);
        let mut two = header.clone();
        two.push("hind_touch".into());
        let got = Layout::from_header(&two).expect("two sensors");
        assert_eq!(got.sensors, ["trigger", "hind_touch"]);
        let mut bad = header.clone();
        bad[1] = "delta_deg".into();
        assert_eq!(Layout::from_header(&bad), None);
    }
}
