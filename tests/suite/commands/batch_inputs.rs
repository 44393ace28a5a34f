//! What `stickleg batch` refuses and how it treats its folder: paths that
//! name one number, runaway lengths and designs, strict files, two batches
//! at once, stray files, temporary files of a killed batch.

use std::path::Path;

use crate::common::{edited, names_containing, read_json};
use crate::common::{expect_input_error, scratch_dir, stickleg, succeed};
use serde_json::Value;

/// A batch spec in `dir` over forward.json (runs of `t_end_ms`), varying
/// `vary` (a JSON array) with `design`.
fn batch_spec(dir: &Path, t_end_ms: Option<f64>, vary: Value, design: Value) -> String {
    let mut spec = serde_json::json!({
        "format": "stickleg-batch/1",
        "scenario": crate::common::models().join("forward.json").display().to_string(),
        "vary": vary,
        "design": design,
    });
    if let Some(t) = t_end_ms {
        spec["t_end_ms"] = t.into();
    }
    let path = dir.join("spec.json");
    std::fs::write(&path, spec.to_string()).unwrap();
    path.display().to_string()
}

/// Two paths that name one number (a parameter and its `value`, a named
/// element and its index, a first-format alias and its target) are refused: the results showed values never
/// used.
#[test]
fn batch_refuses_two_paths_that_name_one_number() {
    let dir = scratch_dir("batch-same-number");
    for (a, b) in [
        ("drives.gapp3.g", "drives.gapp3.g.value"),
        ("drives.gapp3.g", "drives[2].g"),
        // A first-format path and the current one (docs/formats.md).
        ("mechanics.pr.b_v", "joints.pr.parameters.b_v"),
        ("coupling.a0_levator", "joints[1].muscles.levator.a0.value"),
    ] {
        let spec = batch_spec(
            &dir,
            Some(100.0),
            serde_json::json!([{"path": a, "values": [0.3]}, {"path": b, "values": [0.4]}]),
            serde_json::json!("list"),
        );
        let out = dir.join("out").display().to_string();
        expect_input_error(
            &["batch", &spec, "--out", &out],
            &["vary[1].path", "names the same number as vary[0].path"],
        );
        assert!(!dir.join("out").exists(), "nothing is written");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A varied t_end_ms was silently replaced by the spec's.
#[test]
fn batch_refuses_a_varied_t_end_beside_the_specs_own() {
    let dir = scratch_dir("batch-t-end");
    let spec = batch_spec(
        &dir,
        Some(100.0),
        serde_json::json!([{"path": "t_end_ms", "values": [50.0, 80.0]}]),
        serde_json::json!("list"),
    );
    let out = dir.join("out").display().to_string();
    expect_input_error(
        &["batch", &spec, "--out", &out],
        &["vary[0].path", "t_end_ms"],
    );
    // Without the spec's own length, the varied one is used.
    let spec = batch_spec(
        &dir,
        None,
        serde_json::json!([{"path": "t_end_ms", "values": [50.0, 80.0]}]),
        serde_json::json!("list"),
    );
    succeed(&["batch", &spec, "--out", &out]);
    let jsonl = std::fs::read_to_string(dir.join("out/results.jsonl")).unwrap();
    let lengths: Vec<f64> = jsonl
        .lines()
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["overrides"]["t_end_ms"]
                .as_f64()
                .unwrap()
        })
        .collect();
    assert_eq!(lengths, [50.0, 80.0]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The solver flags are part of a batch's identity: a resume or a merge
/// with other flags would mix two setups in one table.
#[test]
fn batch_solver_flags_are_part_of_its_identity() {
    let dir = scratch_dir("batch-solver");
    let spec = batch_spec(
        &dir,
        Some(60.0),
        serde_json::json!([{"path": "drives.gapp3.g", "values": [0.3, 0.4]}]),
        serde_json::json!("list"),
    );
    let d = |n: &str| dir.join(n).display().to_string();
    succeed(&["batch", &spec, "--out", &d("a"), "--shard", "1/2"]);
    expect_input_error(
        &[
            "batch",
            &spec,
            "--out",
            &d("a"),
            "--shard",
            "1/2",
            "--rtol",
            "1e-6",
        ],
        &["other solver settings"],
    );
    succeed(&[
        "batch",
        &spec,
        "--out",
        &d("b"),
        "--shard",
        "2/2",
        "--rtol",
        "1e-6",
    ]);
    let merged = stickleg(&["batch", "merge", &d("a"), &d("b"), "--out", &d("m")]);
    assert_eq!(merged.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&merged.stderr).contains("other solver settings"));
    let record = read_json(&dir.join("a/batch.json"));
    assert_eq!(record["solver"]["instances"][0]["options"]["rtol"], 1e-9);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two batches started at once into one new folder: one runs, the other
/// is refused (they used to both succeed and mix their runs).
#[test]
fn two_batches_at_once_into_one_folder_are_not_mixed() {
    let dir = scratch_dir("batch-race");
    let spec_a = batch_spec(
        &dir,
        Some(400.0),
        serde_json::json!([{"path": "drives.gapp3.g", "values": [0.3, 0.31, 0.32, 0.33]}]),
        serde_json::json!("list"),
    );
    let b = dir.join("b");
    std::fs::create_dir_all(&b).unwrap();
    let spec_b = batch_spec(
        &b,
        Some(400.0),
        serde_json::json!([{"path": "drives.gapp4.g", "values": [0.5, 0.51, 0.52, 0.53]}]),
        serde_json::json!("list"),
    );
    let out = dir.join("out").display().to_string();
    let spawn = |spec: &str| {
        crate::common::bin()
            .args(["batch", spec, "--out", &out, "--jobs", "1"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (first, second) = (spawn(&spec_a), spawn(&spec_b));
    let (a, b) = (
        first.wait_with_output().unwrap(),
        second.wait_with_output().unwrap(),
    );
    let codes = [a.status.code(), b.status.code()];
    assert!(
        codes == [Some(0), Some(2)] || codes == [Some(2), Some(0)],
        "{codes:?}: {} / {}",
        String::from_utf8_lossy(&a.stderr),
        String::from_utf8_lossy(&b.stderr)
    );
    let refused = if codes[0] == Some(2) { &a } else { &b };
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("another stickleg batch is writing there") || err.contains("another batch"),
        "{err}"
    );
    let jsonl = std::fs::read_to_string(dir.join("out/results.jsonl")).unwrap();
    let varied: std::collections::BTreeSet<String> = jsonl
        .lines()
        .flat_map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            v["overrides"]
                .as_object()
                .unwrap()
                .keys()
                .cloned()
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(
        varied.len(),
        1,
        "runs of both batches in one folder: {varied:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Design sizes beyond --max-runs (a Latin hypercube of 2^64 - 1 samples
/// panicked, 10^12 aborted) are refused before any work, and a grid whose
/// size overflows too.
#[test]
fn batch_design_size_is_bounded_before_any_work() {
    let dir = scratch_dir("batch-size");
    let out = dir.join("out").display().to_string();
    for samples in [u64::MAX, 1_000_000_000_000] {
        let spec = batch_spec(
            &dir,
            Some(100.0),
            serde_json::json!([{"path": "drives.gapp3.g", "min": 0.3, "max": 0.4}]),
            serde_json::json!({"latin_hypercube": {"samples": samples, "seed": 1}}),
        );
        expect_input_error(
            &["batch", &spec, "--out", &out],
            &["`design`", "--max-runs (100000)"],
        );
    }
    let values: Vec<f64> = (0..1000).map(|i| 0.3 + i as f64 * 1e-4).collect();
    let vary: Vec<Value> = [
        "drives.gapp3.g",
        "drives.gapp4.g",
        "drives.gapp1.g",
        "drives.gapp2.g",
        "drives.gMN.g",
        "drives.gd1.g",
        "drives.gd2.g",
    ]
    .iter()
    .map(|p| serde_json::json!({"path": p, "values": values}))
    .collect();
    let spec = batch_spec(
        &dir,
        Some(100.0),
        Value::Array(vary),
        serde_json::json!("grid"),
    );
    expect_input_error(
        &["batch", &spec, "--out", &out],
        &["more than 2^64", "--max-runs"],
    );
    assert!(!dir.join("out").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The runaway guards of `run` hold in batch (t_end 1e308) and
/// sensitivity, before anything is written.
#[test]
fn batch_and_sensitivity_refuse_runaway_lengths() {
    let dir = scratch_dir("batch-runaway");
    let out = dir.join("out").display().to_string();
    let spec = batch_spec(
        &dir,
        Some(1e308),
        serde_json::json!([{"path": "drives.gapp3.g", "values": [0.3]}]),
        serde_json::json!("list"),
    );
    expect_input_error(
        &["batch", &spec, "--out", &out],
        &["t_end_ms", "1e308 ms is longer"],
    );
    let spec = batch_spec(
        &dir,
        None,
        serde_json::json!([{"path": "t_end_ms", "values": [1e300]}]),
        serde_json::json!("list"),
    );
    expect_input_error(
        &["batch", &spec, "--out", &out],
        &["`t_end_ms`", "1e300 ms is longer"],
    );
    let models = crate::common::models().display().to_string();
    for (flag, value, needle) in [
        ("--t-end-ms", "1e308", "1e308 ms is longer"),
        ("--percent", "100", "must be < 100"),
        ("--jobs", "0", "--jobs"),
        ("--rtol", "2", "--rtol"),
    ] {
        expect_input_error(
            &[
                "sensitivity",
                "--models",
                &models,
                "--out",
                &out,
                flag,
                value,
            ],
            &[flag, needle],
        );
    }
    assert!(
        !dir.join("out").exists(),
        "nothing written before the flags are checked"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A base model with a key given twice, which `run` refuses, is refused
/// by batch too; /dev/zero as a spec is refused, not read without end.
#[test]
fn batch_reads_its_files_as_strictly_as_run() {
    let dir = scratch_dir("batch-strict");
    let leg = std::fs::read_to_string(crate::common::models().join("leg.json")).unwrap();
    let twice = leg.replacen(
        "\"format\": \"stickleg-model/2\",",
        "\"format\": \"stickleg-model/2\", \"format\": \"stickleg-model/2\",",
        1,
    );
    assert_ne!(twice, leg);
    std::fs::write(dir.join("leg.json"), twice).unwrap();
    let scenario = edited(&dir, "forward.json", |_| {});
    let spec = serde_json::json!({
        "format": "stickleg-batch/1",
        "scenario": scenario.display().to_string(),
        "t_end_ms": 100.0,
        "vary": [{"path": "drives.gapp3.g", "values": [0.3]}],
        "design": "list",
    });
    std::fs::write(dir.join("spec.json"), spec.to_string()).unwrap();
    let out = dir.join("out").display().to_string();
    expect_input_error(
        &[
            "batch",
            dir.join("spec.json").to_str().unwrap(),
            "--out",
            &out,
        ],
        &["leg.json", "appears twice"],
    );
    expect_input_error(
        &["batch", "/dev/zero", "--out", &out],
        &["/dev/zero", "character device"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A small finished batch in `dir`/`name`: two runs of 60 ms (too short
/// for any step metric), optionally sharded and with kept runs.
fn small_batch(dir: &Path, name: &str, extra: &[&str]) -> String {
    let spec = batch_spec(
        dir,
        Some(60.0),
        serde_json::json!([{"path": "drives.gapp3.g", "values": [0.3, 0.4]}]),
        serde_json::json!("list"),
    );
    let out = dir.join(name).display().to_string();
    let mut args = vec!["batch", spec.as_str(), "--out", out.as_str()];
    args.extend(extra);
    succeed(&args);
    out
}

/// `batch plot` on a column with no finite value spun forever; bad input
/// exited 1 (which means "beyond tolerance"). Now both exit 2 at once.
#[test]
fn batch_plot_refuses_columns_without_values_with_exit_2() {
    let dir = scratch_dir("batch-plot");
    let out = small_batch(&dir, "b", &[]);
    expect_input_error(
        &[
            "batch",
            "plot",
            &out,
            "--x",
            "drives.gapp3.g",
            "--z",
            "step_period_ms",
        ],
        &["no run with a finite value"],
    );
    expect_input_error(
        &["batch", "plot", &out, "--x", "nothing", "--z", "index"],
        &["nothing: not a column"],
    );
    expect_input_error(
        &[
            "batch",
            "plot",
            dir.to_str().unwrap(),
            "--x",
            "index",
            "--z",
            "index",
        ],
        &["results.csv: cannot read"],
    );
    succeed(&[
        "batch",
        "plot",
        &out,
        "--x",
        "drives.gapp3.g",
        "--z",
        "index",
    ]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A stray file in runs/ became a row of the tables; a merge dropped the
/// kept run folders silently.
#[test]
fn stray_files_are_not_rows_and_a_merge_keeps_the_kept_runs() {
    let dir = scratch_dir("batch-stray");
    let out = small_batch(&dir, "b", &["--keep-runs"]);
    let row = std::fs::read_to_string(dir.join("b/results.jsonl")).unwrap();
    let first: Value = serde_json::from_str(row.lines().next().unwrap()).unwrap();
    let mut fake = first.clone();
    fake["id"] = "0123456789ab".into();
    std::fs::write(dir.join("b/runs/0123456789ab.json"), fake.to_string()).unwrap();
    std::fs::write(dir.join("b/runs/notes.json"), "{}").unwrap();
    let again = stickleg(&[
        "batch",
        dir.join("spec.json").to_str().unwrap(),
        "--out",
        &out,
        "--keep-runs",
    ]);
    assert!(again.status.success());
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("notes.json: not a run of this batch"), "{err}");
    let rows = std::fs::read_to_string(dir.join("b/results.jsonl")).unwrap();
    assert_eq!(rows.lines().count(), 2, "{rows}");
    let merged = dir.join("m").display().to_string();
    let text = succeed(&["batch", "merge", &out, "--out", &merged]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("2 kept run folders copied"));
    let id = first["id"].as_str().unwrap();
    succeed(&["verify", dir.join("m/runs").join(id).to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A batch killed mid-write left its temporary files for good; the next
/// run of the batch removes those of processes no longer running.
#[test]
fn a_killed_batchs_temporary_files_are_cleared_on_resume() {
    let dir = scratch_dir("batch-temp");
    let out = small_batch(&dir, "b", &[]);
    // What a batch killed during a write leaves: a temporary file named
    // for a process that no longer runs.
    let mut gone = std::process::Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    for f in [
        format!("b/runs/.abc.json.tmp-{pid}"),
        format!("b/.results.csv.tmp-{pid}"),
    ] {
        std::fs::write(dir.join(f), "half").unwrap();
    }
    succeed(&[
        "batch",
        dir.join("spec.json").to_str().unwrap(),
        "--out",
        &out,
    ]);
    for d in ["b", "b/runs"] {
        let left = names_containing(&dir.join(d), ".tmp-");
        assert!(left.is_empty(), "{d}: {left:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
