//! Reading records: view, verify, compare and settle refuse devices,
//! foreign tags and paths outside the record, and write through links.

use std::path::Path;

use crate::common::{edited, names_containing, names_starting, read_json};
use crate::common::{expect_input_error, scratch_dir, stickleg, succeed};
use serde_json::Value;

/// A 200 ms run of forward walking in `dir`/run.
fn short_run(dir: &Path) -> std::path::PathBuf {
    run_of(dir, "200")
}

/// A run of forward walking of `t_end_ms` in `dir`/run.
fn run_of(dir: &Path, t_end_ms: &str) -> std::path::PathBuf {
    let run = dir.join("run");
    let scenario = crate::common::models().join("forward.json");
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
            crate::common::models()
                .join("forward.json")
                .to_str()
                .unwrap(),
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
