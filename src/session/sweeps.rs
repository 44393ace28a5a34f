//! The mechanical sweeps' records: sweep_*.csv, one file per sweep.

use std::io::Write;
use std::path::Path;

use crate::output::AtomicFile;
use crate::sim::sweep::SweepResult;

/// Column header of a sweep file.
pub const SWEEP_HEADER: &str = "t_ms,angle_deg,velocity_deg_per_s,acceleration_deg_per_s2";

/// Writes a sweep's samples as CSV. Numbers use Rust's shortest round-trip
/// form, so a file read back gives the same f64 values.
pub fn write_sweep_csv(path: &Path, result: &SweepResult) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(sweep_csv(result).as_bytes())?;
    f.commit()
}

/// A sweep's samples as CSV text, header included.
pub fn sweep_csv(result: &SweepResult) -> String {
    let mut text = format!("# format stickleg-sweep/1\n{SWEEP_HEADER}\n");
    for s in &result.samples {
        text.push_str(&format!(
            "{},{},{},{}\n",
            s.t_ms, s.angle_deg, s.velocity_deg_per_s, s.acceleration_deg_per_s2
        ));
    }
    text
}
