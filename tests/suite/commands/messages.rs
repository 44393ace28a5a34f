//! What run, settle and sensitivity say about odd input: a model without
//! the paper's IN2, a stiff parameter set under fixed-point iteration,
//! messages that name the real cause, runs too short to judge.

use crate::common::{edited, read_json, rename_neuron};
use crate::common::{expect_input_error, scratch_dir, stickleg, succeed};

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
    let fw = crate::common::models().join("forward.json");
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
    bytes.extend(std::fs::read(crate::common::models().join("leg.json")).unwrap());
    std::fs::write(&bom, bytes).unwrap();
    expect_input_error(&["describe", bom.to_str().unwrap()], &["byte-order mark"]);
    let r = stickleg(&["run", fw, "--out", &out, "--t-end-ms", "-1e308"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("-1e308") && err.len() < 200, "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// With runs too short to judge a target, sensitivity reported every
/// moved parameter as "0 and not moved"; now it says the runs are too
/// short.
#[test]
fn sensitivity_says_when_its_runs_are_too_short_to_judge() {
    let dir = scratch_dir("sensitivity-short");
    let models = crate::common::models().display().to_string();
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
