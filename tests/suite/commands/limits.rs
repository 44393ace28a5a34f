//! One set of limits on every face: run lengths, output steps and solver
//! settings refused before any work (exit 2, naming the flag or the record
//! field), whether given by flag, by `--instance` or by `--setup-from`; a
//! model far stiffer than its setup stopped with a hint instead of
//! growing without bound; records and studies true for a three-joint leg.

use std::path::{Path, PathBuf};

use crate::common::{expect_input_error, models, scratch_dir, stickleg, succeed};

fn forward() -> String {
    models().join("forward.json").display().to_string()
}

fn fti() -> String {
    models()
        .join("extensions/fti_forward.json")
        .display()
        .to_string()
}

#[test]
fn every_command_refuses_a_runaway_length_before_any_work() {
    let dir = scratch_dir("lengths");
    let out = dir.join("o");
    let o = out.to_str().unwrap();
    let fw = forward();
    for t in ["1e308", "1e12"] {
        for args in [
            vec!["run", &fw, "--out", o, "--t-end-ms", t],
            vec!["bench", &fw, "--t-end-ms", t, "--repeat", "1"],
            vec!["convergence", &fw, "--out", o, "--t-end-ms", t],
        ] {
            expect_input_error(&args, &["--t-end-ms", "longest run accepted"]);
        }
    }
    assert!(!out.exists(), "nothing was written");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn solver_settings_that_would_stall_or_truncate_a_run_are_refused_up_front() {
    let dir = scratch_dir("settings");
    let o = dir.join("o");
    let o = o.to_str().unwrap();
    let fw = forward();
    // A lead of 1e-4 ms used to end a 20 ms run at 19.5 ms in silence; 1e-12
    // stalled the event loop ("a bug").
    for lead in ["1e-4", "1e-12", "-5", "1e5"] {
        expect_input_error(
            &[
                "run",
                &fw,
                "--out",
                o,
                "--t-end-ms",
                "20",
                "--lead-ms",
                lead,
            ],
            &["--lead-ms", "must lie in [0.1, 1000] ms"],
        );
    }
    // A kind's setup given twice took the last in silence.
    expect_input_error(
        &[
            "run",
            &fw,
            "--out",
            o,
            "--t-end-ms",
            "20",
            "--instance",
            "joints=bdf+newton",
            "--instance",
            "joints=erk5",
        ],
        &["--instance joints=erk5: a second setup for the joints"],
    );
    // Anderson acceleration deeper than an instance has states failed
    // when the instance was made, mid-run.
    expect_input_error(
        &[
            "run",
            &fw,
            "--out",
            o,
            "--t-end-ms",
            "20",
            "--method",
            "adams",
            "--nonlinear",
            "fixed-point",
            "--anderson",
            "3",
        ],
        &["anderson: must not exceed the 2 states of the joints instance, got 3"],
    );
    // A missing input is named as it was given, not called a model file.
    expect_input_error(&["settle", "nope.json"], &["cannot read nope.json"]);
    // @FACTOR scales the tolerances out of range.
    for spec in [
        "motoneurons=erk5@1e-320",
        "motoneurons=erk5@1e308",
        "network=adams+fixed-point@1e20",
    ] {
        expect_input_error(
            &[
                "run",
                &fw,
                "--out",
                o,
                "--t-end-ms",
                "20",
                "--instance",
                spec,
            ],
            &[
                &format!("--instance {spec}"),
                "rtol: must lie in [1e-15, 1)",
            ],
        );
    }
    // The same rules for a record's solver block.
    let rec = dir.join("rec");
    succeed(&[
        "run",
        &fw,
        "--out",
        rec.to_str().unwrap(),
        "--t-end-ms",
        "20",
    ]);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rec.join("run.json")).unwrap()).unwrap();
    let edited = |name: &str, edit: &dyn Fn(&mut serde_json::Value)| -> PathBuf {
        let mut r = record.clone();
        edit(&mut r["solver"]);
        let p = dir.join(name);
        std::fs::write(&p, r.to_string()).unwrap();
        p
    };
    for (path, needle) in [
        (
            edited("lead.json", &|s| s["lead_ms"] = (-5.0).into()),
            "solver.lead_ms: must lie in",
        ),
        (
            edited("rtol.json", &|s| {
                s["instances"][1]["erk"]["rtol"] = 10.0.into()
            }),
            "the motoneurons instance's rtol: must lie in [1e-15, 1), got 10",
        ),
        (
            edited("atol.json", &|s| {
                s["instances"][0]["options"]["atol"]
                    .as_object_mut()
                    .unwrap()
                    .remove("mV");
            }),
            "the network instance's atol: has no value for the unit \"mV\"",
        ),
    ] {
        let p = path.to_str().unwrap();
        expect_input_error(
            &[
                "run",
                &fw,
                "--out",
                o,
                "--t-end-ms",
                "20",
                "--setup-from",
                p,
            ],
            &["--setup-from", needle],
        );
    }
    assert!(!Path::new(o).exists(), "nothing was written");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The peak resident memory of this process's finished children [kB].
fn children_peak_kb() -> i64 {
    // SAFETY: getrusage fills the struct it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) };
    usage.ru_maxrss
}

