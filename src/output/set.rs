//! Result folders that appear whole or not at all.
//!
//! A command that writes a folder (run, sweep, phases, convergence,
//! replicate) writes into a fresh hidden sibling, the *staging* folder
//! `.<name>.staging-<pid>-<n>`, and swaps it in when everything is written:
//! with `renameat2(RENAME_EXCHANGE)` when the folder exists (one atomic
//! step: a reader sees the old set or the new one, never a mix), with a
//! plain rename when it does not. The old set, now under the staging name,
//! is then deleted.
//!
//! The folder's *record* (run.json, sweeps.json, phases.json,
//! convergence.json, replicate.json, export.json) is written last and lists every other
//! file of the set under `"files"` with its byte length and sha256, so a
//! reader can check that what it finds is one run's output ([`verify`]).
//!
//! Files and folders in the old folder that belong to no stickleg set
//! (neither listed in its record nor one of its own temporary or partial
//! names, matched exactly) are hard-linked into the staging folder before
//! the swap, so they survive it: hidden ones such as `.git/`, `.venv/` or
//! `.gitignore` too. A failed command moves its partial files
//! ([`PARTIAL_FILES`]) into the folder beside the intact earlier set. Staging folders and temporary files of processes that
//! no longer run are removed by the next command writing to the same place,
//! which says so on stderr.

use std::collections::BTreeMap;
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

mod stale;
pub use stale::{own_temporary, remove_stale, remove_stale_temporaries_of};

mod swap;
use swap::{absolute, carry_foreign, exchange, sync_dir};

mod check;
pub use check::{verify, verify_file};

mod place;
pub use place::{check_file_target, kind_name, Place, TargetError, KINDS};
use place::{is_own_file, other_kind};

/// One file of a set, as the record lists it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileEntry {
    pub bytes: u64,
    pub sha256: String,
}

/// The files of a folder by relative path (`/`-separated), without hidden
/// files, partial files and the record itself.
pub type Manifest = BTreeMap<String, FileEntry>;

/// A folder's set does not hold together.
#[derive(Debug, thiserror::Error)]
pub enum SetError {
    #[error("{path}: cannot read: {source}")]
    Io { path: String, source: io::Error },
    #[error("{record}: not a stickleg record with a \"files\" list ({why})")]
    NoManifest { record: String, why: String },
    #[error("{file} is listed in {record} but missing: the folder does not hold the set {record} describes")]
    Missing { file: String, record: String },
    #[error("{file} does not match {record} ({what}): the folder mixes the output of two runs, or the file was changed after the run")]
    Mismatch {
        file: String,
        record: String,
        what: String,
    },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> SetError + '_ {
    move |source| SetError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The sha256 and length of a file, read in blocks.
pub fn file_entry(path: &Path) -> io::Result<FileEntry> {
    use sha2::{Digest, Sha256};
    let mut f = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut bytes = 0u64;
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        bytes += n as u64;
        hasher.update(&buf[..n]);
    }
    let sha256 = hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    Ok(FileEntry { bytes, sha256 })
}

/// The partial files a failed run leaves beside the intact set
/// (`session::folder`); the next complete set replaces them.
pub const PARTIAL_FILES: [&str; 3] = [
    "trace.partial.csv",
    "spikes.partial.csv",
    "run.partial.json",
];

/// Whether a name is one a set never lists: stickleg's own temporary names
/// (by their exact pattern, [`own_temporary`]) or partial data of a failed
/// run. Any other name, hidden or not, is a file like any other.
fn unlisted(name: &str) -> bool {
    own_temporary(name).is_some() || PARTIAL_FILES.contains(&name)
}

/// Every file under `dir` but hidden ones, partial ones and `record`
/// itself (at the top level), with its sha256.
pub fn manifest(dir: &Path, record: &str) -> io::Result<Manifest> {
    let mut out = Manifest::new();
    fn walk(dir: &Path, prefix: &str, record: &str, out: &mut Manifest) -> io::Result<()> {
        let mut entries: Vec<_> = std::fs::read_dir(dir)?.collect::<Result<_, _>>()?;
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let name = e.file_name().to_string_lossy().into_owned();
            if unlisted(&name) || (prefix.is_empty() && name == record) {
                continue;
            }
            let rel = format!("{prefix}{name}");
            let kind = e.file_type()?;
            if kind.is_dir() {
                walk(&e.path(), &format!("{rel}/"), record, out)?;
            } else if kind.is_file() {
                out.insert(rel, file_entry(&e.path())?);
            }
        }
        Ok(())
    }
    walk(dir, "", record, &mut out)?;
    Ok(out)
}

