//! `stickleg batch`: designs, paths, shards and their merge, resuming
//! after a kill.

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use crate::common::{bin, expect_input_error, models, scratch_dir, stickleg, succeed};
use stickleg::sim::studies::batch::{self, BatchSpec, Design, Vary};

fn vary(path: &str, values: Option<Vec<f64>>, range: Option<(f64, f64)>) -> Vary {
    Vary {
        path: path.into(),
        values,
        min: range.map(|r| r.0),
        max: range.map(|r| r.1),
    }
}

fn spec(vary: Vec<Vary>, design: Design) -> BatchSpec {
    BatchSpec {
        format: batch::BATCH_FORMAT.into(),
        name: "test".into(),
        description: String::new(),
        scenario: models().join("forward.json").display().to_string(),
        t_end_ms: Some(1200.0),
        vary,
        design,
    }
}

fn write_spec(dir: &Path, s: &BatchSpec) -> String {
    let path = dir.join("spec.json");
    std::fs::write(&path, serde_json::to_string_pretty(s).unwrap()).unwrap();
    path.display().to_string()
}

#[test]
fn designs_give_their_runs_with_stable_distinct_ids() {
    let grid = spec(
        vec![
            vary("a", Some(vec![1.0, 2.0]), None),
            vary("b", Some(vec![3.0, 4.0, 5.0]), None),
        ],
        Design::Grid,
    );
    grid.check("g").unwrap();
    let runs = grid.runs(|_| 0.0);
    assert_eq!(runs.len(), 6);
    assert_eq!(
        runs[1].overrides,
        [("a".to_string(), 1.0), ("b".to_string(), 4.0)]
    );
    let ids: std::collections::BTreeSet<_> = runs.iter().map(|r| r.id.clone()).collect();
    assert_eq!(ids.len(), 6);
    assert_eq!(
        runs,
        grid.runs(|_| 0.0),
        "the same design gives the same ids"
    );

    // A Latin hypercube puts one sample in each stratum of each range.
    let lhs = spec(
        vec![
            vary("a", None, Some((0.0, 10.0))),
            vary("b", None, Some((-1.0, 1.0))),
        ],
        Design::LatinHypercube {
            samples: 8,
            seed: 3,
        },
    );
    lhs.check("l").unwrap();
    let runs = lhs.runs(|_| 0.0);
    for (k, (lo, hi)) in [(0, (0.0, 10.0)), (1, (-1.0, 1.0))] {
        let mut strata: Vec<usize> = runs
            .iter()
            .map(|r| ((r.overrides[k].1 - lo) / (hi - lo) * 8.0) as usize)
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..8).collect::<Vec<_>>());
    }

    // One at a time: the base, then each parameter at ±10 %.
    let oat = spec(
        vec![vary("a", None, None), vary("b", None, None)],
        Design::OneAtATime { percent: 10.0 },
    );
    oat.check("o").unwrap();
    let runs = oat.runs(|p| if p == "a" { 2.0 } else { 50.0 });
    let values: Vec<Vec<(String, f64)>> = runs.into_iter().map(|r| r.overrides).collect();
    assert_eq!(values[0], []);
    assert_eq!(values.len(), 5);
    assert!((values[1][0].1 - 1.8).abs() < 1e-12 && (values[4][0].1 - 55.0).abs() < 1e-12);

    // The shards of a design are disjoint and together the whole.
    let all = grid.runs(|_| 0.0);
    let mut joined: Vec<usize> = (1..=4)
        .flat_map(|k| batch::shard(all.clone(), k, 4))
        .map(|r| r.index)
        .collect();
    joined.sort_unstable();
    assert_eq!(joined, (0..6).collect::<Vec<_>>());
}

