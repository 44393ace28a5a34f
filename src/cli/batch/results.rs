//! A batch folder: its record (batch.json), its runs (runs/ID.json) and
//! the tables made from them (results.jsonl, results.csv); and the merge
//! of shard folders.

use std::path::{Path, PathBuf};

use crate::output::figures::Chart as _;

use serde_json::{json, Value};

use super::table::csv;
use super::Loaded;
use crate::cli::{print_stdout, CliError};
use crate::output;
use crate::sim::setups::SolverRecord;
use crate::sim::studies::batch::{BatchRow, BatchRun, BatchSpec};

const RECORD: &str = "batch.json";
const RECORD_FORMAT: &str = "stickleg-batch-record/1";

pub(super) fn io(path: &Path) -> impl Fn(std::io::Error) -> CliError + '_ {
    move |e| CliError::Run(anyhow::anyhow!("{}: {e}", path.display()))
}

/// The identity of a batch: its spec, base files and solver setup,
/// canonically. Runs of one identity can share a folder and merge.
pub(super) fn batch_sha(loaded: &Loaded, solver: &SolverRecord) -> String {
    let spec = serde_json::to_string(&loaded.spec).expect("serialisable");
    let solver = serde_json::to_string(solver).expect("serialisable");
    crate::hash::sha256_hex(&format!(
        "{spec}\n{}\n{}\n{solver}",
        loaded.scenario, loaded.model
    ))
}

/// The folder's lock file, held while a batch writes there.
const LOCK: &str = ".batch.lock";

/// Takes `out`'s lock for as long as the returned file lives: a second
/// batch into the same folder (started at the same moment, or while one
/// runs) is refused instead of mixing its runs in.
fn lock(out: &Path) -> Result<std::fs::File, CliError> {
    let path = out.join(LOCK);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| CliError::input(format!("--out {}: cannot lock it: {e}", out.display())))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(CliError::input(format!(
            "--out {}: another stickleg batch is writing there; wait for it or use another folder",
            out.display()
        ))),
        Err(std::fs::TryLockError::Error(e)) => Err(CliError::input(format!(
            "--out {}: cannot lock it: {e}",
            out.display()
        ))),
    }
}

/// Creates `out` and its record, or checks that the record there is this
/// batch's (same spec, base files and solver setup, same shard); takes the
/// folder's lock and clears what a killed batch left half-written.
/// Returns runs/ and the lock.
pub(super) fn prepare(
    out: &Path,
    loaded: &Loaded,
    solver: &SolverRecord,
    shard: Option<(usize, usize)>,
) -> Result<(PathBuf, std::fs::File), CliError> {
    // A batch writes into its folder (resumable), never over a set of
    // another kind: that folder is refused, naming both.
    if let Some((found, _)) = output::set::KINDS
        .iter()
        .find(|(r, _)| *r != RECORD && out.join(r).is_file())
    {
        return Err(CliError::input(format!(
            "--out {}: holds {}, not {}: name another folder",
            out.display(),
            output::set::kind_name(found),
            output::set::kind_name(RECORD)
        )));
    }
    let runs = out.join("runs");
    std::fs::create_dir_all(&runs)
        .map_err(|e| CliError::input(format!("--out {}: cannot create it: {e}", out.display())))?;
    let held = lock(out)?;
    for d in [out, runs.as_path()] {
        output::set::remove_stale(d);
    }
    let sha = batch_sha(loaded, solver);
    let shard_text = shard.map(|(k, n)| format!("{k}/{n}"));
    let record = out.join(RECORD);
    if record.is_file() {
        let old = read_record(out)?;
        if old["batch_sha256"] != sha.as_str() {
            let same_files = load_record(out)
                .is_ok_and(|(l, _)| batch_sha(&l, solver) == batch_sha(loaded, solver));
            return Err(CliError::input(if same_files {
                format!(
                    "--out {}: holds this batch run with other solver settings (its batch.json: \"solver\"); use those flags or another folder",
                    out.display()
                )
            } else {
                format!(
                    "--out {}: holds the results of another batch (other spec or base files); use another folder",
                    out.display()
                )
            }));
        }
        if old["shard"] != json!(shard_text) {
            return Err(CliError::input(format!(
                "--out {}: holds shard {} of this batch, not {}",
                out.display(),
                old["shard"],
                json!(shard_text)
            )));
        }
        return Ok((runs, held));
    }
    let value = json!({
        "format": RECORD_FORMAT,
        "stickleg_version": env!("CARGO_PKG_VERSION"),
        "batch_sha256": sha,
        "shard": shard_text,
        "spec": loaded.spec,
        "scenario_path": loaded.scenario_path.display().to_string(),
        "scenario": loaded.scenario,
        "model_path": loaded.model_path.display().to_string(),
        "model": loaded.model,
        "model_first_format": loaded.first_format,
        "solver": solver,
    });
    output::write_json(&record, &value).map_err(io(&record))?;
    Ok((runs, held))
}

