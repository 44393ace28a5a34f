//! Faults while a result folder is written: a full filesystem at each write,
//! SIGKILL and SIGINT at many points of a run, two runs into one folder at
//! once, and stale temporary files. After each, the folder holds the old
//! complete set or the new complete set (checked by `stickleg verify`
//! against run.json's sha256 list), plus at most files named partial.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};

use common::{bin, scratch_dir as scratch, stickleg};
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
