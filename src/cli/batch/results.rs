//! A batch folder: its record (batch.json), its runs (runs/ID.json) and
//! the tables made from them (results.jsonl, results.csv); and the merge
//! of shard folders.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::output::figures::Chart as _;

use serde_json::{json, Value};

use super::Loaded;
use crate::cli::{print_stdout, CliError};
use crate::output;
use crate::sim::metrics::Metric;
use crate::sim::studies::batch::BatchSpec;

const RECORD: &str = "batch.json";
const RECORD_FORMAT: &str = "stickleg-batch-record/1";

fn io(path: &Path) -> impl Fn(std::io::Error) -> CliError + '_ {
    move |e| CliError::Run(anyhow::anyhow!("{}: {e}", path.display()))
}

/// The identity of a batch: its spec and base files, canonically.
fn batch_sha(loaded: &Loaded) -> String {
    let spec = serde_json::to_string(&loaded.spec).expect("serialisable");
    output::sha256_hex(&format!("{spec}\n{}\n{}", loaded.scenario, loaded.model))
}

/// Creates `out` and its record, or checks that the record there is this
/// batch's (same spec and base files, same shard); returns runs/.
pub(super) fn prepare(
    out: &Path,
    loaded: &Loaded,
    shard: Option<(usize, usize)>,
) -> Result<PathBuf, CliError> {
    let runs = out.join("runs");
    std::fs::create_dir_all(&runs)
        .map_err(|e| CliError::input(format!("--out {}: cannot create it: {e}", out.display())))?;
    let sha = batch_sha(loaded);
    let shard_text = shard.map(|(k, n)| format!("{k}/{n}"));
    let record = out.join(RECORD);
    if record.is_file() {
        let text = std::fs::read_to_string(&record).map_err(io(&record))?;
        let old: Value = serde_json::from_str(&text)
            .map_err(|e| CliError::input(format!("{}: not JSON: {e}", record.display())))?;
        if old["batch_sha256"] != sha.as_str() {
            return Err(CliError::input(format!(
                "--out {}: holds the results of another batch (other spec or base files); use another folder",
                out.display()
            )));
        }
        if old["shard"] != json!(shard_text) {
            return Err(CliError::input(format!(
                "--out {}: holds shard {} of this batch, not {}",
                out.display(),
                old["shard"],
                json!(shard_text)
            )));
        }
        return Ok(runs);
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
    });
    output::write_json(&record, &value).map_err(io(&record))?;
    Ok(runs)
}

/// The batch a folder's record describes.
fn load_record(dir: &Path) -> Result<Loaded, CliError> {
    let path = dir.join(RECORD);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::input(format!("{}: not a batch folder ({e})", dir.display())))?;
    let v: Value = serde_json::from_str(&text)
        .map_err(|e| CliError::input(format!("{}: not JSON: {e}", path.display())))?;
    let spec: BatchSpec = serde_json::from_value(v["spec"].clone())
        .map_err(|e| CliError::input(format!("{}: `spec`: {e}", path.display())))?;
    Ok(Loaded {
        spec,
        scenario: v["scenario"].clone(),
        scenario_path: PathBuf::from(v["scenario_path"].as_str().unwrap_or("")),
        model: v["model"].clone(),
        model_path: PathBuf::from(v["model_path"].as_str().unwrap_or("")),
    })
}

/// The finished runs of a folder, in design order.
fn rows(dir: &Path) -> Result<Vec<Value>, CliError> {
    let runs = dir.join("runs");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&runs).map_err(io(&runs))? {
        let path = entry.map_err(io(&runs))?.path();
        if path.extension().is_some_and(|e| e == "json") {
            let text = std::fs::read_to_string(&path).map_err(io(&path))?;
            let row = serde_json::from_str::<Value>(&text)
                .map_err(|e| CliError::Run(anyhow::anyhow!("{}: {e}", path.display())))?;
            out.push(row);
        }
    }
    out.sort_by_key(|r| r["index"].as_u64().unwrap_or(u64::MAX));
    Ok(out)
}

/// The target ids of the rows in order of first appearance, and the most
/// switches a row has.
fn columns_of(rows: &[Value]) -> (Vec<String>, usize) {
    let mut targets: Vec<String> = Vec::new();
    let mut switches = 0;
    for r in rows {
        for t in r["targets"].as_array().into_iter().flatten() {
            let id = t["id"].as_str().unwrap_or("").to_string();
            if !targets.contains(&id) {
                targets.push(id);
            }
        }
        switches = switches.max(r["switches"].as_array().map_or(0, Vec::len));
    }
    (targets, switches)
}