/// A folder's batch.json, as JSON.
fn read_record(dir: &Path) -> Result<Value, CliError> {
    let path = dir.join(RECORD);
    let text = crate::files::read_text_bounded(&path, 4 * crate::model::MAX_INPUT_BYTES)
        .map_err(|e| CliError::input(format!("{}: not a batch folder ({e})", dir.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| CliError::input(format!("{}: not JSON: {e}", path.display())))
}

/// The batch a folder's record describes, and the solver setup it ran.
pub(super) fn load_record(dir: &Path) -> Result<(Loaded, SolverRecord), CliError> {
    let path = dir.join(RECORD);
    let v = read_record(dir)?;
    let spec: BatchSpec = serde_json::from_value(v["spec"].clone())
        .map_err(|e| CliError::input(format!("{}: `spec`: {e}", path.display())))?;
    let solver: SolverRecord = serde_json::from_value(v["solver"].clone()).map_err(|e| {
        CliError::input(format!(
            "{}: `solver`: {e} (a batch folder of an older stickleg: run it again)",
            path.display()
        ))
    })?;
    // The model as the current format holds it; a folder of an older
    // stickleg holds it as the file was.
    let model_path = PathBuf::from(v["model_path"].as_str().unwrap_or(""));
    let is_body = crate::model::body::is_body_value(&v["model"]);
    let bad = |e: crate::model::ModelError| CliError::input(format!("{}: {e}", path.display()));
    let (model, first_format, body) = if is_body {
        // A body's legs are read again from their files beside its path.
        let dir = model_path.parent().unwrap_or(Path::new("."));
        let body = crate::model::parse_body(&v["model"].to_string(), "batch.json: `model`", dir)
            .map_err(bad)?;
        (v["model"].clone(), false, Some(body))
    } else {
        let (model, was_first) =
            crate::model::file_value(&v["model"].to_string(), "batch.json: `model`")
                .map_err(bad)?;
        let first_format = v["model_first_format"].as_bool().unwrap_or(was_first);
        (model, first_format, None)
    };
    let loaded = Loaded {
        spec,
        scenario: v["scenario"].clone(),
        scenario_path: PathBuf::from(v["scenario_path"].as_str().unwrap_or("")),
        model,
        first_format,
        model_path,
        body,
    };
    Ok((loaded, solver))
}

/// The finished runs of a folder that belong to `design`, in design
/// order. A file of runs/ that is not a run of the design (a stray copy, a
/// note) is passed over with a warning, never made a row.
pub(super) fn rows(dir: &Path, design: &[BatchRun]) -> Result<Vec<BatchRow>, CliError> {
    let runs = dir.join("runs");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&runs).map_err(io(&runs))? {
        let path = entry.map_err(io(&runs))?.path();
        let Some(id) = path
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_suffix(".json"))
        else {
            continue;
        };
        if id.starts_with('.') {
            continue;
        }
        let Some(run) = design.iter().find(|r| r.id == id) else {
            eprintln!(
                "warning: {}: not a run of this batch's design; left out of the tables",
                path.display()
            );
            continue;
        };
        let text = crate::files::read_text_bounded(&path, crate::model::MAX_INPUT_BYTES)
            .map_err(io(&path))?;
        let row = serde_json::from_str::<BatchRow>(&text)
            .map_err(|e| CliError::Run(anyhow::anyhow!("{}: {e}", path.display())))?;
        if row.id != run.id || row.index != run.index {
            eprintln!(
                "warning: {}: its id or index is not its name's run; left out of the tables",
                path.display()
            );
            continue;
        }
        out.push(row);
    }
    out.sort_by_key(|r| r.index);
    Ok(out)
}