/// The format tag of a record: `stickleg-run/2` for run.json, and so on.
/// run.json and replicate.json are at version 2: their targets carry an
/// id, the paper's place, a numeric value with its unit and the printed
/// value as `shown` (version 1 had `target` and a printed `value`).
/// run.json is at version 3: its `solver` block lists every instance kind
/// with its full options and KiSAO terms (version 2 had one set of
/// tolerances and one KiSAO block, which a partitioned network overrode).
pub fn record_format(name: &str) -> String {
    let stem = name.trim_end_matches(".json");
    let version = match stem {
        "run" => 3,
        "replicate" => 2,
        _ => 1,
    };
    format!("stickleg-{stem}/{version}")
}

/// Writes a folder's record as its last file: `value` (a JSON object)
/// with `"format"` set to its [`record_format`] and `"files"` to the
/// manifest of everything else in `dir`.
pub fn write_record(dir: &Path, name: &str, mut value: serde_json::Value) -> io::Result<()> {
    let files = manifest(dir, name)?;
    let obj = value
        .as_object_mut()
        .ok_or_else(|| io::Error::other("a record must be a JSON object"))?;
    obj.insert("format".into(), record_format(name).into());
    obj.insert(
        "files".into(),
        serde_json::to_value(&files).map_err(io::Error::other)?,
    );
    super::write_json(&dir.join(name), &value)
}

/// The record names of the sets stickleg swaps in whole (every kind of
/// [`KINDS`] but the batch folder), in the order [`record_of`] looks for
/// them.
pub fn records() -> impl Iterator<Item = &'static str> {
    KINDS
        .into_iter()
        .map(|(record, _)| record)
        .filter(|r| *r != "batch.json")
}

/// The `"files"` list of the record `dir/record`, checked: the record
/// states the format stickleg writes under that name, lists at least one
/// file, and names each by a plain
/// relative path inside the folder (no `..`, no absolute path).
pub fn read_manifest(dir: &Path, record: &str) -> Result<Manifest, SetError> {
    let path = dir.join(record);
    let label = path.display().to_string();
    let bad = |why: String| SetError::NoManifest {
        record: label.clone(),
        why,
    };
    let text = crate::files::read_text_bounded(&path, crate::model::MAX_INPUT_BYTES * 4)
        .map_err(io_err(&path))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let format = value.get("format").and_then(serde_json::Value::as_str);
    let expected = record_format(record);
    if format != Some(expected.as_str()) {
        return Err(bad(format!(
            "its \"format\" is {}, not {expected}",
            format.map_or("missing".to_string(), |f| format!("\"{f}\""))
        )));
    }
    let files = value.get("files").ok_or_else(|| {
        bad("no \"files\" field; written by a stickleg before sets were checked?".into())
    })?;
    let files: Manifest =
        serde_json::from_value(files.clone()).map_err(|e| bad(format!("\"files\": {e}")))?;
    if files.is_empty() {
        return Err(bad("\"files\" lists no file".into()));
    }
    if let Some(rel) = files.keys().find(|rel| {
        let p = Path::new(rel.as_str());
        rel.is_empty()
            || !p
                .components()
                .all(|c| matches!(c, std::path::Component::Normal(_)))
    }) {
        return Err(bad(format!(
            "\"files\" lists \"{rel}\", which is not a plain path inside the folder"
        )));
    }
    Ok(files)
}

/// The record of the folder `dir`, if it has one of [`records`].
pub fn record_of(dir: &Path) -> Option<&'static str> {
    records().find(|r| dir.join(r).is_file())
}

/// A folder being written: files go to [`Staging::dir`]; [`Staging::commit`]
/// swaps it in; dropping it uncommitted removes it.
pub struct Staging {
    target: PathBuf,
    dir: PathBuf,
    done: bool,
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Why a staging folder could not be begun (the caller names the flag).
#[derive(Debug, thiserror::Error)]
pub enum BeginError {
    #[error("cannot create the output folder: {0}")]
    Create(io::Error),
    #[error("is not a folder")]
    NotAFolder,
    #[error("is the current folder or holds it; name a folder inside it instead")]
    HoldsCwd,
    #[error("has no folder name")]
    NoName,
    #[error("cannot create a staging folder beside it: {0}")]
    Staging(io::Error),
    #[error(
        "holds {}, not {}: name another folder, or allow replacing a set of another kind",
        kind_name(found),
        kind_name(kind)
    )]
    OtherKind {
        found: &'static str,
        kind: &'static str,
    },
    #[error(
        "would replace {input}, an input of this command ({flag}); write the output elsewhere"
    )]
    OwnInput { flag: String, input: String },
}

