//! Bad input, solver failures and trust: every bad input gets exit status 2
//! and a message naming the place; a failed run keeps its partial data under
//! a partial name; runs are bit-identical; gates and moduli stay in range.

use std::path::Path;

use crate::common::{expect_input_error, models, scratch_dir as scratch, stickleg};

use serde_json::{json, Value};

#[test]
fn run_flags_out_of_range_are_refused_by_name() {
    let dir = scratch("flags");
    let o = dir.join("o");
    let o = o.to_str().unwrap();
    let fw = models().join("forward.json");
    let fw = fw.to_str().unwrap();
    for (flag, value, rule) in [
        ("--rtol", "0", "> 0"),
        ("--rtol", "NaN", "> 0"),
        ("--atol", "-1e-8", "> 0"),
        ("--t-end-ms", "0", "> 0"),
        ("--t-end-ms", "-5", "> 0"),
        ("--t-end-ms", "inf", "> 0"),
        ("--dt-ms", "0", "> 0"),
        ("--dt-ms", "-0.5", "> 0"),
    ] {
        expect_input_error(&["run", fw, "--out", o, flag, value], &[flag, rule]);
    }
    expect_input_error(
        &["run", fw, "--out", o, "--t-end-ms", "10", "--dt-ms", "20"],
        &["--dt-ms", "must not exceed"],
    );
    expect_input_error(
        &["run", fw, "--out", o, "--max-steps", "0"],
        &["--max-steps"],
    );
    // An output folder that cannot be created: its parent is a regular file.
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let under_file = file.join("out");
    expect_input_error(
        &["run", fw, "--out", under_file.to_str().unwrap()],
        &["--out", "cannot create"],
    );
    assert!(!Path::new(o).join("trace.csv").exists(), "nothing was run");
}

/// Writes `v` as a model file and expects `stickleg describe` and `run` to
/// refuse it with exit 2, naming `needle`.
fn refuse_model(dir: &Path, name: &str, text: &str, needle: &str) {
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    expect_input_error(&["describe", p], &[needle]);
    let out = dir.join(format!("out-{name}"));
    expect_input_error(
        &["run", p, "--out", out.to_str().unwrap(), "--t-end-ms", "10"],
        &[needle],
    );
}

#[test]
fn bad_model_files_are_refused_naming_the_json_path() {
    let dir = scratch("models");
    let base: Value = serde_json::from_str(stickleg::model::BUILTIN_LEG).unwrap();
    refuse_model(
        &dir,
        "not-json",
        "{ this is not json",
        "(document)`: key must be a string at line 1 column 3",
    );
    let mut v = base.clone();
    v["joints"][0]["colour"] = json!("red");
    refuse_model(&dir, "unknown", &v.to_string(), "joints[0]");
    let mut v = base.clone();
    v["coupling"].as_object_mut().unwrap().remove("b");
    refuse_model(&dir, "missing", &v.to_string(), "coupling");
    // JSON has no NaN; an overflowing literal is the way to write infinity.
    let text = base
        .to_string()
        .replacen("\"value\":2.5", "\"value\":1e999", 1);
    refuse_model(&dir, "infinite", &text, "joints[0].parameters.r.value");
    let text = base
        .to_string()
        .replacen("\"value\":2.5", "\"value\":NaN", 1);
    refuse_model(&dir, "nan", &text, "joints[0].parameters.r.value");
    let mut v = base.clone();
    v["connections"][0]["g"]["value"] = json!(-10.0);
    refuse_model(&dir, "negative-g", &v.to_string(), "connections[0].g.value");
    let mut v = base.clone();
    v["neuron_types"]["cpg"]["C"]["value"] = json!(-20.0);
    refuse_model(
        &dir,
        "negative-c",
        &v.to_string(),
        "neuron_types.cpg.C.value",
    );
    let mut v = base.clone();
    v["connections"][3]["post"] = json!("C9");
    refuse_model(
        &dir,
        "unknown-neuron",
        &v.to_string(),
        "connections[3].post",
    );
    let mut v = base;
    v["drives"][0]["targets"] = json!(["C1", "IN99"]);
    refuse_model(
        &dir,
        "unknown-target",
        &v.to_string(),
        "drives[0].targets[1]",
    );
}