/// Writes results.jsonl and results.csv (each atomically) from `rows`,
/// which it puts in design order; `paths` are the varied parameters. The
/// tables hold what a rerun reproduces: each run's wall time stays in its
/// runs/ID.json, so shards merged equal the unsharded batch byte for byte.
pub(super) fn write_rows(
    dir: &Path,
    paths: &[String],
    rows: &mut [BatchRow],
) -> Result<(), CliError> {
    rows.sort_by_key(|r| r.index);
    let mut jsonl = String::new();
    for r in rows.iter() {
        let r = BatchRow {
            wall_time_s: None,
            ..r.clone()
        };
        jsonl.push_str(&serde_json::to_string(&r).expect("serialisable"));
        jsonl.push('\n');
    }
    for (name, text) in [("results.jsonl", jsonl), ("results.csv", csv(paths, rows))] {
        let p = dir.join(name);
        output::write_file(&p, text.as_bytes()).map_err(io(&p))?;
    }
    Ok(())
}

/// The (x[, y], z) columns of a folder's results.csv, for the runs that
/// finished; an empty cell is NaN.
fn columns(dir: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>, CliError> {
    let path = dir.join("results.csv");
    let text = crate::files::read_text_bounded(&path, 1 << 30)
        .map_err(|e| CliError::input(format!("{}: cannot read: {e}", path.display())))?;
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let mut idx = Vec::new();
    for n in names {
        let i = header.iter().position(|h| h == n).ok_or_else(|| {
            CliError::input(format!(
                "{n}: not a column of {} (see its header)",
                path.display()
            ))
        })?;
        idx.push(i);
    }
    let status = header.iter().position(|h| *h == "status");
    let mut out = vec![Vec::new(); names.len()];
    for l in lines {
        let cells: Vec<&str> = l.split(',').collect();
        if status.is_some_and(|s| cells.get(s) != Some(&"ok")) {
            continue;
        }
        for (k, &i) in idx.iter().enumerate() {
            out[k].push(
                cells
                    .get(i)
                    .and_then(|c| c.parse().ok())
                    .unwrap_or(f64::NAN),
            );
        }
    }
    Ok(out)
}

/// `batch plot`: a line over x, or a heat map over x and y. Bad input
/// (a column that is not there, or one with no finite value) exits 2.
pub(super) fn plot(dir: &Path, x: &str, y: Option<&str>, z: &str) -> Result<(), CliError> {
    let stem = |s: &str| s.replace(['.', '[', ']', '/'], "_");
    let names: Vec<&str> = [Some(x), y, Some(z)].into_iter().flatten().collect();
    let c = columns(dir, &names)?;
    // Only points with every coordinate finite are drawn (a heat map
    // shows a missing z as a blank cell, but needs its place).
    let n = c[0].len();
    let finite = |i: usize, k: usize| c[k][i].is_finite();
    let drawable = (0..n)
        .filter(|&i| (0..c.len()).all(|k| finite(i, k)))
        .count();
    if drawable == 0 {
        let flags: Vec<String> = ["--x", "--y", "--z"]
            .iter()
            .zip([Some(x), y, Some(z)])
            .filter_map(|(f, v)| v.map(|v| format!("{f} {v}")))
            .collect();
        return Err(CliError::input(format!(
            "{}: {} has no run with a finite value in every column ({} finished runs; failed runs and metrics not measured are empty)",
            dir.join("results.csv").display(),
            flags.join(", "),
            n
        )));
    }
    let (name, written) = match y {
        None => {
            let points: Vec<(f64, f64)> = (0..n)
                .filter(|&i| finite(i, 0) && finite(i, 1))
                .map(|i| (c[0][i], c[1][i]))
                .collect();
            let name = format!("plot_{}_by_{}", stem(z), stem(x));
            let fig = output::scan::line(&name, &format!("{z} over {x}"), (x, &points), z);
            (name, fig.render(dir))
        }
        Some(y) => {
            let name = format!("plot_{}_by_{}_and_{}", stem(z), stem(x), stem(y));
            let map = output::scan::HeatMap {
                name: name.clone(),
                title: format!("{z} over {x} and {y}"),
                x_label: x.into(),
                y_label: y.into(),
                z_label: z.into(),
                cells: (0..n)
                    .filter(|&i| finite(i, 0) && finite(i, 1))
                    .map(|i| (c[0][i], c[1][i], c[2][i]))
                    .collect(),
            };
            (name, map.render(dir))
        }
    };
    let written = written.map_err(|e| CliError::input(format!("{}: {e}", dir.display())))?;
    let shown: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    print_stdout(&format!("{name}: wrote {}\n", shown.join(" and ")))
}