impl Staging {
    /// Prepares to write the folder `target` (created with its parents when
    /// missing; its earlier content is untouched until commit), refusing a
    /// folder of another kind and one whose set holds an input (`place`).
    pub fn begin(target: &Path, place: Place<'_>) -> Result<Staging, BeginError> {
        let target = absolute(target)?;
        if target.exists() && !target.is_dir() {
            return Err(BeginError::NotAFolder);
        }
        for (flag, input) in place.inputs {
            if is_own_file(&target, input) {
                return Err(BeginError::OwnInput {
                    flag: flag.to_string(),
                    input: input.display().to_string(),
                });
            }
        }
        if !place.replace_other_kind {
            if let Some(found) = other_kind(&target, place.record) {
                return Err(BeginError::OtherKind {
                    found,
                    kind: place.record,
                });
            }
        }
        if let Ok(cwd) = std::env::current_dir().and_then(|c| c.canonicalize()) {
            if target.exists() && cwd.starts_with(target.canonicalize().unwrap_or_default()) {
                return Err(BeginError::HoldsCwd);
            }
        }
        remove_stale(&target);
        let base = target.file_name().ok_or(BeginError::NoName)?;
        let parent = target.parent().ok_or(BeginError::NoName)?;
        let dir = parent.join(format!(
            ".{}.staging-{}-{}",
            base.to_string_lossy(),
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::SeqCst)
        ));
        std::fs::create_dir(&dir).map_err(BeginError::Staging)?;
        Ok(Staging {
            target,
            dir,
            done: false,
        })
    }

    /// Where the files are written.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The folder the set will appear as.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Swaps the written folder in. Files of the old folder that are no
    /// part of a stickleg set are kept (hard-linked across first).
    pub fn commit(self) -> io::Result<()> {
        self.commit_dropping(&|_| false)
    }

    /// [`Staging::commit`], but the old folder's top-level entries `drop`
    /// names are not kept (what was made from the replaced files, such as
    /// NEURON's compiled mechanisms).
    pub fn commit_dropping(mut self, drop: &dyn Fn(&Path) -> bool) -> io::Result<()> {
        sync_dir(&self.dir)?;
        if self.target.is_dir() {
            carry_foreign(&self.target, &self.dir, drop)?;
        }
        match std::fs::rename(&self.dir, &self.target) {
            Ok(()) => {}
            // The folder exists and is not empty: exchange the two.
            Err(_) if self.target.is_dir() => exchange(&self.dir, &self.target)?,
            Err(e) => return Err(e),
        }
        self.done = true;
        if let Some(parent) = self.target.parent() {
            let _ = sync_dir(parent);
        }
        // `self.dir` now holds the old set (or nothing).
        let _ = std::fs::remove_dir_all(&self.dir);
        Ok(())
    }

    /// Moves the partial files written so far (names containing
    /// `.partial.`, at any depth) into the target folder, beside whatever
    /// set it holds, and removes the rest of the staging folder. Returns
    /// the paths they now have.
    pub fn keep_partial(mut self) -> Vec<PathBuf> {
        let mut kept = Vec::new();
        fn walk(from: &Path, to: &Path, kept: &mut Vec<PathBuf>) {
            let Ok(entries) = std::fs::read_dir(from) else {
                return;
            };
            for e in entries.flatten() {
                let name = e.file_name();
                let (src, dst) = (e.path(), to.join(&name));
                if e.file_type().is_ok_and(|t| t.is_dir()) {
                    walk(&src, &dst, kept);
                } else if name.to_string_lossy().contains(".partial.")
                    && std::fs::create_dir_all(to).is_ok()
                    && std::fs::rename(&src, &dst).is_ok()
                {
                    kept.push(dst);
                }
            }
        }
        walk(&self.dir, &self.target, &mut kept);
        self.done = true;
        let _ = std::fs::remove_dir_all(&self.dir);
        kept
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

#[cfg(test)]
mod tests;