/// A further joint's start angle is a scenario key a batch varies (it was
/// looked for in the model file: "has no key further_angles_deg").
#[test]
fn a_batch_varies_a_further_joint_s_start_angle() {
    let dir = scratch_dir("further-angle");
    let text = std::fs::read_to_string(models().join("extensions/fti_forward.json")).unwrap();
    let mut s: serde_json::Value = serde_json::from_str(&text).unwrap();
    s.as_object_mut().unwrap().remove("start");
    s["further_angles_deg"] = serde_json::json!({"gamma": 70.0});
    s["model"] = models()
        .join("extensions/leg_fti.json")
        .display()
        .to_string()
        .into();
    std::fs::write(dir.join("rest.json"), s.to_string()).unwrap();
    let mut b = spec(
        vec![vary(
            "further_angles_deg.gamma",
            Some(vec![70.0, 80.0]),
            None,
        )],
        Design::List,
    );
    b.scenario = "rest.json".into();
    b.t_end_ms = Some(30.0);
    let path = write_spec(&dir, &b);
    let out = dir.join("out");
    succeed(&["batch", &path, "--out", out.to_str().unwrap(), "--quiet"]);
    let rows = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    assert_eq!(rows.lines().count(), 2, "{rows}");
    assert_eq!(rows.matches("\"status\":\"ok\"").count(), 2, "{rows}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// sensitivity on the three-joint leg: refused with the reason while the
/// switch scenarios hold the paper's settled start, run once they are
/// settled on this leg.
#[test]
fn sensitivity_runs_the_three_joint_leg_or_says_why_not() {
    let dir = scratch_dir("sensitivity-fti");
    std::fs::copy(
        models().join("extensions/leg_fti.json"),
        dir.join("leg.json"),
    )
    .unwrap();
    for name in ["switch_fb", "switch_bf"] {
        std::fs::copy(
            models().join(format!("{name}.json")),
            dir.join(format!("{name}.json")),
        )
        .unwrap();
    }
    let d = dir.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let args = [
        "sensitivity",
        "--models",
        d,
        "--out",
        o,
        "--only",
        "drives.gapp3",
        "--t-end-ms",
        "7600",
    ];
    expect_input_error(
        &args,
        &[
            "switch_fb.json cannot run on its leg.json",
            "start.moduli.k_flx",
            "stickleg settle",
        ],
    );
    assert!(!out.exists(), "nothing written before the refusal");
    for name in ["switch_fb", "switch_bf"] {
        let path = dir.join(format!("{name}.json"));
        let mut s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        s.as_object_mut().unwrap().remove("start");
        std::fs::write(&path, s.to_string()).unwrap();
        succeed(&["settle", path.to_str().unwrap(), "--write"]);
    }
    succeed(&args);
    let csv = std::fs::read_to_string(out.join("sensitivity.csv")).unwrap();
    assert!(csv.contains("drives.gapp3"), "{csv}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A value given twice in a grid gave two rows with one id.
#[test]
fn a_grid_value_given_twice_is_refused_at_its_index() {
    let twice = spec(
        vec![
            vary("a", Some(vec![1.0, 2.0]), None),
            vary("b", Some(vec![0.1, 0.3, 0.1]), None),
        ],
        Design::Grid,
    );
    let e = twice.check("g").unwrap_err().to_string();
    assert!(
        e.contains("vary[1].values[2]") && e.contains("must differ from the values before it"),
        "{e}"
    );
}

#[test]
fn paths_set_model_and_scenario_values_and_bad_ones_are_refused() {
    let mut model: serde_json::Value = serde_json::from_str(stickleg::model::BUILTIN_LEG).unwrap();
    batch::apply(&mut model, "drives.gapp3.g", 0.5).unwrap();
    let g = model["drives"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["name"] == "gapp3")
        .unwrap()["g"]["value"]
        .clone();
    assert_eq!(g, 0.5);
    // A neuron parameter its kind supplies is copied into the neuron first.
    batch::apply(&mut model, "neurons.C1.parameters.tau_h_max", 700.0).unwrap();
    assert_eq!(
        batch::get(&model, "neurons.C1.parameters.tau_h_max").unwrap(),
        700.0
    );
    assert_eq!(
        batch::get(&model, "neurons.C2.parameters.tau_h_max").unwrap(),
        batch::get(&model, "neuron_types.cpg.tau_h_max").unwrap()
    );
    assert!(batch::get(&model, "neurons.C9.parameters.g_L")
        .unwrap_err()
        .contains("C9"));
    assert!(batch::get(&model, "coupling.nothing").is_err());
    assert_eq!(
        batch::target_of("commands[1].t_ms"),
        batch::PathTarget::Scenario
    );
    assert_eq!(
        batch::target_of("coupling.ap_duration"),
        batch::PathTarget::Model
    );

    let dir = scratch_dir("batch-bad");
    let bad = spec(
        vec![vary("drives.nothing.g", Some(vec![1.0]), None)],
        Design::List,
    );
    let path = write_spec(&dir, &bad);
    let out = dir.join("out");
    expect_input_error(
        &["batch", &path, "--out", out.to_str().unwrap()],
        &["vary[0].path", "drives.nothing.g"],
    );
    // A value out of range is refused before any run, naming its path.
    let neg = spec(
        vec![vary("drives.gapp3.g", Some(vec![0.3, -1.0]), None)],
        Design::List,
    );
    let path = write_spec(&dir, &neg);
    expect_input_error(
        &["batch", &path, "--out", out.to_str().unwrap()],
        &["drives", "must be >= 0", "drives.gapp3.g = -1"],
    );
    assert!(!out.exists(), "nothing is written for a bad spec");
}

#[test]
fn two_shards_merged_equal_the_unsharded_batch_byte_for_byte() {
    let dir = scratch_dir("batch-shards");
    let mut s = spec(
        vec![
            vary("drives.gapp3.g", Some(vec![0.33, 0.36]), None),
            vary("neurons.IN2.parameters.g_NaP", Some(vec![1.0, 1.2]), None),
        ],
        Design::Grid,
    );
    s.t_end_ms = Some(2100.0);
    let path = write_spec(&dir, &s);
    let d = |n: &str| dir.join(n).display().to_string();
    for args in [
        vec!["batch", &path, "--out", &d("all"), "--keep-runs"],
        vec!["batch", &path, "--out", &d("s1"), "--shard", "1/2"],
        vec!["batch", &path, "--out", &d("s2"), "--shard", "2/2"],
    ] {
        let out = stickleg(&args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // One shard alone is not the whole design.
    let partial = stickleg(&["batch", "merge", &d("s1"), "--out", &d("m1")]);
    assert_eq!(partial.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&partial.stderr).contains("2 of 4 runs missing"));
    // Twice the same shard is refused too.
    let twice = stickleg(&[
        "batch",
        "merge",
        &d("s1"),
        &d("s1"),
        &d("s2"),
        "--out",
        &d("m2"),
    ]);
    assert_eq!(twice.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&twice.stderr).contains("more than one folder"));
    // Shard 2 resumed: one of its runs removed and the shard run again.
    let runs2 = dir.join("s2").join("runs");
    let first = std::fs::read_dir(&runs2)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "json"))
        .unwrap();
    std::fs::remove_file(&first).unwrap();
    let resumed = succeed(&["batch", &path, "--out", &d("s2"), "--shard", "2/2"]);
    assert!(
        String::from_utf8_lossy(&resumed.stdout).contains("(1 run now, 1 done before)"),
        "{}",
        String::from_utf8_lossy(&resumed.stdout)
    );
    succeed(&["batch", "merge", &d("s1"), &d("s2"), "--out", &d("merged")]);
    let read = |n: &str| std::fs::read_to_string(dir.join(n).join("results.csv")).unwrap();
    // The kept runs (written by `stickleg run`'s code) and the shards' (in
    // memory) give the same tables, byte for byte (numbers parse exactly,
    // and wall times stay in runs/ID.json).
    for table in ["results.csv", "results.jsonl"] {
        let bytes = |n: &str| std::fs::read(dir.join(n).join(table)).unwrap();
        assert!(
            bytes("merged") == bytes("all"),
            "merged {table} differs from the unsharded one"
        );
    }
    let kept = std::fs::read_dir(dir.join("all").join("runs"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().join("run.json").is_file())
        .count();
    assert_eq!(kept, 4, "--keep-runs keeps each run's folder");
    assert_eq!(read("all").lines().count(), 2 + 4);
    // The runs differ: the parameters reached the model.
    let all = read("all");
    let header: Vec<&str> = all.lines().nth(1).unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "step_period_ms").unwrap();
    let periods: Vec<&str> = all
        .lines()
        .skip(2)
        .map(|l| l.split(',').nth(col).unwrap())
        .collect();
    assert!(periods.windows(2).any(|w| w[0] != w[1]), "{periods:?}");
    // Their plots: a line over one parameter, a heat map over two.
    let all_dir = d("all");
    for extra in [vec![], vec!["--y", "neurons.IN2.parameters.g_NaP"]] {
        let mut args = vec![
            "batch",
            "plot",
            &all_dir,
            "--x",
            "drives.gapp3.g",
            "--z",
            "step_period_ms",
        ];
        args.extend(extra);
        let out = stickleg(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let pngs: Vec<String> = std::fs::read_dir(dir.join("all"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("plot_") && n.ends_with(".png"))
        .collect();
    assert_eq!(pngs.len(), 2, "{pngs:?}");
    let bad = stickleg(&[
        "batch",
        "plot",
        &d("all"),
        "--x",
        "drives.gapp3.g",
        "--z",
        "nothing",
    ]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn a_batch_killed_half_way_resumes_with_every_run_once() {
    let dir = scratch_dir("batch-kill");
    let s = spec(
        vec![vary(
            "drives.gapp3.g",
            Some((0..8).map(|i| 0.30 + 0.01 * i as f64).collect()),
            None,
        )],
        Design::List,
    );
    let path = write_spec(&dir, &s);
    let out = dir.join("out");
    let args = [
        "batch",
        &path,
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "1",
    ];
    let runs_dir = out.join("runs");
    let mut child = bin()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once two runs are done and before the last.
    let started = Instant::now();
    let done = || {
        std::fs::read_dir(&runs_dir).map_or(0, |d| {
            d.filter(|e| {
                e.as_ref()
                    .unwrap()
                    .path()
                    .extension()
                    .is_some_and(|x| x == "json")
            })
            .count()
        })
    };
    // However slow the machine: wait while the batch runs (a guard of
    // 15 minutes against a hang, not a verdict on speed).
    while done() < 2
        && child.try_wait().unwrap().is_none()
        && started.elapsed() < Duration::from_secs(900)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = done();
    assert!((2..8).contains(&before), "{before} runs done when killed");
    let rerun = stickleg(&args);
    assert!(
        rerun.status.success(),
        "{}",
        String::from_utf8_lossy(&rerun.stderr)
    );
    let text = String::from_utf8_lossy(&rerun.stdout);
    assert!(
        text.contains(&format!("{} run now, {before} done before", 8 - before)),
        "{text}"
    );
    let lines: Vec<String> = std::fs::read_to_string(out.join("results.jsonl"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), 8);
    let ids: std::collections::BTreeSet<String> = lines
        .iter()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["id"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    let want: std::collections::BTreeSet<String> =
        s.runs(|_| 0.0).into_iter().map(|r| r.id).collect();
    assert_eq!(ids, want, "every run exactly once");
    // Nothing half-written is left.
    let leftovers: Vec<_> = std::fs::read_dir(&runs_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".json"))
        .collect();
    assert!(
        leftovers.is_empty() || leftovers.iter().all(|n| n.starts_with('.')),
        "{leftovers:?}"
    );
}

#[test]
fn sensitivity_moves_every_uncertain_parameter_and_re_measures_the_targets() {
    let text = std::fs::read_to_string(models().join("leg.json")).unwrap();
    let model: serde_json::Value = serde_json::from_str(&text).unwrap();
    let params = batch::uncertain_parameters(&model);
    // Counted independently, in the file's text.
    let count = |p: &str| text.matches(&format!("\"provenance\": \"{p}\"")).count();
    let (calibrated, guessed) = (count("calibrated"), count("guessed"));
    assert_eq!(
        params.iter().filter(|p| p.1 == "calibrated").count(),
        calibrated
    );
    assert_eq!(params.iter().filter(|p| p.1 == "guessed").count(), guessed);
    crate::common::pages::quotes(
        "docs/studies.md",
        &format!("`calibrated` ({calibrated}) or `guessed` ({guessed})"),
    );
    for (path, _) in &params {
        batch::get(&model, path).unwrap_or_else(|e| panic!("{path}: {e}"));
    }

    let dir = scratch_dir("sensitivity");
    let out = dir.join("out");
    succeed(&[
        "sensitivity",
        "--only",
        "gapp3",
        "--t-end-ms",
        "2100",
        "--out",
        out.to_str().unwrap(),
        "--models",
        models().to_str().unwrap(),
        "--quiet",
    ]);
    let csv = std::fs::read_to_string(out.join("sensitivity.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(2)
        .map(|l| l.split(',').collect())
        .collect();
    assert!(!rows.is_empty());
    assert!(rows
        .iter()
        .all(|r| r[1] == "drives.gapp3.g" && r[2] == "calibrated"));
    let changes: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[3]).collect();
    assert_eq!(
        changes,
        ["+10.000", "-10.000"]
            .into_iter()
            .map(|c| c.trim_start_matches('+'))
            .collect()
    );
    assert!(std::fs::read_to_string(out.join("SENSITIVITY.md"))
        .unwrap()
        .contains("## Robust"));
}

/// A batch over a body's scenario varies a pathway's number and a leg's
/// (`legs.NAME.PATH`, applied as that leg's override), and its table holds
/// each leg's period and duty factor and each leg's phase and R against the
/// first leg; a leg or path the body lacks is refused naming the vary entry.
#[test]
fn a_batch_varies_a_body_s_pathways_and_legs() {
    let dir = scratch_dir("batch-body");
    let mut b = spec(
        vec![
            vary(
                "pathways.hind_contact_to_middle.g",
                Some(vec![0.0, 0.4]),
                None,
            ),
            vary("legs.front.drives.gapp3.g", Some(vec![0.15, 0.2]), None),
        ],
        Design::List,
    );
    b.scenario = models()
        .join("../tests/fixtures/bodies/three_weak_pathways_forward.json")
        .display()
        .to_string();
    b.t_end_ms = Some(2500.0);
    let path = write_spec(&dir, &b);
    let out = dir.join("out");
    succeed(&["batch", &path, "--out", out.to_str().unwrap(), "--quiet"]);
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines().skip(1);
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "front.period_ms",
        "hind.duty_factor",
        "middle.phase",
        "hind.R",
        "middle.phase_in_hind",
        "front.R_in_middle",
    ] {
        assert!(header.contains(&c), "{c} in {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    let at = |r: &Vec<&str>, c: &str| r[header.iter().position(|h| *h == c).unwrap()].to_string();
    for r in &rows {
        assert_eq!(at(r, "status"), "ok");
        let period: f64 = at(r, "front.period_ms").parse().unwrap();
        assert!((400.0..700.0).contains(&period), "{period}");
    }
    // The two runs differ: the varied numbers reached the legs.
    assert_ne!(at(&rows[0], "middle.phase"), at(&rows[1], "middle.phase"));
    for (bad, needle) in [
        (
            "legs.wing.drives.gapp3.g",
            "names no leg \"wing\" (the body's: front, middle, hind)",
        ),
        ("pathways.nothing.g", "names no element \"nothing\""),
    ] {
        let mut b2 = b.clone();
        b2.vary = vec![vary(bad, Some(vec![0.1]), None)];
        let p2 = write_spec(&dir, &b2);
        expect_input_error(
            &["batch", &p2, "--out", dir.join("out2").to_str().unwrap()],
            &["`vary[0].path`", needle],
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