#[test]
fn a_model_far_stiffer_than_the_default_setup_stops_with_a_hint() {
    let dir = scratch_dir("stiff");
    let text = std::fs::read_to_string(models().join("leg.json")).unwrap();
    let mut model: serde_json::Value = serde_json::from_str(&text).unwrap();
    // Valid, but an interneuron a million times faster than the others:
    // the default partitioned run used to grow by some 200 MB/s.
    model["neuron_types"]["interneuron"]["C"]["value"] = 1e-6.into();
    let path = dir.join("stiff.json");
    std::fs::write(&path, model.to_string()).unwrap();
    let out = dir.join("o");
    let r = stickleg(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--t-end-ms",
        "200",
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    for needle in [
        "network (CVODE): CVode failed with CV_TOO_MUCH_WORK",
        "100001 internal steps without reaching the next output time",
        // The cell to look at: an interneuron, the kind whose C was cut.
        "its largest weighted local error is in IN",
        "BDF with Newton iteration",
        "hint: raise --max-steps",
    ] {
        assert!(err.contains(needle), "{err}");
    }
    let peak = children_peak_kb();
    assert!(peak < 500_000, "peak memory {peak} kB");
    // The monolithic integration counts its steps the same way.
    let r = stickleg(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--t-end-ms",
        "200",
        "--solver",
        "monolithic",
        "--max-steps",
        "2000",
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("CV_"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn records_and_the_convergence_study_count_every_joint_and_motoneuron() {
    let dir = scratch_dir("any-leg");
    let run = dir.join("run");
    succeed(&[
        "run",
        &fti(),
        "--out",
        run.to_str().unwrap(),
        "--t-end-ms",
        "50",
    ]);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("run.json")).unwrap()).unwrap();
    let counts: Vec<(String, u64)> = record["solver"]["instances"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            (
                i["kind"].as_str().unwrap().to_string(),
                i["count"].as_u64().unwrap(),
            )
        })
        .collect();
    let want = [("network", 1), ("motoneurons", 6), ("joints", 3)];
    assert_eq!(
        counts,
        want.map(|(k, n)| (k.to_string(), n)).to_vec(),
        "the three-joint leg runs six motoneuron and three joint instances"
    );
    // The per-instance statistics agree with the counts.
    assert_eq!(
        record["solver_stats_per_instance"]
            .as_array()
            .unwrap()
            .len(),
        10
    );
    let conv = dir.join("conv");
    let out = succeed(&[
        "convergence",
        &fti(),
        "--out",
        conv.to_str().unwrap(),
        "--t-end-ms",
        "150",
        "--solver",
        "monolithic",
        "--method",
        "bdf",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("comparing 6 motoneurons' onsets and 3 joint angles"),
        "{text}"
    );
    let csv = std::fs::read_to_string(conv.join("convergence.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("# format stickleg-convergence/2"));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "angle_dev_max_deg")
        .unwrap();
    // The setup's name is a quoted field with commas: count from the end.
    let from_end = header.len() - col;
    let rows: Vec<Vec<&str>> = lines.map(|l| l.rsplit(',').collect()).collect();
    assert!(rows[0].last().unwrap().starts_with('"'), "{rows:?}");
    assert_eq!(rows.len(), 7, "six tolerances and the reference");
    let angle = |r: &Vec<&str>| r[from_end - 1].parse::<f64>().unwrap();
    assert!(
        angle(&rows[0]) > angle(&rows[5]),
        "angles converge: {rows:?}"
    );
    assert_eq!(angle(&rows[6]), 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_shard_count_is_checked_by_stickleg_before_any_shard_is_named() {
    let dir = scratch_dir("shards");
    let d = dir.to_str().unwrap();
    let all = dir.join("all");
    let all = all.to_str().unwrap();
    expect_input_error(
        &[
            "batch",
            "merge",
            d,
            "--shards",
            "100000000000",
            "--out",
            all,
        ],
        &["--shards: must be a shard count from 1 to 100000"],
    );
    expect_input_error(
        &["batch", "merge", d, d, "--shards", "2", "--out", all],
        &["--shards: takes the one folder that holds shard-1 … shard-2, got 2 folders"],
    );
    expect_input_error(
        &[
            "batch",
            &forward(),
            "--out",
            all,
            "--shard",
            "1/100000000000",
        ],
        &["--shard 1/100000000000: N must be a shard count from 1 to 100000"],
    );
    // examples/slurm_batch.sh hands N to stickleg instead of expanding
    // `seq 1 N` first (1e11 took some 2 GB before any check).
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/slurm_batch.sh");
    let r = std::process::Command::new("bash")
        .arg(&script)
        .args(["merge", "spec.json", d, "100000000000"])
        .env("STICKLEG", env!("CARGO_BIN_EXE_stickleg"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--shards: must be a shard count from 1 to 100000"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_phases_and_sweep_refuse_what_run_refuses() {
    let dir = scratch_dir("other-faces");
    let x = dir.join("x.xml");
    let x = x.to_str().unwrap();
    let fw = forward();
    for (flag, value, needle) in [
        (
            "--dt-ms",
            "1e-300",
            "output rows, more than the 10000000 accepted",
        ),
        (
            "--t-end-ms",
            "1e308",
            "longer than the longest run accepted",
        ),
        ("--rtol", "10", "must lie in [1e-15, 1), got 10"),
        ("--atol", "1e6", "must be finite, > 0 and < 1, got 1000000"),
    ] {
        expect_input_error(
            &["export", "sbml", &fw, "--out", x, flag, value],
            &[flag, needle],
        );
    }
    assert!(!Path::new(x).exists());
    let o = dir.join("o");
    let o = o.to_str().unwrap();
    expect_input_error(
        &["phases", "--settle-ms", "1e308", "--out", o],
        &["--settle-ms", "longer than the longest run accepted"],
    );
    // A sweep's output step used to panic (capacity overflow).
    expect_input_error(
        &["sweep", "--dt-ms", "1e-300", "--out", o],
        &["--dt-ms", "output rows, more than the 10000000 accepted"],
    );
    assert!(!Path::new(o).exists());
    let _ = std::fs::remove_dir_all(&dir);
}
