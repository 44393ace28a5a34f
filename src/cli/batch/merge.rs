//! `stickleg batch merge`: shard folders of one batch joined into one.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::results::{batch_sha, io, load_record, prepare, rows, write_rows};
use crate::cli::{print_stdout, CliError};
use crate::output;

/// Joins shard folders into `out`: one batch (spec, base files and solver
/// setup), every run of the design exactly once (exit 1 naming what is
/// missing or twice there); kept run folders (--keep-runs) come along.
/// The folders `batch merge` reads: those given, or with `--shards N` the
/// N shard folders of the one folder given, N checked before any is named.
pub(in crate::cli::batch) fn shard_dirs(
    dirs: &[PathBuf],
    shards: Option<usize>,
) -> Result<Vec<PathBuf>, CliError> {
    let Some(n) = shards else {
        return Ok(dirs.to_vec());
    };
    crate::sim::limits::check_shards(n, crate::sim::limits::MAX_RUNS)
        .map_err(|e| CliError::input(format!("--shards: {e}")))?;
    let [dir] = dirs else {
        return Err(CliError::input(format!(
            "--shards: takes the one folder that holds shard-1 … shard-{n}, got {} folders",
            dirs.len()
        )));
    };
    Ok((1..=n).map(|k| dir.join(format!("shard-{k}"))).collect())
}

pub(in crate::cli::batch) fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), CliError> {
    let (loaded, solver) = load_record(&dirs[0])?;
    let sha = batch_sha(&loaded, &solver);
    let design = loaded.runs(usize::MAX)?;
    let mut all = Vec::new();
    for d in dirs {
        let (l, sv) = load_record(d)?;
        if batch_sha(&l, &sv) != sha {
            let why = if batch_sha(&l, &solver) == sha {
                "the same batch with other solver settings"
            } else {
                "another batch"
            };
            return Err(CliError::input(format!(
                "{}: holds {why} than {}",
                d.display(),
                dirs[0].display()
            )));
        }
        all.extend(rows(d, &design)?.into_iter().map(|r| (d.clone(), r)));
    }
    let mut seen = BTreeSet::new();
    let mut problems = Vec::new();
    for (_, r) in &all {
        let id = r.id.clone();
        if !seen.insert(id.clone()) {
            problems.push(format!("run {id} is in more than one folder"));
        }
    }
    let missing: Vec<&str> = design
        .iter()
        .filter(|x| !seen.contains(&x.id))
        .map(|x| x.id.as_str())
        .collect();
    if !missing.is_empty() {
        problems.push(format!(
            "{} of {} runs missing: {}",
            missing.len(),
            design.len(),
            missing.join(", ")
        ));
    }
    if !problems.is_empty() {
        return Err(CliError::Mismatch(format!(
            "cannot merge: {}",
            problems.join("; ")
        )));
    }
    let (runs, _lock) = prepare(out, &loaded, &solver, None)?;
    let mut kept = 0;
    for (d, r) in &all {
        let id = r.id.as_str();
        let p = runs.join(format!("{id}.json"));
        output::write_json(&p, r).map_err(io(&p))?;
        let folder = d.join("runs").join(id);
        if folder.is_dir() {
            copy_folder(&folder, &runs.join(id))?;
            kept += 1;
        }
    }
    let paths: Vec<String> = loaded.spec.vary.iter().map(|v| v.path.clone()).collect();
    let mut rows = rows(out, &design)?;
    write_rows(out, &paths, &mut rows)?;
    print_stdout(&format!(
        "merged {} runs from {} folders into {} (every run of the design once{})\n",
        all.len(),
        dirs.len(),
        out.display(),
        if kept > 0 {
            format!("; {kept} kept run folders copied")
        } else {
            String::new()
        }
    ))
}

/// Copies a kept run's folder (its files, each atomically; the copy is
/// checked against the run's record).
fn copy_folder(from: &Path, to: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(to).map_err(io(to))?;
    for entry in std::fs::read_dir(from).map_err(io(from))? {
        let e = entry.map_err(io(from))?;
        if e.file_type().map_err(io(from))?.is_file() {
            let bytes = std::fs::read(e.path()).map_err(io(&e.path()))?;
            let target = to.join(e.file_name());
            output::write_file(&target, &bytes).map_err(io(&target))?;
        }
    }
    output::set::verify(to, "run.json")
        .map(|_| ())
        .map_err(|e| CliError::Run(anyhow::anyhow!("{}: {e}", to.display())))
}
