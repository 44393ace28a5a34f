//! The `stickleg` binary, driven as a user would.

use std::path::PathBuf;

use crate::common::{scratch, stickleg, succeed};

#[test]
fn sweep_writes_four_csv_files_and_a_table() {
    let dir = scratch("sweep");
    let out = succeed(&["sweep", "--out", dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    for (name, t_sw) in [
        ("pr_stance", 375.0),
        ("pr_swing", 125.0),
        ("ld_up", 187.5),
        ("ld_down", 312.5),
    ] {
        assert!(stdout.contains(name), "table lacks {name}:\n{stdout}");
        let text = std::fs::read_to_string(dir.join(format!("sweep_{name}.csv"))).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("# format stickleg-sweep/1"));
        assert_eq!(
            lines.next(),
            Some("t_ms,angle_deg,velocity_deg_per_s,acceleration_deg_per_s2")
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), (t_sw / 0.5) as usize + 1, "{name}");
        assert_eq!(rows[0][0], 0.0);
        assert_eq!(rows.last().unwrap()[0], t_sw);
        assert!(rows
            .windows(2)
            .all(|w| (w[1][0] - w[0][0] - 0.5).abs() < 1e-9));
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweeps.json")).unwrap()).unwrap();
    assert_eq!(json["sweeps"].as_array().unwrap().len(), 4);
    assert!(json["sundials_version"].as_str().unwrap().starts_with("6."));
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dt_flag_sets_the_output_step() {
    let dir = scratch("dt");
    let out = stickleg(&["sweep", "--out", dir.to_str().unwrap(), "--dt-ms", "2.5"]);
    assert!(out.status.success());
    let text = std::fs::read_to_string(dir.join("sweep_pr_swing.csv")).unwrap();
    assert_eq!(text.lines().count(), 2 + 125 / 5 * 2 + 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Exit status 2 with `needle` on stderr.
fn expect_input_error(args: &[&str], needle: &str) {
    crate::common::expect_input_error(args, &[needle]);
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
    expect_input_error(
        &["sweep", "--out", d, "--inertia-scale", "-1"],
        "--inertia-scale",
    );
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
        &[
            "sweep",
            "--out",
            out_dir.to_str().unwrap(),
            "--model",
            path.to_str().unwrap(),
        ],
        "joints[0].parameters.inertia.value",
    );
    expect_input_error(
        &[
            "sweep",
            "--out",
            out_dir.to_str().unwrap(),
            "--model",
            "/nonexistent.json",
        ],
        "/nonexistent.json",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn describe_lists_the_48_states_then_the_derived_constants() {
    let out = succeed(&["describe"]);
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
    assert_eq!(
        &states[44..],
        [
            "44 alpha rad",
            "45 alpha_dot rad/s",
            "46 beta rad",
            "47 beta_dot rad/s"
        ]
    );
    // Derived constants follow, checked against the paper's printed values.
    let c4: f64 = stdout
        .lines()
        .find(|l| l.starts_with("c4 "))
        .unwrap()
        .split(' ')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert!((c4 - 6.85).abs() < 0.005);
    // A missing model file is bad input (exit 2) and names the path.
    let bad = stickleg(&["describe", "/nonexistent/model.json"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/nonexistent/model.json"));
}

#[test]
fn calibrate_check_prints_the_table_and_exits_0_on_the_reference_model() {
    let out = stickleg(&["calibrate", "--check"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = stdout
        .lines()
        .filter(|l| {
            ["pass ", "FAIL ", "reported "]
                .iter()
                .any(|p| l.starts_with(p))
        })
        .collect();
    assert!(rows.len() >= 40, "{stdout}");
    assert!(
        stdout.contains("LD CPG period") && stdout.contains("IN bench, Backward -> Forward"),
        "{stdout}"
    );
    // MN_ret's adaptation ratio (tests/suite/paper/calibrate.rs, KNOWN_SHORTFALL) is
    // short of the project's own aim: reported, not a failure, so the
    // command exits 0.
    assert!(!rows.iter().any(|r| r.starts_with("FAIL ")), "{stdout}");
    let reported: Vec<&&str> = rows.iter().filter(|r| r.starts_with("reported ")).collect();
    assert_eq!(reported.len(), 1, "{stdout}");
    assert!(reported[0].contains("MN_ret"), "{stdout}");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The record of instance kind `kind` in a run.json's solver block.
fn instance<'a>(run: &'a serde_json::Value, kind: &str) -> &'a serde_json::Value {
    run["solver"]["instances"]
        .as_array()
        .unwrap()
        .iter()
        .find(|i| i["kind"] == kind)
        .unwrap_or_else(|| panic!("no instance {kind}"))
}

/// The value of KiSAO parameter `id` of instance kind `kind` in a run.json.
fn kisao_param(run: &serde_json::Value, kind: &str, id: &str) -> serde_json::Value {
    let params = instance(run, kind)["kisao"]["parameters"]
        .as_array()
        .unwrap();
    params
        .iter()
        .find(|p| p["kisao_id"] == id)
        .unwrap_or_else(|| panic!("{id} missing"))["value"]
        .clone()
}

#[test]
fn run_writes_trace_spikes_and_run_json() {
    let dir = scratch("run");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    succeed(&[
        "run",
        scenario,
        "--out",
        dir.to_str().unwrap(),
        "--t-end-ms",
        "300",
    ]);
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().next(), Some("# format stickleg-trace/1"));
    let header: Vec<&str> = trace.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(&header[..4], ["t_ms", "alpha_deg", "beta_deg", "C1.V"]);
    assert_eq!(header.len(), 3 + 48 + 9);
    assert_eq!(header[header.len() - 1], "trigger");
    assert_eq!(trace.lines().count(), 2 + 601, "rows 0, 0.5, ..., 300 ms");
    let spikes = std::fs::read_to_string(dir.join("spikes.csv")).unwrap();
    let mut spike_lines = spikes.lines();
    assert_eq!(spike_lines.next(), Some("# format stickleg-spikes/1"));
    assert_eq!(spike_lines.next(), Some("neuron,t_ms"));
    assert!(spikes
        .lines()
        .skip(2)
        .all(|l| ["MN_pro", "MN_ret", "MN_lev", "MN_dep"].contains(&l.split(',').next().unwrap())));
    let text = std::fs::read_to_string(dir.join("run.json")).unwrap();
    let run: serde_json::Value = serde_json::from_str(&text).unwrap();
    // run.json reads back into the type that wrote it, losing nothing but
    // the format tag and the file list the output set adds.
    let typed: stickleg::session::record::RunRecord = serde_json::from_str(&text).unwrap();
    let mut rest = run.clone();
    let fields = rest.as_object_mut().unwrap();
    fields.remove("format");
    fields.remove("files");
    assert_eq!(serde_json::to_value(&typed).unwrap(), rest);
    assert_eq!(run["model"]["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(run["scenario"]["sha256"].as_str().unwrap().len(), 64);
    assert!(run["solver_stats"]["steps"].as_i64().unwrap() > 0);
    assert!(run["metrics"]["step_period_ms"].is_object());
    assert_eq!(
        run["sundials_version"].as_str().unwrap().split('.').next(),
        Some("6")
    );
    // Each instance kind's algorithm in KiSAO terms: the default setup is
    // partitioned, the network CVODE Adams-Moulton with fixed-point
    // (functional) iteration at 1/100 of the tolerances, the motoneurons
    // (at 30 times them) and the joints ARKODE's ERKStep of order 5.
    assert_eq!(run["solver"]["integration"], "partitioned");
    assert_eq!(run["solver"]["lead_ms"], 5.0);
    assert_eq!(run["solver"]["restart_joints_at_onsets"], true);
    let network = instance(&run, "network");
    assert_eq!(network["count"], 1);
    assert_eq!(network["kisao"]["algorithm"]["kisao_id"], "KISAO:0000019");
    assert_eq!(network["kisao"]["method"]["kisao_id"], "KISAO:0000280");
    assert_eq!(network["options"]["rtol"], 1e-9);
    assert_eq!(network["options"]["nonlinear"]["kind"], "fixed_point");
    assert_eq!(network["max_order"], 12);
    let param = |kind: &str, id: &str| kisao_param(&run, kind, id);
    assert_eq!(param("network", "KISAO:0000209"), 1e-9);
    assert_eq!(param("network", "KISAO:0000476"), "Functional");
    assert_eq!(param("network", "KISAO:0000477"), "none");
    assert_eq!(param("network", "KISAO:0000219"), 12, "maximum Adams order");
    assert_eq!(
        param("network", "KISAO:0000211")["mV"],
        1e-8,
        "absolute tolerance per unit"
    );
    for (kind, count, rtol, atol_mv) in [("motoneurons", 4, 3e-6, 3e-5), ("joints", 2, 1e-7, 1e-6)]
    {
        let i = instance(&run, kind);
        assert_eq!(i["count"], count, "{kind}");
        assert_eq!(
            i["kisao"]["algorithm"]["kisao_id"], "KISAO:0000064",
            "{kind}"
        );
        assert_eq!(i["erk"]["order"], 5, "{kind}");
        assert_eq!(i["max_order"], 5, "{kind}");
        let close =
            |v: &serde_json::Value, want: f64| (v.as_f64().unwrap() / want - 1.0).abs() < 1e-12;
        assert!(
            close(&i["erk"]["rtol"], rtol),
            "{kind}: {}",
            i["erk"]["rtol"]
        );
        assert!(close(&param(kind, "KISAO:0000209"), rtol), "{kind}");
        assert!(
            close(&param(kind, "KISAO:0000211")["mV"], atol_mv),
            "{kind}"
        );
    }

    // Another setup is named as such.
    succeed(&[
        "run",
        scenario,
        "--out",
        dir.to_str().unwrap(),
        "--t-end-ms",
        "50",
        "--method",
        "bdf",
        "--linear-solver",
        "klu",
        "--atol",
        "1e-7",
        "--solver",
        "monolithic",
    ]);
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["solver"]["integration"], "monolithic");
    assert!(run["solver"].get("lead_ms").is_none());
    let leg = instance(&run, "leg");
    assert_eq!(leg["kisao"]["method"]["kisao_id"], "KISAO:0000288");
    let param = |id: &str| kisao_param(&run, "leg", id);
    assert_eq!(param("KISAO:0000476"), "Newton");
    assert_eq!(param("KISAO:0000477"), "KLU");
    assert_eq!(param("KISAO:0000211"), 1e-7);
    assert_eq!(param("KISAO:0000220"), 5, "maximum BDF order");
    assert_eq!(leg["options"]["jacobian"], "analytic");
    assert!(run["solver_stats"]["jac_evals"].as_i64().unwrap() > 0);
}

/// A run's record states its setup so fully that `--setup-from` runs it
/// again to the byte: a partitioned run with every kind of flag changed,
/// and a monolithic one.
#[test]
fn a_recorded_setup_runs_again_byte_for_byte() {
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    let cases: [&[&str]; 3] = [
        &[
            "--rtol",
            "3e-7",
            "--atol-mv",
            "2e-6",
            "--instance",
            "joints=bdf+newton+dense",
            "--instance",
            "network=adams+fixed-point@0.05",
            "--lead-ms",
            "3",
            "--no-joint-restart",
            "--max-steps",
            "50000",
        ],
        &[
            "--solver",
            "monolithic",
            "--method",
            "bdf",
            "--atol",
            "1e-8",
        ],
        &[
            "--instance",
            "motoneurons=erk5@30",
            "--instance",
            "joints=erk4",
        ],
    ];
    for (k, flags) in cases.iter().enumerate() {
        let first = scratch(&format!("setup-from-{k}"));
        let again = scratch(&format!("setup-from-{k}-again"));
        let mut args = vec!["run", scenario, "--out", first.to_str().unwrap()];
        args.extend(["--t-end-ms", "150"]);
        args.extend(flags.iter());
        succeed(&args);
        let record = first.join("run.json");
        succeed(&[
            "run",
            scenario,
            "--out",
            again.to_str().unwrap(),
            "--t-end-ms",
            "150",
            "--setup-from",
            record.to_str().unwrap(),
        ]);
        for f in ["trace.csv", "spikes.csv"] {
            assert!(
                std::fs::read(first.join(f)).unwrap() == std::fs::read(again.join(f)).unwrap(),
                "{flags:?}: {f} differs"
            );
        }
        let read = |d: &std::path::Path| -> serde_json::Value {
            serde_json::from_str(&std::fs::read_to_string(d.join("run.json")).unwrap()).unwrap()
        };
        let solver = read(&first)["solver"].clone();
        assert_eq!(solver, read(&again)["solver"], "{flags:?}");
        if k == 0 {
            assert_eq!(solver["lead_ms"], 3.0);
            assert_eq!(solver["restart_joints_at_onsets"], false);
            assert_eq!(
                instance(&read(&first), "network")["options"]["rtol"],
                3e-7 * 0.05
            );
        }
        if k == 2 {
            let run = read(&first);
            let mn = instance(&run, "motoneurons");
            assert_eq!(mn["erk"]["order"], 5);
            assert_eq!(mn["max_order"], 5);
            assert!(mn.get("options").is_none(), "{mn}");
            assert_eq!(mn["kisao"]["algorithm"]["kisao_id"], "KISAO:0000064");
            assert_eq!(instance(&run, "joints")["erk"]["order"], 4);
            // @30 scales the common tolerances (the network runs at 1/100).
            let common = instance(&run, "network")["options"]["rtol"]
                .as_f64()
                .unwrap()
                / 0.01;
            let rtol = mn["erk"]["rtol"].as_f64().unwrap();
            assert!(
                (rtol / (30.0 * common) - 1.0).abs() < 1e-12,
                "{rtol} {common}"
            );
        }
        // The setup cannot be mixed with other solver flags.
        crate::common::expect_input_error(
            &[
                "run",
                scenario,
                "--out",
                again.to_str().unwrap(),
                "--setup-from",
                record.to_str().unwrap(),
                "--rtol",
                "1e-6",
            ],
            &["--setup-from", "drop the other solver flags"],
        );
        std::fs::remove_dir_all(&first).unwrap();
        std::fs::remove_dir_all(&again).unwrap();
    }
    crate::common::expect_input_error(
        &[
            "run",
            scenario,
            "--out",
            "/tmp/x",
            "--setup-from",
            "/dev/zero",
        ],
        &["--setup-from /dev/zero", "character device"],
    );
}

#[test]
fn contradictory_solver_flags_exit_2_naming_the_flag() {
    let dir = scratch("solverflags");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    let cases: [(&[&str], &str); 5] = [
        (
            &["--nonlinear", "fixed-point", "--linear-solver", "klu"],
            "--linear-solver",
        ),
        (
            &["--linear-solver", "klu", "--jacobian", "finite-difference"],
            "--jacobian",
        ),
        (&["--nonlinear", "newton", "--anderson", "3"], "--anderson"),
        (&["--atol", "1e-7", "--atol-mv", "1e-5"], "--atol"),
        (&["--atol-gate", "-1"], "--atol-gate"),
    ];
    for (flags, named) in cases {
        let mut args = vec![
            "run",
            scenario,
            "--out",
            dir.to_str().unwrap(),
            "--t-end-ms",
            "10",
        ];
        args.extend_from_slice(flags);
        let out = stickleg(&args);
        assert_eq!(out.status.code(), Some(2), "{flags:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(named), "{flags:?}: {err}");
    }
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
    let out = stickleg(&[
        "run",
        bad.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("commands[1].t_ms"), "{err}");
    v["commands"] = serde_json::json!([{"t_ms": 0, "direction": "sideways"}]);
    std::fs::write(&bad, v.to_string()).unwrap();
    let out = stickleg(&[
        "run",
        bad.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("commands[0].direction"));
    let out = stickleg(&[
        "run",
        "/nonexistent.json",
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let out = stickleg(&[
        "run",
        &format!("{models}/forward.json"),
        "--out",
        dir.join("o").to_str().unwrap(),
        "--dt-ms",
        "-1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--dt-ms"));
}

#[test]
fn convergence_and_bench_commands_run() {
    let dir = scratch("convergence");
    let fw = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    succeed(&[
        "convergence",
        fw,
        "--out",
        dir.to_str().unwrap(),
        "--t-end-ms",
        "200",
    ]);
    let csv = std::fs::read_to_string(dir.join("convergence.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(2)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(
        rows.len(),
        6 * 6 + 1,
        "six setups at six tolerances, and the reference"
    );
    // For every setup, spike times approach the reference as the tolerance tightens.
    let dt: Vec<f64> = rows.iter().map(|r| r[5].parse().unwrap()).collect();
    for (k, setup) in dt[..36].chunks(6).enumerate() {
        assert!(setup[0] > setup[5], "setup {}: {setup:?}", rows[6 * k][0]);
    }
    assert_eq!(rows[36][0], "reference");
    assert_eq!(dt[36], 0.0);
    let bench = succeed(&[
        "bench",
        fw,
        "--t-end-ms",
        "200",
        "--repeat",
        "1",
        "--no-output",
    ]);
    let text = String::from_utf8_lossy(&bench.stdout);
    for needle in [
        "wall time",
        "steps",
        "RHS evaluations",
        "root evaluations",
        "ReInits",
        "time in RHS",
        "CVODE itself",
    ] {
        assert!(text.contains(needle), "{text}");
    }
}

/// A run of forward walking to compare: (trace.csv, spikes.csv) of 200 ms.
fn short_run(name: &str, extra: &[&str]) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    let mut args = vec![
        "run",
        scenario,
        "--out",
        dir.to_str().unwrap(),
        "--t-end-ms",
        "200",
    ];
    args.extend_from_slice(extra);
    let out = stickleg(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (dir.join("trace.csv"), dir.join("spikes.csv"))
}

#[test]
fn compare_passes_a_file_against_itself_and_fails_a_perturbed_copy() {
    let (trace, spikes) = short_run("compare", &[]);
    let t = trace.to_str().unwrap();
    let out = succeed(&["compare", t, t]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("alpha_deg") && table.contains("MN_dep.V") && !table.contains("FAIL"),
        "{table}"
    );

    // Shift one value of one column: that column, and only it, fails.
    let text = std::fs::read_to_string(&trace).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // (line 0 is the format line, line 1 the header: line 201 is row 200)
    let row: Vec<String> = lines[201].split(',').map(str::to_string).collect();
    let beta: f64 = row[2].parse().unwrap();
    let mut row = row;
    row[2] = (beta + 1.0).to_string();
    lines[201] = row.join(",");
    let perturbed = trace.with_file_name("perturbed.csv");
    std::fs::write(&perturbed, lines.join("\n") + "\n").unwrap();
    let out = stickleg(&["compare", t, perturbed.to_str().unwrap(), "--json"]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("1 of 59 columns beyond tolerance"));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let failed: Vec<&str> = json["columns"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["pass"] == false)
        .map(|c| c["column"].as_str().unwrap())
        .collect();
    assert_eq!(failed, ["beta_deg"]);
    let beta_col = json["columns"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["column"] == "beta_deg")
        .unwrap();
    assert!((beta_col["max_abs_error"].as_f64().unwrap() - 1.0).abs() < 1e-9);
    assert_eq!(
        beta_col["at_ms"].as_f64().unwrap(),
        99.5,
        "row 200 is t = 99.5 ms"
    );

    // --columns restricts the check; the perturbed column left out passes.
    let out = stickleg(&[
        "compare",
        t,
        perturbed.to_str().unwrap(),
        "--columns",
        "alpha_deg,*.V",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );

    // Spike files: against itself, and with one onset moved by 0.2 ms.
    let s = spikes.to_str().unwrap();
    assert!(stickleg(&["compare", s, s]).status.success());
    let text = std::fs::read_to_string(&spikes).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let (n, t0) = lines[5].split_once(',').unwrap();
    lines[5] = format!("{n},{}", t0.parse::<f64>().unwrap() + 0.2);
    let moved = spikes.with_file_name("moved.csv");
    std::fs::write(&moved, lines.join("\n") + "\n").unwrap();
    let out = stickleg(&["compare", s, moved.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAIL"));
    assert!(stickleg(&[
        "compare",
        s,
        moved.to_str().unwrap(),
        "--onset-tol-ms",
        "0.25"
    ])
    .status
    .success());
}

#[test]
fn compare_checks_a_second_integrator() {
    // The README's example: Adams-Moulton against BDF, both at rtol 1e-9.
    let (bdf, bdf_spikes) = short_run("bdf", &["--rtol", "1e-9", "--atol", "1e-9"]);
    let (adams, adams_spikes) = short_run(
        "adams",
        &["--rtol", "1e-9", "--atol", "1e-9", "--method", "adams"],
    );
    let out = stickleg(&[
        "compare",
        bdf.to_str().unwrap(),
        adams.to_str().unwrap(),
        "--rtol",
        "1e-4",
        "--atol",
        "1e-2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = stickleg(&[
        "compare",
        bdf_spikes.to_str().unwrap(),
        adams_spikes.to_str().unwrap(),
        "--onset-tol-ms",
        "0.001",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    // A tolerance 10^4 times looser does not pass at these settings.
    let (loose, _) = short_run("loose", &["--rtol", "1e-5", "--atol", "1e-5"]);
    let out = stickleg(&[
        "compare",
        bdf.to_str().unwrap(),
        loose.to_str().unwrap(),
        "--rtol",
        "1e-4",
        "--atol",
        "1e-2",
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn compare_rejects_bad_input_with_exit_2() {
    let dir = scratch("compare-bad");
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good = write("good.csv", "t_ms,x\n0,1\n1,2\n");
    let bad = write("bad.csv", "t_ms,x\n0,1\n1,oops\n");
    let spikes = write("spikes.csv", "neuron,t_ms\nMN_pro,1\n");
    let later = write("later.csv", "t_ms,x\n5,1\n6,2\n");
    expect_input_error(
        &["compare", &good, &bad],
        "bad.csv:3, column x: must be a finite number, got `oops`",
    );
    expect_input_error(&["compare", &good, &spikes], "compare files of one kind");
    expect_input_error(&["compare", &good, &later], "share no time");
    expect_input_error(
        &["compare", &good, &good, "--rtol", "-1"],
        "--rtol: must be finite and ≥ 0",
    );
    expect_input_error(
        &["compare", &good, &good, "--atol", "0"],
        "--atol: must be finite and > 0",
    );
    expect_input_error(
        &["compare", &good, &good, "--columns", "nothing"],
        "no column to compare",
    );
    expect_input_error(
        &["compare", &good, "/nonexistent/x.csv"],
        "/nonexistent/x.csv: cannot read",
    );
}

#[test]
fn replicate_writes_figures_and_a_complete_report() {
    let dir = scratch("replicate");
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/models");
    let out = stickleg(&[
        "replicate",
        "--out",
        dir.to_str().unwrap(),
        "--models",
        models,
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{}",
        stdout,
        String::from_utf8_lossy(&out.stderr)
    );
    // stderr is not a terminal here, so no progress bar.
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("targets pass") && stdout.contains("REPORT.md"),
        "{stdout}"
    );

    for fig in ["fig5", "fig5_ld", "fig6", "fig7", "fig10", "fig11"] {
        let png = std::fs::read(dir.join(format!("{fig}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{fig}.png");
        let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
        assert!(width >= 1000, "{fig}.png is {width} px wide");
        let svg = std::fs::read_to_string(dir.join(format!("{fig}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("polyline"),
            "{fig}.svg"
        );
    }
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    for run in ["forward", "backward", "switch_fb", "switch_bf"] {
        for f in ["trace.csv", "spikes.csv", "run.json"] {
            assert!(dir.join(run).join(f).is_file(), "{run}/{f}");
        }
        // One animated view per scenario, linked from the report (the
        // browser tests of the page are in tests/suite/commands/view.rs).
        let view = std::fs::read_to_string(dir.join(format!("views/{run}.html"))).unwrap();
        assert!(
            view.contains("\"format\":\"stickleg-view/1\""),
            "views/{run}.html"
        );
        assert!(
            report.contains(&format!("](views/{run}.html")),
            "REPORT.md does not link views/{run}.html"
        );
    }
    assert!(dir.join("sweeps/sweep_pr_stance.csv").is_file());
    let phases = std::fs::read_to_string(dir.join("phases/phases.csv")).unwrap();
    assert_eq!(
        phases.lines().count(),
        2 + 2 * 8,
        "format, header, 8 phases each way"
    );

    // Every row of the target table has a value and a verdict; every
    // target of every run.json is in it.
    let section =
        &report[report.find("## Targets").unwrap()..report.find("## Provenance").unwrap()];
    let rows: Vec<&str> = section
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| figure"))
        .collect();
    let mut expected = 4 + 1 + 1 + 3 + 2; // sweeps, retraction share, wall time, CPG identity, phase study
    for run in ["forward", "backward", "switch_fb", "switch_bf"] {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(run).join("run.json")).unwrap())
                .unwrap();
        let targets = j["targets"].as_array().unwrap();
        assert!(!targets.is_empty(), "{run}");
        for t in targets {
            let name = t["name"].as_str().unwrap().replace('|', "\\|");
            assert!(
                rows.iter().any(|r| r.contains(&name)),
                "{run}: `{name}` not in REPORT.md"
            );
        }
        expected += targets.len();
    }
    assert_eq!(rows.len(), expected, "target rows in REPORT.md");
    for r in &rows {
        let verdict = r.trim_end_matches('|').rsplit('|').next().unwrap().trim();
        assert!(
            ["pass", "**finding**", "reported"].contains(&verdict),
            "{r}"
        );
        assert!(!r.contains("NaN"), "{r}");
    }
    // The verdicts as data: replicate.json's targets, nothing failing, and
    // the PR swing sweep a finding about the paper (its printed moduli).
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("replicate.json")).unwrap())
            .unwrap();
    let targets = record["targets"].as_array().unwrap();
    assert_eq!(targets.len(), rows.len());
    let findings: Vec<&serde_json::Value> = targets
        .iter()
        .filter(|t| t["verdict"] == "finding")
        .collect();
    assert_eq!(findings.len(), 1, "{findings:?}");
    assert_eq!(findings[0]["id"], "pr_swing_sweep");
    // Target ids are unique, and each has the paper's place.
    let ids: std::collections::BTreeSet<&str> =
        targets.iter().map(|t| t["id"].as_str().unwrap()).collect();
    assert_eq!(ids.len(), targets.len(), "duplicate target ids");
    assert!(targets
        .iter()
        .all(|t| !t["paper"].as_str().unwrap().is_empty()));
    assert!(targets.iter().all(|t| t["verdict"] != "fail"));
    // The README and docs/replication.md quote this tally.
    let n = |v: &str| targets.iter().filter(|t| t["verdict"] == v).count();
    let (pass, reported) = (n("pass"), n("reported"));
    let judged = pass + n("finding") + n("fail");
    let page = |p: &str| {
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/").to_string() + p)
            .unwrap()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
    };
    for (p, sentence) in [
        (
            "README.md",
            format!("checks {judged} targets: {pass} pass, none fails"),
        ),
        ("README.md", format!("{reported} more are reported")),
        (
            "docs/replication.md",
            format!("{pass} of {judged} targets pass, none fails"),
        ),
        ("docs/replication.md", format!("{reported} are reported")),
    ] {
        assert!(page(p).contains(&sentence), "{p} does not say `{sentence}`");
    }
    // A wall time is shown, never judged: it depends on the machine.
    let wall = targets
        .iter()
        .find(|t| t["id"] == "performance.wall_time")
        .unwrap();
    assert_eq!(wall["verdict"], "reported", "{wall}");
    for section in [
        "## Figures",
        "## Targets",
        "## Provenance",
        "## Solver",
        "KISAO:0000019",
        "SUNDIALS 6.",
    ] {
        assert!(report.contains(section), "REPORT.md lacks {section}");
    }
    replication_md_quotes_this_run(&dir);
    replicate_again_under_load(&dir, targets);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// docs/replication.md's figures of the switches and the phase study are
/// the ones this replication gives (phases.csv, the switch reports).
fn replication_md_quotes_this_run(dir: &std::path::Path) {
    let page = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/replication.md"))
        .unwrap();
    let phases = std::fs::read_to_string(dir.join("phases/phases.csv")).unwrap();
    let transitions: Vec<String> = phases
        .lines()
        .skip(2)
        .filter(|l| l.starts_with("Forward,Backward"))
        .map(|l| {
            format!(
                "{:.0}",
                l.split(',').nth(6).unwrap().parse::<f64>().unwrap()
            )
        })
        .collect();
    let switch = |run: &str| -> serde_json::Value {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(run).join("run.json")).unwrap())
                .unwrap();
        j["switches"][0].clone()
    };
    let (fb, bf) = (switch("switch_fb"), switch("switch_bf"));
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    for quoted in [
        format!(
            "| transition, either direction [ms] | {} |",
            transitions.join(" | ")
        ),
        format!(
            "| new pattern | within the step | {:.0} ms ({:.2} of a period) |",
            f(&fb, "transition_ms"),
            f(&fb, "transition_periods")
        ),
        format!(
            "retractor pause {:.3} periods",
            f(&bf, "retractor_pause_periods")
        ),
        format!(
            "{:.0} retractor spikes at the switch (a stance burst has {:.0})",
            f(&fb, "retractor_spikes_before_in_phase") + f(&fb, "retractor_spikes_rest_of_phase"),
            f(&fb, "retractor_spikes_previous_phase")
        ),
        format!("{:.2} ms before and after", f(&fb, "period_before_ms")),
    ] {
        assert!(
            page.contains(&quoted),
            "docs/replication.md does not say `{quoted}`"
        );
    }
}

/// The load helper leaves nothing running: its shell loops end with it
/// (a loop left spinning would slow every later test and hold the output
/// pipe of whoever ran `cargo test`).
#[test]
fn cpu_load_ends_its_loops_when_dropped() {
    let load = crate::common::CpuLoad::start(2);
    let mut loops = Vec::new();
    for _ in 0..100 {
        loops = load.loops();
        if loops.len() == 2 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert_eq!(loops.len(), 2, "two shell loops under timeout");
    drop(load);
    // Gone, or a zombie until init reaps it: never running.
    for pid in loops {
        std::thread::sleep(std::time::Duration::from_millis(50));
        let state = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        let running = state
            .rsplit(')')
            .next()
            .and_then(|r| r.split_whitespace().next())
            .is_some_and(|s| s != "Z");
        assert!(!running, "shell loop {pid} still runs: {state}");
    }
}

/// replicate with both cores kept busy by two other processes: exit 0 and
/// every target's verdict and value as in the run without the load (only
/// the wall time's shown text may differ).
fn replicate_again_under_load(first: &std::path::Path, targets: &[serde_json::Value]) {
    let dir = first.with_file_name(format!(
        "{}-loaded",
        first.file_name().unwrap().to_string_lossy()
    ));
    let load = crate::common::CpuLoad::start(2);
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/models");
    let args = [
        "replicate",
        "--out",
        dir.to_str().unwrap(),
        "--models",
        models,
    ];
    succeed(&args);
    drop(load);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("replicate.json")).unwrap())
            .unwrap();
    let loaded = record["targets"].as_array().unwrap();
    assert_eq!(loaded.len(), targets.len());
    for (a, b) in targets.iter().zip(loaded) {
        assert_eq!(
            (&a["id"], &a["verdict"], &a["value"]),
            (&b["id"], &b["verdict"], &b["value"]),
            "under load"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Writes `rows` (header first) as a trace file next to `like` and returns its path.
fn write_trace(like: &std::path::Path, name: &str, header: &str, rows: &[Vec<String>]) -> PathBuf {
    let path = like.with_file_name(name);
    let mut text = format!("{header}\n");
    for r in rows {
        text.push_str(&r.join(","));
        text.push('\n');
    }
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn compare_cannot_be_passed_by_a_broken_file() {
    let (trace, _) = short_run("compare-broken", &[]);
    let text = std::fs::read_to_string(&trace).unwrap();
    let header = text.lines().nth(1).unwrap().to_string();
    let rows: Vec<Vec<String>> = text
        .lines()
        .skip(2)
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let col = |name: &str| header.split(',').position(|h| h == name).unwrap();
    let t = trace.to_str().unwrap();
    let fails = |other: &PathBuf, extra: &[&str], says: &str| {
        let mut args = vec!["compare", t, other.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = stickleg(&args);
        let all = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.status.code(), Some(1), "{other:?} {extra:?}: {all}");
        assert!(all.contains(says), "{other:?}: expected {says:?} in {all}");
    };
    // Cut in half: the reference's second half is not covered.
    let half = write_trace(&trace, "half.csv", &header, &rows[..rows.len() / 2]);
    fails(&half, &[], "ends");
    // It passes only when a partial file is asked for.
    assert!(
        stickleg(&["compare", t, half.to_str().unwrap(), "--allow-partial"])
            .status
            .success()
    );
    // 50 ms missing in the middle.
    let gap: Vec<Vec<String>> = rows
        .iter()
        .filter(|r| !(100.0..150.0).contains(&r[0].parse::<f64>().unwrap()))
        .cloned()
        .collect();
    fails(
        &write_trace(&trace, "gap.csv", &header, &gap),
        &[],
        "gap from 99.5 to 150",
    );
    // One row of C1.V off by 0.5 mV: the WRMS over 401 rows stays below 1
    // (at most 0.5 / (1e-3 + 1e-3 · 30) / √401 = 0.8), its largest weighted
    // error (over 8) does not.
    let mut one = rows.clone();
    let j = col("C1.V");
    one[300][j] = (one[300][j].parse::<f64>().unwrap() + 0.5).to_string();
    let out = stickleg(&[
        "compare",
        t,
        write_trace(&trace, "one.csv", &header, &one)
            .to_str()
            .unwrap(),
        "--columns",
        "C1.V",
        "--wrms-only",
    ]);
    assert!(out.status.success(), "the mean alone hides one bad row");
    fails(
        &write_trace(&trace, "one.csv", &header, &one),
        &["--columns", "C1.V"],
        "FAIL",
    );
    // Ten trigger rows flipped.
    let mut flipped = rows.clone();
    let k = col("trigger");
    for i in (0..10).map(|i| 20 + 35 * i) {
        flipped[i][k] = if flipped[i][k] == "1" {
            "0".into()
        } else {
            "1".into()
        };
    }
    fails(
        &write_trace(&trace, "flipped.csv", &header, &flipped),
        &["--columns", "trigger"],
        "switches",
    );
    // A correct file passes: the same run with the other solver, at the same sampling...
    let (mono, _) = short_run("compare-mono", &["--solver", "monolithic"]);
    let out = stickleg(&[
        "compare",
        t,
        mono.to_str().unwrap(),
        "--columns",
        "alpha_deg,beta_deg,C*.V,trigger",
        "--rtol",
        "1e-3",
        "--atol",
        "1e-2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    // ... and a coarser one (every 2 ms) on its smooth columns, with a
    // tolerance above its linear-interpolation error (h²/8 · |α''|, 0.05°
    // in the fast first milliseconds).
    let coarse: Vec<Vec<String>> = rows.iter().step_by(4).cloned().collect();
    let coarse = write_trace(&trace, "coarse.csv", &header, &coarse);
    let out = stickleg(&[
        "compare",
        t,
        coarse.to_str().unwrap(),
        "--columns",
        "alpha_deg,beta_deg",
        "--atol",
        "0.1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn the_state_at_t_end_is_written_even_off_the_output_grid() {
    let dir = scratch("tend");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    succeed(&[
        "run",
        scenario,
        "--out",
        dir.to_str().unwrap(),
        "--t-end-ms",
        "10",
        "--dt-ms",
        "3",
        "--no-metrics",
    ]);
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let times: Vec<&str> = trace
        .lines()
        .skip(2)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(times, ["0", "3", "6", "9", "10"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_model_without_what_the_closed_loop_needs_is_refused_before_any_file() {
    let dir = scratch("notrigger");
    std::fs::create_dir_all(&dir).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(stickleg::model::BUILTIN_LEG).unwrap();
    m["drives"]
        .as_array_mut()
        .unwrap()
        .retain(|d| d.get("input").and_then(|i| i.as_str()) != Some("beta_trigger"));
    let model = dir.join("no_trigger.json");
    std::fs::write(&model, m.to_string()).unwrap();
    let out_dir = dir.join("out");
    let out = stickleg(&[
        "run",
        model.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--t-end-ms",
        "10",
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("beta_trigger"));
    assert!(
        !out_dir.exists(),
        "nothing is written for a model that cannot run"
    );
    // The other closed-loop commands refuse it the same way.
    for args in [
        vec![
            "phases",
            "--model",
            model.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ],
        vec![
            "bench",
            model.to_str().unwrap(),
            "--t-end-ms",
            "10",
            "--repeat",
            "1",
        ],
        vec![
            "convergence",
            model.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--t-end-ms",
            "10",
        ],
    ] {
        let out = stickleg(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("beta_trigger"),
            "{args:?}"
        );
        assert!(!out_dir.exists(), "{args:?} wrote {out_dir:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn runaway_work_is_refused_before_it_starts() {
    let dir = scratch("runaway");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    let out = dir.to_str().unwrap();
    expect_input_error(
        &["run", scenario, "--out", out, "--t-end-ms", "1e308"],
        "--max-t-end-ms",
    );
    expect_input_error(
        &[
            "run",
            scenario,
            "--out",
            out,
            "--t-end-ms",
            "500",
            "--dt-ms",
            "1e-9",
        ],
        "--max-rows",
    );
    // Raised limits are honoured.
    succeed(&[
        "run",
        scenario,
        "--out",
        out,
        "--t-end-ms",
        "20",
        "--dt-ms",
        "0.5",
        "--max-rows",
        "41",
        "--no-metrics",
    ]);
    expect_input_error(
        &[
            "run",
            scenario,
            "--out",
            out,
            "--t-end-ms",
            "20",
            "--dt-ms",
            "0.5",
            "--max-rows",
            "40",
        ],
        "--max-rows",
    );
    // A device that never ends is not read to the end.
    if std::path::Path::new("/dev/zero").exists() {
        expect_input_error(&["run", "/dev/zero", "--out", out], "not a regular file");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_too_short_for_the_metrics_says_so_instead_of_printing_nan() {
    let dir = scratch("short");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/models/forward.json");
    let out = succeed(&[
        "run",
        scenario,
        "--out",
        dir.to_str().unwrap(),
        "--t-end-ms",
        "300",
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("not judged"));
    assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
    let json = std::fs::read_to_string(dir.join("run.json")).unwrap();
    assert!(!json.contains("NaN"), "run.json holds NaN");
    let run: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(run["targets_judged"], false);
    let _ = std::fs::remove_dir_all(&dir);
}
