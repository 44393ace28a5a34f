//! The defects a hostile pass over main found (issue 24), one test each:
//! each failed before its fix.

mod common;

use std::path::Path;

use common::{expect_input_error, scratch_dir, stickleg, succeed};
use serde_json::Value;

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A copy of models/`name` in `dir`, edited by `edit`; returns its path.
fn edited(dir: &Path, name: &str, edit: impl FnOnce(&mut Value)) -> std::path::PathBuf {
    let mut v = read_json(&common::models().join(name));
    edit(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

/// The names in folder `dir` that contain `part`.
fn names_containing(dir: &Path, part: &str) -> Vec<String> {
    names_where(dir, |n| n.contains(part))
}

/// The names in folder `dir` that start with `prefix`.
fn names_starting(dir: &Path, prefix: &str) -> Vec<String> {
    names_where(dir, |n| n.starts_with(prefix))
}

fn names_where(dir: &Path, keep: impl Fn(&str) -> bool) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| keep(n))
        .collect()
}

/// Renames neuron `from` to `to` in every place a model names it.
fn rename_neuron(v: &mut Value, from: &str, to: &str) {
    match v {
        Value::String(s) if s == from => *s = to.to_string(),
        Value::Array(a) => a.iter_mut().for_each(|x| rename_neuron(x, from, to)),
        Value::Object(o) => o.values_mut().for_each(|x| rename_neuron(x, from, to)),
        _ => {}
    }
}

