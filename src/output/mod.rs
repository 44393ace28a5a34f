//! Output files: CSV tables and JSON records, each written atomically.

pub mod atomic;
pub mod compare;
pub mod figures;
pub mod footfall;
pub mod memory;
pub mod paper;
pub mod scan;
pub mod set;
pub mod table;
pub mod trace;
pub mod view;

use std::path::Path;

pub use atomic::{write_file, AtomicFile};

/// Writes a serialisable value as pretty JSON.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let mut text = serde_json::to_vec_pretty(value).map_err(std::io::Error::other)?;
    text.push(b'\n');
    write_file(path, &text)
}