#[test]
fn a_command_after_the_end_is_refused() {
    let dir = scratch("late-command");
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(models().join("switch_fb.json")).unwrap())
            .unwrap();
    v["model"] = json!(models().join("leg.json").display().to_string());
    v["t_end_ms"] = json!(5000.0);
    let p = dir.join("late.json");
    std::fs::write(&p, v.to_string()).unwrap();
    expect_input_error(
        &[
            "run",
            p.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ],
        &["commands[1].t_ms", "t_end_ms"],
    );
}

#[test]
fn a_failed_run_keeps_partial_data_and_the_earlier_result() {
    let dir = scratch("partial");
    let o = dir.join("o");
    let fw = models().join("forward.json");
    let (fw, od) = (fw.to_str().unwrap(), o.to_str().unwrap());
    let ok = stickleg(&["run", fw, "--out", od, "--t-end-ms", "100"]);
    assert!(ok.status.success());
    let earlier = std::fs::read(o.join("trace.csv")).unwrap();
    // Too few steps allowed per output interval: CV_TOO_MUCH_WORK early on
    // (every instance on CVODE Adams; the event loop steps CVODE one step
    // at a time and counts the steps against --max-steps).
    let bad = stickleg(&[
        "run",
        fw,
        "--out",
        od,
        "--t-end-ms",
        "300",
        "--max-steps",
        "40",
        "--method",
        "adams",
    ]);
    assert_eq!(bad.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("CV_TOO_MUCH_WORK") && err.contains("at t = ") && err.contains("hint:"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(o.join("trace.csv")).unwrap(),
        earlier,
        "the earlier complete trace is intact"
    );
    let partial = std::fs::read_to_string(o.join("trace.partial.csv")).unwrap();
    assert!(partial.starts_with("# format stickleg-trace/1\nt_ms,alpha_deg,beta_deg,C1.V"));
    assert!(partial.lines().count() >= 2, "at least the initial row");
    assert!(std::fs::read_to_string(o.join("spikes.partial.csv"))
        .unwrap()
        .starts_with("# format stickleg-spikes/1\nneuron,t_ms"));
    let note: Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("run.partial.json")).unwrap())
            .unwrap();
    assert_eq!(note["status"], "failed");
    assert!(note["t_reached_ms"].as_f64().unwrap() < 300.0);
    // No temporary file is left behind.
    assert!(std::fs::read_dir(&o).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains(".tmp-")));
    // A later complete run clears the partial files.
    assert!(stickleg(&["run", fw, "--out", od, "--t-end-ms", "100"])
        .status
        .success());
    assert!(
        !o.join("trace.partial.csv").exists()
            && !o.join("run.partial.json").exists()
            && !o.join("spikes.partial.csv").exists()
    );
}

#[test]
fn two_runs_give_identical_files_and_states_stay_in_range() {
    let dir = scratch("identical");
    let fw = models().join("forward.json");
    let (a, b) = (dir.join("a"), dir.join("b"));
    for d in [&a, &b] {
        // The full 14 s forward run, twice.
        let out = stickleg(&["run", fw.to_str().unwrap(), "--out", d.to_str().unwrap()]);
        assert!(out.status.success());
    }
    for f in ["trace.csv", "spikes.csv"] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{f} differs between two runs"
        );
    }
    // run.json too, but for the wall-clock fields.
    let json_of = |d: &Path| {
        let mut v: Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("run.json")).unwrap()).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("wall_time_s");
        o.remove("timing");
        v
    };
    assert_eq!(
        json_of(&a),
        json_of(&b),
        "run.json differs beyond its wall-clock fields"
    );
    // Gating variables in [0, 1] and moduli ≥ 0 at every output step.
    let text = std::fs::read_to_string(a.join("trace.csv")).unwrap();
    let mut lines = text.lines().skip(1);
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let gates: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| [".h", ".h_Na", ".n", ".q"].iter().any(|s| h.ends_with(s)))
        .map(|(i, _)| i)
        .collect();
    let moduli: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("k_"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!((gates.len(), moduli.len()), (14 + 12, 4));
    let mut rows = 0;
    for line in lines {
        let x: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        for &i in &gates {
            assert!(
                (0.0..=1.0).contains(&x[i]),
                "{} = {} at t = {}",
                header[i],
                x[i],
                x[0]
            );
        }
        for &i in &moduli {
            assert!(x[i] >= 0.0, "{} = {} at t = {}", header[i], x[i], x[0]);
        }
        rows += 1;
    }
    assert_eq!(rows, 28_001);
}

