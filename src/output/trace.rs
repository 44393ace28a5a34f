//! The closed-loop trace and spike files, streamed row by row.

use std::io::{self, Write};
use std::path::Path;

use super::atomic::AtomicFile;
use crate::sim::closed_loop::{Sample, MOTONEURONS};

/// The format line each CSV file begins with (readers skip `#` lines).
pub const TRACE_FORMAT: &str = "# format stickleg-trace/1";
pub const SPIKES_FORMAT: &str = "# format stickleg-spikes/1";

/// Columns after the state names.
pub const TRACE_TAIL: [&str; 9] = [
    "k_pro", "k_ret", "k_lev", "k_dep", "F_pro", "F_ret", "F_lev", "F_dep", "trigger",
];

/// trace.csv: `t_ms, alpha_deg, beta_deg`, every state by its `describe`
/// name, the four moduli [mN/mm²], the four forces [mN] and the trigger (0/1).
pub struct TraceWriter {
    file: AtomicFile,
    alpha: usize,
}

impl TraceWriter {
    /// `states` are the state names in state-vector order; `alpha` is α's index.
    pub fn create(path: &Path, states: &[String], alpha: usize) -> io::Result<Self> {
        let mut file = AtomicFile::create(path)?;
        writeln!(file, "{TRACE_FORMAT}\n{}", header(states))?;
        Ok(TraceWriter { file, alpha })
    }

    pub fn row(&mut self, s: &Sample<'_>) -> io::Result<()> {
        write_row(&mut self.file, s, self.alpha)
    }

    pub fn commit(self) -> io::Result<()> {
        self.file.commit()
    }

    /// Keeps what was written under `path` (for a run that failed).
    pub fn commit_as(self, path: &Path) -> io::Result<()> {
        self.file.commit_as(path)
    }
}

/// The header line of a trace (without newline).
pub fn header(states: &[String]) -> String {
    let mut h = vec!["t_ms", "alpha_deg", "beta_deg"];
    h.extend(states.iter().map(String::as_str));
    h.extend(TRACE_TAIL);
    h.join(",")
}

/// One trace row. Numbers use Rust's shortest round-trip form, so the file
/// read back gives the same f64 values.
pub fn write_row(f: &mut impl Write, s: &Sample<'_>, alpha: usize) -> io::Result<()> {
    write!(
        f,
        "{},{},{}",
        s.t,
        s.y[alpha].to_degrees(),
        s.y[alpha + 2].to_degrees()
    )?;
    for v in s.y {
        write!(f, ",{v}")?;
    }
    let k = &s.k;
    for v in [k.k_protractor, k.k_retractor, k.k_levator, k.k_depressor]
        .iter()
        .chain(&s.forces)
    {
        write!(f, ",{v}")?;
    }
    writeln!(f, ",{}", u8::from(s.trigger))
}

/// spikes.csv: `neuron,t_ms`, one row per motoneuron spike onset, in time
/// order, streamed as the run goes.
pub struct SpikeWriter {
    file: AtomicFile,
    pub counts: [usize; 4],
}

impl SpikeWriter {
    pub fn create(path: &Path) -> io::Result<Self> {
        let mut file = AtomicFile::create(path)?;
        writeln!(file, "{SPIKES_FORMAT}\nneuron,t_ms")?;
        Ok(SpikeWriter {
            file,
            counts: [0; 4],
        })
    }

    pub fn write(&mut self, spikes: &[(usize, f64)]) -> io::Result<()> {
        for &(i, t) in spikes {
            writeln!(self.file, "{},{t}", MOTONEURONS[i])?;
            self.counts[i] += 1;
        }
        Ok(())
    }

    pub fn commit(self) -> io::Result<()> {
        self.file.commit()
    }

    /// Keeps what was written under `path` (for a run that failed).
    pub fn commit_as(self, path: &Path) -> io::Result<()> {
        self.file.commit_as(path)
    }
}
