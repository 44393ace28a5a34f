//! The `stickleg` binary, driven as a user would.

use std::path::PathBuf;
use std::process::{Command, Output};

fn stickleg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stickleg")).args(args).output().expect("binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stickleg-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn sweep_writes_four_csv_files_and_a_table() {
    let dir = scratch("sweep");
    let out = stickleg(&["sweep", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    for (name, t_sw) in [("pr_stance", 375.0), ("pr_swing", 125.0), ("ld_up", 187.5), ("ld_down", 312.5)] {
        assert!(stdout.contains(name), "table lacks {name}:\n{stdout}");
        let text = std::fs::read_to_string(dir.join(format!("sweep_{name}.csv"))).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t_ms,angle_deg,velocity_deg_per_s,acceleration_deg_per_s2"));
        let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
        assert_eq!(rows.len(), (t_sw / 0.5) as usize + 1, "{name}");
        assert_eq!(rows[0][0], 0.0);
        assert_eq!(rows.last().unwrap()[0], t_sw);
        assert!(rows.windows(2).all(|w| (w[1][0] - w[0][0] - 0.5).abs() < 1e-9));
    }
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("sweeps.json")).unwrap()).unwrap();
    assert_eq!(json["sweeps"].as_array().unwrap().len(), 4);
    assert!(json["sundials_version"].as_str().unwrap().starts_with("6."));
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dt_flag_sets_the_output_step() {
    let dir = scratch("dt");
    let out = stickleg(&["sweep", "--out", dir.to_str().unwrap(), "--dt-ms", "2.5"]);
    assert!(out.status.success());
    let text = std::fs::read_to_string(dir.join("sweep_pr_swing.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + 125 / 5 * 2 + 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn expect_input_error(args: &[&str], needle: &str) {
    let out = stickleg(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(needle), "{args:?}: stderr `{err}` lacks `{needle}`");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_flags_exit_2_naming_the_flag() {
    let dir = scratch("bad");
    let d = dir.to_str().unwrap();
    expect_input_error(&["sweep", "--out", d, "--dt-ms", "0"], "--dt-ms");
    expect_input_error(&["sweep", "--out", d, "--dt-ms", "NaN"], "--dt-ms");
    expect_input_error(&["sweep", "--out", d, "--dt-ms", "500"], "--dt-ms");
    expect_input_error(&["sweep", "--out", d, "--rtol", "-1e-6"], "--rtol");
    expect_input_error(&["sweep", "--out", d, "--atol", "0"], "--atol");
    expect_input_error(&["sweep", "--out", d, "--inertia-scale", "-1"], "--inertia-scale");
    expect_input_error(&["sweep", "--out", "/proc/stickleg-cannot-exist"], "--out");
    expect_input_error(&["sweep"], "--out");
    assert!(!dir.exists() || std::fs::read_dir(&dir).unwrap().count() == 0);
}

#[test]
fn bad_model_file_exits_2_naming_the_json_path() {
    let dir = scratch("model");
    std::fs::create_dir_all(&dir).unwrap();
    let text = stickleg::model::BUILTIN_LEG.replacen("\"value\": 0.73", "\"value\": -0.73", 1);
    let path = dir.join("bad.json");
    std::fs::write(&path, text).unwrap();
    let out_dir = dir.join("out");
    expect_input_error(
        &["sweep", "--out", out_dir.to_str().unwrap(), "--model", path.to_str().unwrap()],
        "mechanics.pr.inertia.value",
    );
    expect_input_error(&["sweep", "--out", out_dir.to_str().unwrap(), "--model", "/nonexistent.json"], "/nonexistent.json");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn describe_lists_the_48_states_then_the_derived_constants() {
    let out = stickleg(&["describe"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let states: Vec<&str> = stdout.lines().take_while(|l| !l.is_empty()).collect();
    assert_eq!(states.len(), 48);
    for (i, line) in states.iter().enumerate() {
        let fields: Vec<&str> = line.split(' ').collect();
        assert_eq!(fields.len(), 3, "{line}");
        assert_eq!(fields[0], i.to_string());
    }
    assert_eq!(states[0], "0 C1.V mV");
    assert_eq!(states[1], "1 C1.h 1");
    assert!(states.contains(&"28 MN_pro.V mV"), "{states:?}");
    assert!(states.contains(&"31 MN_pro.q 1"));
    assert_eq!(&states[44..], ["44 alpha rad", "45 alpha_dot rad/s", "46 beta rad", "47 beta_dot rad/s"]);
    // Derived constants follow, checked against the paper's printed values.
    let c4: f64 = stdout.lines().find(|l| l.starts_with("c4 ")).unwrap().split(' ').nth(1).unwrap().parse().unwrap();
    assert!((c4 - 6.85).abs() < 0.005);
    // A missing model file is bad input (exit 2) and names the path.
    let bad = stickleg(&["describe", "/nonexistent/model.json"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/nonexistent/model.json"));
}

#[test]
fn calibrate_check_prints_a_passing_table() {
    let out = stickleg(&["calibrate", "--check"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let rows: Vec<&str> = stdout.lines().filter(|l| l.starts_with("pass ") || l.starts_with("FAIL ")).collect();
    assert!(rows.len() >= 20, "{stdout}");
    assert!(rows.iter().all(|r| r.starts_with("pass ")), "{stdout}");
    assert!(stdout.contains("LD CPG period"));
}

#[test]
fn run_writes_trace_spikes_and_run_json() {
    let dir = scratch("run");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    let out = stickleg(&["run", scenario, "--out", dir.to_str().unwrap(), "--t-end-ms", "300"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let header: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[..4], ["t_ms", "alpha_deg", "beta_deg", "C1.V"]);
    assert_eq!(header.len(), 3 + 48 + 9);
    assert_eq!(header[header.len() - 1], "trigger");
    assert_eq!(trace.lines().count(), 1 + 601, "rows 0, 0.5, ..., 300 ms");
    let spikes = std::fs::read_to_string(dir.join("spikes.csv")).unwrap();
    assert_eq!(spikes.lines().next(), Some("neuron,t_ms"));
    assert!(spikes.lines().skip(1).all(|l| ["MN_pro", "MN_ret", "MN_lev", "MN_dep"].contains(&l.split(',').next().unwrap())));
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["model"]["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(run["scenario"]["sha256"].as_str().unwrap().len(), 64);
    assert!(run["solver_stats"]["steps"].as_i64().unwrap() > 0);
    assert!(run["metrics"]["step_period_ms"].is_object());
    assert_eq!(run["sundials_version"].as_str().unwrap().split('.').next(), Some("6"));
}

#[test]
fn bad_scenarios_exit_2_naming_the_place() {
    let dir = scratch("badscenario");
    std::fs::create_dir_all(&dir).unwrap();
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/models");
    let text = std::fs::read_to_string(format!("{models}/forward.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["model"] = serde_json::json!(format!("{models}/leg.json"));
    v["commands"] = serde_json::json!([{"t_ms": 0, "direction": "forward"}, {"t_ms": 99999, "direction": "backward"}]);
    let bad = dir.join("bad.json");
    std::fs::write(&bad, v.to_string()).unwrap();
    let out = stickleg(&["run", bad.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("commands[1].t_ms"), "{err}");
    v["commands"] = serde_json::json!([{"t_ms": 0, "direction": "sideways"}]);
    std::fs::write(&bad, v.to_string()).unwrap();
    let out = stickleg(&["run", bad.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("commands[0].direction"));
    let out = stickleg(&["run", "/nonexistent.json", "--out", dir.join("o").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let out = stickleg(&["run", &format!("{models}/forward.json"), "--out", dir.join("o").to_str().unwrap(), "--dt-ms", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--dt-ms"));
}

#[test]
fn convergence_and_bench_commands_run() {
    let dir = scratch("convergence");
    let fw = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    let out = stickleg(&["convergence", fw, "--out", dir.to_str().unwrap(), "--t-end-ms", "200"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("convergence.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 7, "six tolerances and the reference");
    // Spike times approach the reference as the tolerance tightens.
    let dt: Vec<f64> = rows.iter().map(|r| r[4].parse().unwrap()).collect();
    assert!(dt[0] > dt[5] && dt[6] == 0.0, "{dt:?}");
    let bench = stickleg(&["bench", fw, "--t-end-ms", "200", "--repeat", "1", "--no-output"]);
    assert!(bench.status.success(), "{}", String::from_utf8_lossy(&bench.stderr));
    let text = String::from_utf8_lossy(&bench.stdout);
    for needle in ["wall time", "steps", "RHS evaluations", "root evaluations", "ReInits", "time in RHS", "CVODE itself"] {
        assert!(text.contains(needle), "{text}");
    }
}