/// `run` records a model without the paper's IN2 without the IN2 switch
/// target (it used to pass the check, then fail with exit 1 and partial
/// files).
#[test]
fn a_model_without_in2_runs_without_the_in2_target() {
    let dir = scratch_dir("no-in2");
    edited(&dir, "leg.json", |v| rename_neuron(v, "IN2", "IN2b"));
    let scenario = edited(&dir, "switch_fb.json", |v| {
        let state = v["start"]["state"].as_object_mut().unwrap();
        for var in ["V", "h"] {
            let x = state.remove(&format!("IN2.{var}")).unwrap();
            state.insert(format!("IN2b.{var}"), x);
        }
    });
    let out = dir.join("run");
    let args = [
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--t-end-ms",
        "8000",
    ];
    succeed(&args);
    let run = read_json(&out.join("run.json"));
    let ids: Vec<&str> = run["targets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["id"].as_str().unwrap())
        .collect();
    assert!(ids.iter().any(|i| i.starts_with("switch_1.")), "{ids:?}");
    assert!(!ids.iter().any(|i| i.contains("in2")), "{ids:?}");
    assert!(!out.join("trace.partial.csv").exists());
    succeed(&["verify", out.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A batch spec in `dir` over forward.json (runs of `t_end_ms`), varying
/// `vary` (a JSON array) with `design`.
fn batch_spec(dir: &Path, t_end_ms: Option<f64>, vary: Value, design: Value) -> String {
    let mut spec = serde_json::json!({
        "format": "stickleg-batch/1",
        "scenario": common::models().join("forward.json").display().to_string(),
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
        common::bin()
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
    let models = common::models().display().to_string();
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
    let leg = std::fs::read_to_string(common::models().join("leg.json")).unwrap();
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

/// A 200 ms run of forward walking in `dir`/run.
fn short_run(dir: &Path) -> std::path::PathBuf {
    run_of(dir, "200")
}

/// A run of forward walking of `t_end_ms` in `dir`/run.
fn run_of(dir: &Path, t_end_ms: &str) -> std::path::PathBuf {
    let run = dir.join("run");
    let scenario = common::models().join("forward.json");
    succeed(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
        "--t-end-ms",
        t_end_ms,
    ]);
    run
}

/// `view --out` or `--gif` onto a device node replaced the node with a
/// regular file (as root, --out /dev/null would replace the system's);
/// `--gif DIR` failed after the page was written; a failed write left a
/// temporary file.
#[test]
fn view_never_replaces_a_device_and_fails_before_writing() {
    use std::os::unix::fs::FileTypeExt;
    let dir = scratch_dir("view-targets");
    let run = short_run(&dir);
    let r = run.to_str().unwrap();
    // A character device of our own, so that a regression cannot break
    // the machine's /dev/null: a FIFO stands in where mknod is not allowed.
    let node = dir.join("node");
    let made = std::process::Command::new("mknod")
        .args([node.to_str().unwrap(), "c", "1", "3"])
        .status()
        .is_ok_and(|s| s.success());
    if !made {
        std::process::Command::new("mkfifo")
            .arg(&node)
            .status()
            .unwrap();
    }
    for flag in ["--out", "--gif"] {
        expect_input_error(
            &["view", r, flag, node.to_str().unwrap()],
            &[flag, "not a file"],
        );
        let t = std::fs::symlink_metadata(&node).unwrap().file_type();
        assert!(
            t.is_char_device() || t.is_fifo(),
            "{flag} replaced the node"
        );
    }
    let page = dir.join("page.html");
    expect_input_error(
        &[
            "view",
            r,
            "--out",
            page.to_str().unwrap(),
            "--gif",
            dir.to_str().unwrap(),
        ],
        &["--gif", "a folder"],
    );
    assert!(!page.exists(), "the page was written before the GIF failed");
    let left = names_containing(dir.as_path(), ".tmp-");
    assert!(left.is_empty(), "temporary files left: {left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `view --step-ms 1e-9` aborted (out of memory); an edited trace was
/// drawn under the sha256 run.json records for the original.
#[test]
fn view_bounds_its_samples_and_draws_only_recorded_files() {
    let dir = scratch_dir("view-data");
    let run = short_run(&dir);
    let r = run.to_str().unwrap();
    expect_input_error(
        &["view", r, "--step-ms", "1e-9"],
        &["--step-ms", "1e-9 ms", "samples"],
    );
    let trace = run.join("trace.csv");
    let text = std::fs::read_to_string(&trace).unwrap();
    let edited = text.replacen("\n0,", "\n0.0,", 1);
    assert_ne!(edited, text);
    std::fs::write(&trace, edited).unwrap();
    expect_input_error(&["view", r], &["trace.csv", "run.json records"]);
    assert!(!run.join("view.html").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `verify` read a listed symlink to /dev/zero, or a FIFO, forever; it
/// accepted a record listing `../x`, an absolute path, no file at all, or
/// of an unknown format.
#[test]
fn verify_refuses_records_that_point_outside_or_at_non_files() {
    let dir = scratch_dir("verify-hostile");
    let run = short_run(&dir);
    let r = run.to_str().unwrap();
    let record_path = run.join("run.json");
    let original = read_json(&record_path);
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut v = original.clone();
        edit(&mut v);
        std::fs::write(&record_path, v.to_string()).unwrap();
    };
    let entry = original["files"]["trace.csv"].clone();
    type Edit<'a> = Box<dyn Fn(&mut Value) + 'a>;
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|v: &mut Value| v["files"]["../x"] = entry.clone()),
            "not a plain path",
        ),
        (
            Box::new(|v: &mut Value| v["files"]["/etc/passwd"] = entry.clone()),
            "not a plain path",
        ),
        (
            Box::new(|v: &mut Value| v["files"] = serde_json::json!({})),
            "lists no file",
        ),
        (
            Box::new(|v: &mut Value| v["format"] = "stickleg-run/99".into()),
            "not stickleg-run/3",
        ),
    ];
    for (edit, needle) in &cases {
        with(edit.as_ref());
        let out = stickleg(&["verify", r]);
        assert_ne!(out.status.code(), Some(0), "{needle}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(needle),
            "{needle}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    with(&|_| {});
    succeed(&["verify", r]);
    // A listed file replaced by a link to /dev/zero, or by a FIFO.
    let spikes = run.join("spikes.csv");
    std::fs::remove_file(&spikes).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &spikes).unwrap();
    let out = stickleg(&["verify", r]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("symbolic link"));
    std::fs::remove_file(&spikes).unwrap();
    std::process::Command::new("mkfifo")
        .arg(&spikes)
        .status()
        .unwrap();
    let out = stickleg(&["verify", r]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("FIFO"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `compare /dev/zero` aborted (out of memory); a tagged file of another
/// kind was compared as if it were a trace.
#[test]
fn compare_refuses_devices_and_foreign_format_tags() {
    let dir = scratch_dir("compare-hostile");
    let run = short_run(&dir);
    let trace = run.join("trace.csv").display().to_string();
    expect_input_error(
        &["compare", &trace, "/dev/zero"],
        &["/dev/zero", "character device"],
    );
    let text = std::fs::read_to_string(&trace).unwrap();
    let other = dir.join("other.csv");
    std::fs::write(
        &other,
        text.replacen("stickleg-trace/1", "stickleg-trace/7", 1),
    )
    .unwrap();
    expect_input_error(
        &["compare", &trace, other.to_str().unwrap()],
        &["stickleg-trace/7", "not stickleg-trace/1"],
    );
    // Without a tag (another program's file) it is compared.
    std::fs::write(&other, text.replacen("# format stickleg-trace/1\n", "", 1)).unwrap();
    succeed(&["compare", &trace, other.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `compare --allow-partial` failed exact partial copies: a cut file had
/// the trigger judged over the whole reference, and a file with a gap had
/// rows interpolated across the gap.
#[test]
fn compare_allow_partial_passes_exact_partial_copies() {
    let dir = scratch_dir("compare-partial");
    let run = run_of(&dir, "700");
    let trace = run.join("trace.csv");
    let text = std::fs::read_to_string(&trace).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let (head, rows) = lines.split_at(2);
    // Find the trigger's switches, so that the cut and the gap fall
    // across one.
    let trigger: Vec<&str> = rows.iter().map(|r| r.rsplit(',').next().unwrap()).collect();
    let switch = (1..trigger.len())
        .find(|&i| trigger[i] != trigger[i - 1])
        .expect("a trigger switch in 700 ms");
    let write = |name: &str, keep: &dyn Fn(usize) -> bool| {
        let mut s: Vec<&str> = head.to_vec();
        s.extend(
            rows.iter()
                .enumerate()
                .filter(|(i, _)| keep(*i))
                .map(|(_, r)| *r),
        );
        let p = dir.join(name);
        std::fs::write(&p, s.join("\n") + "\n").unwrap();
        p.display().to_string()
    };
    let t = trace.display().to_string();
    let cut = write("cut.csv", &|i| i + 10 < switch);
    let gap = write("gap.csv", &|i| i + 10 < switch || i > switch + 10);
    for other in [&cut, &gap] {
        succeed(&["compare", &t, other, "--allow-partial"]);
        let strict = stickleg(&["compare", &t, other]);
        assert_eq!(
            strict.status.code(),
            Some(1),
            "without --allow-partial it is short"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `settle` lacked run's guard on its length; `settle --write` through a
/// symlink replaced the link with a file; a folder it cannot write was
/// found only after the work.
#[test]
fn settle_guards_its_length_and_writes_through_links() {
    let dir = scratch_dir("settle-hostile");
    expect_input_error(
        &[
            "settle",
            common::models().join("forward.json").to_str().unwrap(),
            "--warmup-ms",
            "1e308",
        ],
        &["--warmup-ms", "1e308 ms"],
    );
    edited(&dir, "leg.json", |_| {});
    let real = edited(&dir, "forward.json", |v| {
        v.as_object_mut().unwrap().remove("start");
    });
    let link = dir.join("link.json");
    std::os::unix::fs::symlink("forward.json", &link).unwrap();
    succeed(&[
        "settle",
        link.to_str().unwrap(),
        "--warmup-ms",
        "600",
        "--write",
    ]);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink(),
        "the link was replaced"
    );
    assert!(
        read_json(&real)["start"].is_object(),
        "the start went into the link's target"
    );
    let left = names_starting(dir.as_path(), ".");
    assert!(left.is_empty(), "{left:?}");
    // A target that is a folder is refused before the settling run.
    let folder = dir.join("folder.json");
    std::fs::create_dir(&folder).unwrap();
    let out = stickleg(&["settle", folder.to_str().unwrap(), "--write"]);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Adams + fixed-point iteration on a stiff parameter set (a 1e9 nS
/// synapse) crept at its stability limit with no hint, some 1000 times
/// slower; now the run stops naming the flag that fixes it, and that flag
/// runs it.
#[test]
fn a_stiff_parameter_set_stops_fixed_point_iteration_with_the_flag_to_use() {
    let dir = scratch_dir("stiff");
    let model = edited(&dir, "leg.json", |v| {
        v["connections"][0]["g"]["value"] = 1e9.into()
    });
    let out = dir.join("run").display().to_string();
    let args = [
        "run",
        model.to_str().unwrap(),
        "--out",
        &out,
        "--t-end-ms",
        "300",
    ];
    let r = stickleg(&args);
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("stiff for fixed-point iteration")
            && err.contains("--instance network=bdf+newton"),
        "{err}"
    );
    let partial = read_json(&dir.join("run/run.partial.json"));
    assert!(partial["t_reached_ms"].as_f64().unwrap() < 300.0);
    let mut fixed = args.to_vec();
    fixed.extend(["--instance", "network=bdf+newton+klu"]);
    succeed(&fixed);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The small ones: `--atol 10` was blamed on the model; `--instance
/// foo=bar` blamed METHOD, not KIND; a path was printed twice; a scenario
/// given for a model was "unknown field `model`"; a byte-order mark was
/// invisible; a 1e308 came out in 309 digits.
#[test]
fn messages_name_the_real_cause_once_and_briefly() {
    let dir = scratch_dir("messages");
    let fw = common::models().join("forward.json");
    let fw = fw.to_str().unwrap();
    let out = dir.join("o").display().to_string();
    expect_input_error(
        &["run", fw, "--out", &out, "--atol", "10"],
        &["--atol: must be < 1", "--atol-mv"],
    );
    expect_input_error(
        &["run", fw, "--out", &out, "--atol-gate", "2"],
        &["--atol-gate: must be < 1"],
    );
    expect_input_error(
        &["run", fw, "--out", &out, "--instance", "foo=bar"],
        &["KIND must be", "\"foo\""],
    );
    for (spec, rule) in [
        ("network=erk5", "erk is for the motoneurons and the joints"),
        (
            "motoneurons=erk7",
            "ORDER (after erk) must be 2, 3, 4, 5, 6 or 8",
        ),
        ("joints=erk5+newton", "ORDER (after erk) must be"),
        ("joints=rk4", "METHOD must be bdf, adams or erk[ORDER]"),
    ] {
        expect_input_error(
            &["run", fw, "--out", &out, "--instance", spec],
            &["--instance", spec, rule],
        );
    }
    // The network renames MN_pro; the PR joint's protractor still names it.
    let model = edited(&dir, "leg.json", |v| {
        let joints = v["joints"].take();
        rename_neuron(v, "MN_pro", "MN_x");
        v["joints"] = joints;
    });
    let m = model.to_str().unwrap();
    let r = stickleg(&["run", m, "--out", &out]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(err.matches(m).count(), 1, "{err}");
    expect_input_error(
        &["describe", fw],
        &["is a scenario file", "not a model file"],
    );
    let bom = dir.join("bom.json");
    let mut bytes = b"\xEF\xBB\xBF".to_vec();
    bytes.extend(std::fs::read(common::models().join("leg.json")).unwrap());
    std::fs::write(&bom, bytes).unwrap();
    expect_input_error(&["describe", bom.to_str().unwrap()], &["byte-order mark"]);
    let r = stickleg(&["run", fw, "--out", &out, "--t-end-ms", "-1e308"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("-1e308") && err.len() < 200, "{err}");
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

/// With runs too short to judge a target, sensitivity reported every
/// moved parameter as "0 and not moved"; now it says the runs are too
/// short.
#[test]
fn sensitivity_says_when_its_runs_are_too_short_to_judge() {
    let dir = scratch_dir("sensitivity-short");
    let models = common::models().display().to_string();
    let out = dir.join("out").display().to_string();
    expect_input_error(
        &[
            "sensitivity",
            "--models",
            &models,
            "--out",
            &out,
            "--t-end-ms",
            "300",
            "--only",
            "drives.gapp3",
            "--quiet",
        ],
        &["--t-end-ms", "judged no target", "too short"],
    );
    assert!(!dir.join("out/SENSITIVITY.md").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
