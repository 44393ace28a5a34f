//! Output files: CSV tables and JSON records, each written atomically.

pub mod atomic;
pub mod compare;
pub mod table;
pub mod trace;

use std::io::Write;
use std::path::Path;

use crate::sim::sweep::SweepResult;

pub use atomic::{write_file, AtomicFile};

/// Column header of a sweep file.
pub const SWEEP_HEADER: &str = "t_ms,angle_deg,velocity_deg_per_s,acceleration_deg_per_s2";

/// Writes a sweep's samples as CSV. Numbers use Rust's shortest round-trip
/// form, so a file read back gives the same f64 values.
pub fn write_sweep_csv(path: &Path, result: &SweepResult) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    writeln!(f, "{SWEEP_HEADER}")?;
    for s in &result.samples {
        writeln!(f, "{},{},{},{}", s.t_ms, s.angle_deg, s.velocity_deg_per_s, s.acceleration_deg_per_s2)?;
    }
    f.commit()
}

/// Writes a serialisable value as pretty JSON.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let mut text = serde_json::to_vec_pretty(value).map_err(std::io::Error::other)?;
    text.push(b'\n');
    write_file(path, &text)
}
