//! Checking a folder's set against its record: every listed file there,
//! with its length and sha256.

use super::{file_entry, io, io_err, read_manifest, record_of, Manifest, Path, PathBuf, SetError};

/// Checks that every file `dir/record` lists is there with its length and
/// sha256; returns the manifest.
pub fn verify(dir: &Path, record: &str) -> Result<Manifest, SetError> {
    let files = read_manifest(dir, record)?;
    check_files(dir, &dir.join(record).display().to_string(), &files)?;
    Ok(files)
}

/// Every file of `files` under `dir`, against its length and sha256.
fn check_files(dir: &Path, label: &str, files: &Manifest) -> Result<(), SetError> {
    let label = label.to_string();
    for (rel, want) in files {
        let p = dir.join(rel);
        let file = p.display().to_string();
        // A listed file is one stickleg wrote: a regular file, never a
        // link, FIFO or device (which would be read forever).
        match std::fs::symlink_metadata(&p) {
            Ok(m) if !m.is_file() => {
                return Err(SetError::Mismatch {
                    file,
                    record: label,
                    what: format!(
                        "it is {}, not the regular file the record lists",
                        crate::files::kind_of(&m.file_type())
                    ),
                })
            }
            Ok(m) if m.len() != want.bytes => {
                return Err(SetError::Mismatch {
                    file,
                    record: label,
                    what: format!("{} bytes, the record says {}", m.len(), want.bytes),
                })
            }
            _ => {}
        }
        let got = match file_entry(&p) {
            Ok(g) => g,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                return Err(SetError::Missing {
                    file,
                    record: label,
                })
            }
            Err(e) => return Err(io_err(&p)(e)),
        };
        if got.bytes != want.bytes {
            return Err(SetError::Mismatch {
                file,
                record: label,
                what: format!("{} bytes, the record says {}", got.bytes, want.bytes),
            });
        }
        if got.sha256 != want.sha256 {
            return Err(SetError::Mismatch {
                file,
                record: label,
                what: "sha256 differs".into(),
            });
        }
    }
    Ok(())
}

/// For a file that a reader is about to use: if its folder has a record
/// listing it, checks the whole set (so that a trace is never compared
/// beside spikes of another run) and the file itself. `Ok(None)` when the
/// folder has no record (a file written by another program).
pub fn verify_file(path: &Path) -> Result<Option<PathBuf>, SetError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Some(record) = record_of(dir) else {
        return Ok(None);
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // A file the set does not list (a partial file, one a user put there)
    // is not the record's business.
    let files = read_manifest(dir, record)?;
    if !files.contains_key(&name) {
        return Ok(None);
    }
    let record_path = dir.join(record);
    check_files(dir, &record_path.display().to_string(), &files)?;
    Ok(Some(record_path))
}