#[test]
fn meaningless_results_are_refused_or_flagged() {
    let dir = scratch("meaningless");
    // Too short a settling walk: no cycle to take the command's phase from.
    let ph = dir.join("phases");
    let out = stickleg(&[
        "phases",
        "--settle-ms",
        "300",
        "--phases",
        "1",
        "--after-ms",
        "300",
        "--out",
        ph.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--settle-ms") && err.contains("nothing was written"),
        "{err}"
    );
    assert!(!ph.exists(), "no folder of NaN phases");
    // A run that ends before its switch command says so on the terminal.
    let sw = dir.join("sw");
    let out = stickleg(&[
        "run",
        models().join("switch_fb.json").to_str().unwrap(),
        "--t-end-ms",
        "500",
        "--out",
        sw.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: the command Backward at 7027.1 ms") && err.contains("not applied"),
        "{err}"
    );
}

#[test]
fn a_bad_start_block_is_refused_naming_its_place() {
    let dir = scratch("start");
    let text = std::fs::read_to_string(models().join("forward.json")).unwrap();
    let base: Value = serde_json::from_str(&text).unwrap();
    type Mutation = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Mutation, &[&str])> = vec![
        (
            "unknown",
            Box::new(|v| {
                v["start"]["state"]["XX.V"] = json!(-60.0);
            }),
            &["start.state.XX.V", "must name a state variable"],
        ),
        (
            "missing",
            Box::new(|v| {
                v["start"]["state"].as_object_mut().unwrap().remove("IN3.h");
            }),
            &["start.state.IN3.h", "must be given"],
        ),
        (
            "modulus",
            Box::new(|v| {
                v["start"]["moduli"]["k_lev"] = json!(-1.0);
            }),
            &["start.moduli.k_lev", ">= 0"],
        ),
        (
            "angle",
            Box::new(|v| {
                v["alpha0_deg"] = json!(28.0);
            }),
            &["alpha0_deg", "must be start.state.alpha in degrees"],
        ),
    ];
    for (name, mutate, needles) in cases {
        let mut v = base.clone();
        v["model"] = json!(models().join("leg.json").display().to_string());
        mutate(&mut v);
        let path = dir.join(format!("{name}.json"));
        std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        let out = dir.join(format!("out-{name}"));
        expect_input_error(
            &[
                "run",
                path.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            needles,
        );
        assert!(!out.exists(), "{name}: nothing written");
    }
}

/// An explicit Runge–Kutta follower at tolerances too loose for a spike
/// meets steps whose stages turn non-finite (before the restarts of
/// sim/partitioned/follow.rs the run failed, naming the motoneuron and its
/// integrator); they are taken again, and run.json names the motoneuron
/// and the time. The run default caps the motoneurons' tolerance
/// (sim::setups::MOTONEURON_ERK_RTOL_MAX), and runs.
#[test]
fn a_diverging_explicit_step_is_taken_again_and_reported() {
    let dir = scratch("diverging");
    let fw = models().join("forward.json");
    let loose = [
        "--t-end-ms",
        "2000",
        "--rtol",
        "1e-3",
        "--atol-mv",
        "1e-2",
        "--atol-gate",
        "1e-4",
        "--atol-rad",
        "1e-3",
        "--atol-rad-s",
        "1e-2",
    ];
    let run = |out: &str, extra: &[&str]| {
        let o = dir.join(out);
        let args = [
            &["run", fw.to_str().unwrap(), "--out", o.to_str().unwrap()][..],
            &loose,
            extra,
        ]
        .concat();
        stickleg(&args)
    };
    let bad = run("bad", &["--instance", "motoneurons=erk5@3"]);
    assert!(
        bad.status.success(),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    let record = crate::common::read_json(&dir.join("bad/run.json"));
    let warned = record["solver_warnings_first"].to_string();
    assert!(warned.contains("taken again"), "{warned}");
    assert!(
        ["MN_pro", "MN_ret", "MN_lev", "MN_dep"]
            .iter()
            .any(|m| warned.contains(&format!("by {m} at t = "))),
        "{warned}"
    );
    let default = run("default", &[]);
    assert!(
        default.status.success(),
        "{}",
        String::from_utf8_lossy(&default.stderr)
    );
}