/// The CSV of the rows: index, id, each varied path, status, every
/// metric's mean, each switch's transition time and phase, and every
/// target's verdict.
fn csv(paths: &[String], rows: &[Value]) -> String {
    let (targets, switches) = columns_of(rows);
    let mut header: Vec<String> = vec!["index".into(), "id".into()];
    header.extend(paths.iter().cloned());
    header.push("status".into());
    header.extend(Metric::ALL.iter().map(|m| m.name().to_string()));
    for k in 1..=switches {
        header.push(format!("switch_{k}.transition_ms"));
        header.push(format!("switch_{k}.phase"));
    }
    header.extend(targets.iter().map(|t| format!("target:{t}")));
    let mut s = format!("# format stickleg-batch-results/1\n{}\n", header.join(","));
    let num = |v: &Value| v.as_f64().map_or(String::new(), |x| x.to_string());
    for r in rows {
        let mut cells = vec![num(&r["index"]), r["id"].as_str().unwrap_or("").to_string()];
        cells.extend(paths.iter().map(|p| num(&r["overrides"][p])));
        cells.push(r["status"].as_str().unwrap_or("").to_string());
        cells.extend(
            Metric::ALL
                .iter()
                .map(|m| num(&r["metrics"][m.name()]["mean"])),
        );
        for k in 0..switches {
            cells.push(num(&r["switches"][k]["transition_ms"]));
            cells.push(num(&r["switches"][k]["phase"]));
        }
        for t in &targets {
            let found = r["targets"]
                .as_array()
                .into_iter()
                .flatten()
                .find(|x| x["id"] == t.as_str());
            cells.push(
                found
                    .and_then(|x| x["verdict"].as_str())
                    .unwrap_or("")
                    .to_string(),
            );
        }
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

/// Rewrites results.jsonl and results.csv from runs/ (each atomically).
pub(super) fn write_tables(dir: &Path) -> Result<(), CliError> {
    let loaded = load_record(dir)?;
    let paths: Vec<String> = loaded.spec.vary.iter().map(|v| v.path.clone()).collect();
    let mut rows = rows(dir)?;
    write_rows(dir, &paths, &mut rows)
}

/// Writes results.jsonl and results.csv (each atomically) from `rows`,
/// which it puts in design order; `paths` are the varied parameters.
pub(super) fn write_rows(dir: &Path, paths: &[String], rows: &mut [Value]) -> Result<(), CliError> {
    rows.sort_by_key(|r| r["index"].as_u64().unwrap_or(u64::MAX));
    let mut jsonl = String::new();
    for r in rows.iter() {
        jsonl.push_str(&serde_json::to_string(r).expect("serialisable"));
        jsonl.push('\n');
    }
    for (name, text) in [("results.jsonl", jsonl), ("results.csv", csv(paths, rows))] {
        let p = dir.join(name);
        output::write_file(&p, text.as_bytes()).map_err(io(&p))?;
    }
    Ok(())
}

/// The finished runs of a folder, in design order.
pub(super) fn finished(dir: &Path) -> Result<Vec<Value>, CliError> {
    rows(dir)
}

/// Joins shard folders into `out`: one batch, every run of the design
/// exactly once (exit 1 naming what is missing or twice there).
pub(super) fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), CliError> {
    let loaded = load_record(&dirs[0])?;
    let sha = batch_sha(&loaded);
    let mut all = Vec::new();
    for d in dirs {
        if batch_sha(&load_record(d)?) != sha {
            return Err(CliError::input(format!(
                "{}: holds another batch than {}",
                d.display(),
                dirs[0].display()
            )));
        }
        all.extend(rows(d)?.into_iter().map(|r| (d.clone(), r)));
    }
    let design = loaded.runs()?;
    let mut seen = BTreeSet::new();
    let mut problems = Vec::new();
    for (d, r) in &all {
        let id = r["id"].as_str().unwrap_or("").to_string();
        if !design.iter().any(|x| x.id == id) {
            problems.push(format!("{}: run {id} is not in the design", d.display()));
        }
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
    let runs = prepare(out, &loaded, None)?;
    for (_, r) in &all {
        let p = runs.join(format!("{}.json", r["id"].as_str().unwrap_or("")));
        output::write_json(&p, r).map_err(io(&p))?;
    }
    write_tables(out)?;
    print_stdout(&format!(
        "merged {} runs from {} folders into {} (every run of the design once)\n",
        all.len(),
        dirs.len(),
        out.display()
    ))
}

/// The (x[, y], z) columns of a folder's results.csv, for the runs that
/// finished; an empty cell is NaN.
fn columns(dir: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>, CliError> {
    let path = dir.join("results.csv");
    let text = std::fs::read_to_string(&path)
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

/// `batch plot`: a line over x, or a heat map over x and y.
pub(super) fn plot(dir: &Path, x: &str, y: Option<&str>, z: &str) -> Result<(), CliError> {
    let stem = |s: &str| s.replace(['.', '[', ']', '/'], "_");
    let (name, written) = match y {
        None => {
            let c = columns(dir, &[x, z])?;
            let points: Vec<(f64, f64)> = c[0].iter().copied().zip(c[1].iter().copied()).collect();
            let name = format!("plot_{}_by_{}", stem(z), stem(x));
            let fig = output::scan::line(&name, &format!("{z} over {x}"), (x, &points), z);
            (name, fig.render(dir))
        }
        Some(y) => {
            let c = columns(dir, &[x, y, z])?;
            let name = format!("plot_{}_by_{}_and_{}", stem(z), stem(x), stem(y));
            let map = output::scan::HeatMap {
                name: name.clone(),
                title: format!("{z} over {x} and {y}"),
                x_label: x.into(),
                y_label: y.into(),
                z_label: z.into(),
                cells: (0..c[0].len())
                    .map(|i| (c[0][i], c[1][i], c[2][i]))
                    .collect(),
            };
            (name, map.render(dir))
        }
    };
    let written = written.map_err(|e| CliError::Run(anyhow::anyhow!("{e}")))?;
    let shown: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    print_stdout(&format!("{name}: wrote {}\n", shown.join(" and ")))
}
