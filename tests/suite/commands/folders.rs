//! Faults while a result folder is written: a full filesystem at each write,
//! SIGKILL and SIGINT at many points of a run, two runs into one folder at
//! once, and stale temporary files. After each, the folder holds the old
//! complete set or the new complete set (checked by `stickleg verify`
//! against run.json's sha256 list), plus at most files named partial.

use std::path::Path;
use std::process::{Command, Output, Stdio};

use crate::common::{bin, scratch_dir as scratch, stickleg};
use std::time::{Duration, Instant};

fn forward() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models/forward.json")
        .display()
        .to_string()
}

fn run_into(out: &Path, t_end_ms: &str) -> Output {
    stickleg(&[
        "run",
        &forward(),
        "--out",
        out.to_str().unwrap(),
        "--t-end-ms",
        t_end_ms,
    ])
}

/// The t_end of the set in `out`, after checking it holds together and
/// that nothing but partial files lies beside it.
fn intact_set(out: &Path, context: &str) -> f64 {
    let v = stickleg(&["verify", out.to_str().unwrap()]);
    assert!(
        v.status.success(),
        "{context}: {}",
        String::from_utf8_lossy(&v.stderr)
    );
    for e in std::fs::read_dir(out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            ["trace.csv", "spikes.csv", "run.json"].contains(&name.as_str())
                || name.contains(".partial."),
            "{context}: stray file {name}"
        );
    }
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let t_end = record["t_end_ms"].as_f64().unwrap();
    let last = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let last_t: f64 = last
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(
        last_t, t_end,
        "{context}: the trace ends where run.json says"
    );
    t_end
}

