//! Where a set may be written: the kinds of stickleg folder, which one a
//! folder holds, and whether an output would replace a command's input or a
//! file of a set.

use super::{read_manifest, record_of, Path};

/// The kinds of folder stickleg writes, by the record that marks them, and
/// how a message names each: a folder of one kind is never replaced by a
/// set of another unless the user says so. batch.json marks a batch
/// folder (written by `batch`, not through [`super::Staging`]).
pub const KINDS: [(&str, &str); 7] = [
    ("run.json", "a run (stickleg run)"),
    ("sweeps.json", "sweeps (stickleg sweep)"),
    ("phases.json", "a phase study (stickleg phases)"),
    (
        "convergence.json",
        "a convergence study (stickleg convergence)",
    ),
    ("replicate.json", "a replication (stickleg replicate)"),
    ("export.json", "a NEURON export (stickleg export neuron)"),
    ("batch.json", "a batch (stickleg batch)"),
];

/// How a message names the kind of set marked by `record`.
pub fn kind_name(record: &str) -> &str {
    KINDS
        .iter()
        .find(|(r, _)| *r == record)
        .map_or(record, |(_, name)| name)
}

/// The record of another kind than `record` that `dir` holds, if any.
pub(super) fn other_kind(dir: &Path, record: &str) -> Option<&'static str> {
    KINDS
        .iter()
        .map(|(r, _)| *r)
        .find(|r| *r != record && dir.join(r).exists())
}

/// Whether the file `input` is `target`'s own: the folder's record or a
/// file its record lists (replacing the set would replace the input).
pub(super) fn is_own_file(target: &Path, input: &Path) -> bool {
    let (Ok(dir), Ok(file)) = (target.canonicalize(), input.canonicalize()) else {
        return false;
    };
    let Ok(rel) = file.strip_prefix(&dir) else {
        return false;
    };
    let rel = rel.to_string_lossy();
    KINDS.iter().any(|(r, _)| *r == rel)
        || record_of(&dir)
            .and_then(|r| read_manifest(&dir, r).ok())
            .is_some_and(|files| files.contains_key(rel.as_ref()))
}

/// Why a single output file may not be written where it was asked.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TargetError {
    #[error("is {input}, an input of this command ({flag}); write the output elsewhere")]
    Input { flag: String, input: String },
    #[error("is part of the stickleg set that {record} records; writing it would change that set's data, so write the output elsewhere")]
    InASet { record: String },
}

/// Checks that writing the file `path` replaces none of `inputs` (`(flag or
/// argument as the face names it, path)`) and no file of a stickleg set
/// (a run's trace.csv, its run.json). For a command before its work.
pub fn check_file_target(path: &Path, inputs: &[(&str, &Path)]) -> Result<(), TargetError> {
    if let Some((flag, input)) = inputs
        .iter()
        .find(|(_, input)| crate::files::same_file(path, input))
    {
        return Err(TargetError::Input {
            flag: flag.to_string(),
            input: input.display().to_string(),
        });
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if path.exists() && is_own_file(dir, path) {
        let record = record_of(dir).unwrap_or("its record");
        return Err(TargetError::InASet {
            record: dir.join(record).display().to_string(),
        });
    }
    Ok(())
}

/// What a [`super::Staging`] may replace: the kind of set it writes (its record),
/// whether a folder of another kind may go, and the command's input files
/// (none of them may be part of what is replaced).
#[derive(Debug, Clone, Copy)]
pub struct Place<'a> {
    pub record: &'static str,
    pub replace_other_kind: bool,
    /// `(flag or argument as the face names it, path)`.
    pub inputs: &'a [(&'a str, &'a Path)],
}

impl<'a> Place<'a> {
    /// A set marked by `record`, replacing only a folder of its own kind.
    pub fn of(record: &'static str) -> Self {
        Place {
            record,
            replace_other_kind: false,
            inputs: &[],
        }
    }
}