#[test]
fn a_full_filesystem_at_any_write_leaves_the_old_set() {
    let dir = scratch("tmpfs");
    let mnt = dir.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let mount = |size: u64| {
        Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&mnt)
            .status()
            .is_ok_and(|s| s.success())
    };
    let umount = || {
        let _ = Command::new("umount").arg(&mnt).status();
    };
    if !mount(64 << 20) {
        if std::env::var_os("STICKLEG_SKIP_TMPFS").is_some() {
            eprintln!("skipped: cannot mount a tmpfs (STICKLEG_SKIP_TMPFS is set)");
            return;
        }
        panic!("cannot mount a tmpfs for the full-disk test (needs root; set STICKLEG_SKIP_TMPFS=1 to skip it)");
    }
    // The sizes of the old (50 ms) and new (100 ms) sets.
    let out = mnt.join("o");
    assert!(run_into(&out, "100").status.success());
    let sizes: Vec<u64> = ["trace.csv", "spikes.csv", "run.json"]
        .iter()
        .map(|f| std::fs::metadata(out.join(f)).unwrap().len())
        .collect();
    umount();
    let new_total: u64 = sizes.iter().sum();
    let page = 4096;
    // Room for the old set plus: nothing, part of the trace, the trace but
    // not the spikes, the trace and spikes but not all of run.json.
    let mut extra: Vec<u64> = vec![0, page, sizes[0] / 4, sizes[0] / 2];
    let mut x = sizes[0].saturating_sub(2 * page);
    while x < new_total - page {
        extra.push(x);
        x += page;
    }
    let mut failures = 0;
    for &room in &extra {
        assert!(mount(64 << 20));
        assert!(run_into(&out, "50").status.success());
        let used: u64 = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().metadata().unwrap().len().div_ceil(page) * page)
            .sum();
        // Shrink the filesystem to what is used plus `room`.
        let size = used + 3 * page + room;
        let remount = Command::new("mount")
            .args(["-o", &format!("remount,size={size}")])
            .arg(&mnt)
            .status()
            .unwrap();
        assert!(remount.success());
        let r = run_into(&out, "100");
        let err = String::from_utf8_lossy(&r.stderr).into_owned();
        let t_end = intact_set(&out, &format!("room {room} B: {err}"));
        if r.status.success() {
            assert_eq!(t_end, 100.0);
        } else {
            failures += 1;
            assert_eq!(r.status.code(), Some(1), "{err}");
            assert_eq!(t_end, 50.0, "the old set stays when the new one failed");
            assert!(
                err.contains("No space left on device") && err.contains(&out.display().to_string()),
                "the error names the device and the file: {err}"
            );
            assert!(
                !err.contains("staging"),
                "the error names the final file: {err}"
            );
        }
        // Nothing staged is left beside the folder.
        let leftovers: Vec<_> = std::fs::read_dir(&mnt)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n != "o")
            .collect();
        assert!(leftovers.is_empty(), "room {room}: {leftovers:?}");
        umount();
    }
    eprintln!(
        "{failures} of {} filesystem sizes too small for the new set",
        extra.len()
    );
    assert!(
        failures >= extra.len() / 2,
        "most sizes must be too small for the new set ({failures} of {} failed)",
        extra.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Sends `signal` to a run into `out` after `delay`; returns whether the
/// run had already ended.
fn interrupt(out: &Path, t_end_ms: &str, delay: Duration, signal: i32) -> bool {
    let mut child = bin()
        .args([
            "run",
            &forward(),
            "--out",
            out.to_str().unwrap(),
            "--t-end-ms",
            t_end_ms,
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(delay);
    let finished = child.try_wait().unwrap().is_some();
    // SAFETY: signalling our own child by its pid.
    unsafe {
        libc::kill(child.id() as i32, signal);
    }
    child.wait().unwrap();
    finished
}

#[test]
fn sigkill_and_sigint_at_many_points_leave_one_complete_set() {
    let dir = scratch("signals");
    let out = dir.join("o");
    assert!(run_into(&out, "300").status.success());
    let started = Instant::now();
    assert!(run_into(&out, "400").status.success());
    let wall = started.elapsed();
    let mut seen_old = 0;
    let mut seen_new = 0;
    for (i, signal) in [libc::SIGKILL, libc::SIGINT, libc::SIGTERM]
        .into_iter()
        .cycle()
        .take(30)
        .enumerate()
    {
        // The old set is the 300 ms run; the new one is 400 ms.
        assert!(run_into(&out, "300").status.success());
        // Delays spread over the run's wall time; the last run is let
        // finish, so both outcomes occur however loaded the machine is.
        let delay = wall.mul_f64(i as f64 / 26.0);
        if i == 29 {
            assert!(run_into(&out, "400").status.success());
        } else {
            interrupt(&out, "400", delay, signal);
        }
        let t_end = intact_set(&out, &format!("signal {signal} after {delay:?}"));
        if t_end == 300.0 {
            seen_old += 1;
        } else {
            assert_eq!(t_end, 400.0);
            seen_new += 1;
        }
    }
    eprintln!("after a signal: old set {seen_old} times, new set {seen_new} times");
    assert!(
        seen_old > 0 && seen_new > 0,
        "old {seen_old}, new {seen_new}"
    );
    // The next run removes what the killed ones left beside the folder.
    assert!(run_into(&out, "50").status.success());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n != "o")
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_concurrent_runs_into_one_folder_leave_one_of_them_whole() {
    let dir = scratch("concurrent");
    let out = dir.join("o");
    for round in 0..3 {
        let spawn = |t: &str| {
            bin()
                .args([
                    "run",
                    &forward(),
                    "--out",
                    out.to_str().unwrap(),
                    "--t-end-ms",
                    t,
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (spawn("200"), spawn("210"));
        for c in [a, b] {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
        let t_end = intact_set(&out, &format!("round {round}"));
        assert!(t_end == 200.0 || t_end == 210.0);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn stale_temporary_files_of_dead_processes_are_removed_and_reported() {
    let dir = scratch("stale");
    let out = dir.join("o");
    assert!(run_into(&out, "50").status.success());
    // A pid that surely does not run any more: a child that has exited.
    let mut dead = Command::new("true").spawn().unwrap();
    let pid = dead.id();
    dead.wait().unwrap();
    let staging = dir.join(format!(".o.staging-{pid}-0"));
    std::fs::create_dir(&staging).unwrap();
    std::fs::write(staging.join("trace.csv"), "half").unwrap();
    let tmp = out.join(format!(".trace.csv.tmp-{pid}"));
    std::fs::write(&tmp, "half").unwrap();
    let r = run_into(&out, "60");
    assert!(r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!staging.exists() && !tmp.exists());
    assert!(
        err.contains(&format!("left by process {pid} (no longer running)")),
        "{err}"
    );
    assert_eq!(intact_set(&out, "after the cleanup"), 60.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scientist's own files in a folder stickleg writes into: a git
/// repository, a virtual environment, dot-files and a README.
fn plant_user_files(dir: &Path) {
    std::fs::create_dir_all(dir.join(".git/refs/heads")).unwrap();
    std::fs::write(dir.join(".git/HEAD"), "ref: refs/heads/main\n").unwrap();
    std::fs::create_dir_all(dir.join(".venv/bin")).unwrap();
    std::fs::write(dir.join(".venv/bin/python"), "#!/bin/sh\n").unwrap();
    std::fs::write(dir.join(".gitignore"), "*.csv\n").unwrap();
    std::fs::write(dir.join("NOTES.md"), "# my analysis\n").unwrap();
}

fn user_files_intact(dir: &Path, context: &str) {
    for (rel, want) in [
        (".git/HEAD", "ref: refs/heads/main\n"),
        (".venv/bin/python", "#!/bin/sh\n"),
        (".gitignore", "*.csv\n"),
        ("NOTES.md", "# my analysis\n"),
    ] {
        let got = std::fs::read_to_string(dir.join(rel));
        assert_eq!(got.ok().as_deref(), Some(want), "{context}: {rel}");
    }
    assert!(dir.join(".git/refs/heads").is_dir(), "{context}: .git/refs");
}

#[test]
fn replacing_a_folder_keeps_hidden_files_and_folders_of_the_user() {
    let dir = scratch("hidden");
    let out = dir.join("o");
    assert!(run_into(&out, "50").status.success());
    plant_user_files(&out);
    assert!(run_into(&out, "60").status.success());
    user_files_intact(&out, "run --out replaced");
    // Interrupted replaces keep them too.
    for (i, signal) in [libc::SIGKILL, libc::SIGINT].into_iter().enumerate() {
        interrupt(
            &out,
            "300",
            Duration::from_millis(40 + 60 * i as u64),
            signal,
        );
        user_files_intact(&out, &format!("after signal {signal}"));
    }
    let n = dir.join("n");
    let scenario = forward();
    let export = |extra: &[&str]| {
        let mut args = vec![
            "export",
            "neuron",
            scenario.as_str(),
            "--out",
            n.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        stickleg(&args)
    };
    assert!(export(&[]).status.success());
    plant_user_files(&n);
    let again = export(&[]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    user_files_intact(&n, "export neuron --out replaced");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_command_never_writes_over_its_own_inputs_or_a_set_of_another_kind() {
    let dir = scratch("own-inputs");
    let s = dir.join("s.json");
    std::fs::copy(forward(), &s).unwrap();
    std::fs::copy(
        crate::common::models().join("leg.json"),
        dir.join("leg.json"),
    )
    .unwrap();
    let before = std::fs::read(&s).unwrap();
    let s_ = s.to_str().unwrap();
    crate::common::expect_input_error(
        &["export", "sbml", s_, "--out", s_],
        &["--out", "an input of this command (the scenario)"],
    );
    let x = dir.join("x.omex");
    let x_ = x.to_str().unwrap();
    crate::common::expect_input_error(
        &["export", "sbml", s_, "--out", x_, "--omex", x_],
        &["--omex", "two names"],
    );
    assert_eq!(
        std::fs::read(&s).unwrap(),
        before,
        "the scenario is untouched"
    );
    assert!(!x.exists());
    // A run folder is not replaced by a NEURON export, nor by anything
    // but a run, unless the user says so.
    let run = dir.join("run");
    assert!(run_into(&run, "50").status.success());
    let r_ = run.to_str().unwrap();
    crate::common::expect_input_error(
        &["export", "neuron", s_, "--out", r_],
        &[
            "holds a run (stickleg run)",
            "not a NEURON export",
            "--replace-other-kind",
        ],
    );
    intact_set(&run, "after the refused export");
    crate::common::expect_input_error(
        &[
            "run",
            s_,
            "--out",
            r_,
            "--setup-from",
            &format!("{r_}/run.json"),
            "--t-end-ms",
            "50",
        ],
        &["--setup-from", "an input of this command"],
    );
    crate::common::expect_input_error(
        &["view", r_, "--out", &format!("{r_}/trace.csv")],
        &["--out", "part of the stickleg set"],
    );
    intact_set(&run, "after the refused run and view");
    // A batch writes into its folder and never into a run's.
    let spec = dir.join("spec.json");
    let spec_text = serde_json::json!({"format": "stickleg-batch/1", "name": "b",
        "scenario": forward(), "t_end_ms": 20.0, "design": "list",
        "vary": [{"path": "drives.gapp3.g", "values": [0.3]}]});
    std::fs::write(&spec, spec_text.to_string()).unwrap();
    crate::common::expect_input_error(
        &["batch", spec.to_str().unwrap(), "--out", r_, "--quiet"],
        &["holds a run (stickleg run), not a batch (stickleg batch)"],
    );
    intact_set(&run, "after the refused batch");
    let forced = stickleg(&["export", "neuron", s_, "--out", r_, "--replace-other-kind"]);
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );
    assert!(run.join("export.json").is_file() && !run.join("run.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_single_file_writer_leaves_nothing_the_next_does_not_clean() {
    let dir = scratch("sbml-stale");
    let out = dir.join("m.xml");
    let mut dead = Command::new("true").spawn().unwrap();
    let pid = dead.id();
    dead.wait().unwrap();
    let tmp = dir.join(format!(".m.xml.tmp-{pid}"));
    std::fs::write(&tmp, "<half").unwrap();
    let mine = dir.join(".m.xml.tmp-notes");
    std::fs::write(&mine, "not stickleg's").unwrap();
    let r = stickleg(&["export", "sbml", &forward(), "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(!tmp.exists(), "the dead writer's temporary file is removed");
    assert!(mine.exists(), "a name of another pattern is kept");
    assert!(String::from_utf8_lossy(&r.stderr).contains(&format!("left by process {pid}")));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every folder writer, killed at several moments, leaves the old set or
/// the new one whole, and the user's files as they were.
#[test]
fn every_folder_writer_killed_midway_leaves_one_set_and_the_user_s_files() {
    let dir = scratch("kill-writers");
    let fw = forward();
    let writers: [(&str, Vec<&str>); 3] = [
        ("sweeps.json", vec!["sweep"]),
        ("phases.json", vec!["phases", "--phases", "2"]),
        (
            "convergence.json",
            vec![
                "convergence",
                &fw,
                "--t-end-ms",
                "60",
                "--solver",
                "monolithic",
                "--method",
                "bdf",
            ],
        ),
    ];
    for (record, args) in writers {
        let out = dir.join(record.trim_end_matches(".json"));
        let o = out.to_str().unwrap();
        let full: Vec<&str> = args.iter().copied().chain(["--out", o]).collect();
        let started = Instant::now();
        assert!(stickleg(&full).status.success(), "{full:?}");
        let wall = started.elapsed();
        plant_user_files(&out);
        for (i, signal) in [libc::SIGKILL, libc::SIGINT, libc::SIGKILL]
            .into_iter()
            .enumerate()
        {
            let mut child = bin()
                .args(&full)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap();
            std::thread::sleep(wall.mul_f64(i as f64 / 3.0));
            // SAFETY: signalling our own child by its pid.
            unsafe {
                libc::kill(child.id() as i32, signal);
            }
            child.wait().unwrap();
            let v = stickleg(&["verify", o]);
            assert!(
                v.status.success(),
                "{record} after signal {signal}: {}",
                String::from_utf8_lossy(&v.stderr)
            );
            user_files_intact(&out, &format!("{record} after signal {signal}"));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
