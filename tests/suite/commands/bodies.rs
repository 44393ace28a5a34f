//! The commands on a body: `view` draws its footfall diagram, commands
//! address single legs, and `bench` times a body against its leg.

use std::path::{Path, PathBuf};

use serde_json::json;
use stickleg::model::{self, Scenario};
use stickleg::sim::closed_loop;
use stickleg::sim::config::RunConfig;

use crate::common::{scratch_dir, succeed};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// Two uncoupled copies of the paper's leg and a scenario for them, with
/// `commands`, written into `dir`; the scenario's path.
fn two_legs(dir: &Path, commands: serde_json::Value) -> PathBuf {
    let leg = root().join("models/leg.json");
    let body = json!({
        "format": "stickleg-body/1",
        "name": "two",
        "legs": [{"name": "front", "model": leg}, {"name": "hind", "model": leg}],
    });
    std::fs::write(dir.join("two.json"), body.to_string()).unwrap();
    let scenario = json!({
        "format": "stickleg-scenario/1",
        "name": "two_walking",
        "model": "two.json",
        "t_end_ms": 2500.0,
        "alpha0_deg": 28.0,
        "beta0_deg": 30.0,
        "commands": commands,
    });
    let path = dir.join("scenario.json");
    std::fs::write(&path, scenario.to_string()).unwrap();
    path
}

#[test]
fn view_of_a_body_run_writes_its_footfall_diagram() {
    let dir = scratch_dir("body-view");
    let out = dir.join("run");
    let body = root().join("tests/fixtures/bodies/three_weak_pathways_forward.json");
    succeed(&[
        "run",
        body.to_str().unwrap(),
        "--t-end-ms",
        "1500",
        "--out",
        out.to_str().unwrap(),
    ]);
    let o = out.to_str().unwrap();
    let said = succeed(&["view", o, "--from-ms", "500"]);
    let text = String::from_utf8_lossy(&said.stdout);
    assert!(
        text.contains("footfall diagram of 3 legs") && text.contains("view.html"),
        "{text}"
    );
    let svg = std::fs::read_to_string(out.join("footfall.svg")).unwrap();
    for needle in ["front", "middle", "hind", "500 to 1500 ms"] {
        assert!(svg.contains(needle), "{needle} in footfall.svg");
    }
    let png = std::fs::read(out.join("footfall.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // verify still finds the run's own set intact beside the figures.
    succeed(&["verify", o]);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn onsets_of(s: &Scenario, prefix: &str, names: &[String]) -> Vec<(String, f64)> {
    let config = RunConfig {
        keep_events: true,
        ..RunConfig::new(s.file.t_end_ms, stickleg::cli::RUN_DEFAULTS.integration())
    };
    let o = closed_loop::run(s, &config, |_| Ok(())).unwrap();
    (o.spikes.iter())
        .filter_map(|&(i, t)| {
            let n = &names[i];
            n.strip_prefix(prefix)
                .or((prefix.is_empty()).then_some(n.as_str()))
                .map(|n| (n.to_string(), t))
        })
        .collect()
}

/// A command naming the hind leg switches it to backward walking and leaves
/// the front leg walking forward: in an uncoupled body each leg's onsets
/// are those of the leg run alone with the commands that reach it
/// (`Scenario::leg_alone`), within 10 µs.
#[test]
fn a_command_naming_one_leg_switches_that_leg_only() {
    let dir = scratch_dir("body-commands");
    let path = two_legs(
        &dir,
        json!([
            {"t_ms": 0.0, "direction": "forward"},
            {"t_ms": 1200.0, "direction": "backward", "legs": ["hind"]},
        ]),
    );
    let body = model::load_run_input(&path, 0.0).unwrap();
    let names: Vec<String> = stickleg::model::joint::motoneurons(&body.model.joints)
        .into_iter()
        .map(String::from)
        .collect();
    for (k, leg) in ["front", "hind"].into_iter().enumerate() {
        let alone = body.leg_alone(k).unwrap();
        assert_eq!(alone.file.commands.len(), 1 + k, "{leg}'s commands");
        let leg_names = stickleg::model::joint::motoneurons(&alone.model.joints)
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>();
        let want = onsets_of(&alone, "", &leg_names);
        let got = onsets_of(&body, &format!("{leg}."), &names);
        assert_eq!(want.len(), got.len(), "{leg}");
        for (a, b) in want.iter().zip(&got) {
            assert_eq!(a.0, b.0, "{leg}");
            assert!((a.1 - b.1).abs() < 0.01, "{leg}: {a:?} vs {b:?}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn command_legs_are_checked_naming_the_json_path() {
    let dir = scratch_dir("body-command-legs");
    for (commands, needle) in [
        (
            json!([{"t_ms": 0.0, "direction": "forward", "legs": ["hind"]}]),
            "`commands[0].legs[0]`: must be left out in the first command",
        ),
        (
            json!([
                {"t_ms": 0.0, "direction": "forward"},
                {"t_ms": 5.0, "direction": "backward", "legs": ["wing"]},
            ]),
            "`commands[1].legs[0]`: must name a leg of the body (front, hind)",
        ),
        (
            json!([
                {"t_ms": 0.0, "direction": "forward"},
                {"t_ms": 5.0, "direction": "backward", "legs": ["hind", "hind"]},
            ]),
            "`commands[1].legs[1]`: names a leg twice",
        ),
    ] {
        let path = two_legs(&dir, commands);
        let e = model::load_run_input(&path, 0.0).unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
    }
    // A leg's scenario has no legs to name.
    let leg = root().join("models/forward.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&leg).unwrap()).unwrap();
    v["model"] = json!(root().join("models/leg.json"));
    v["commands"] = json!([
        {"t_ms": 0.0, "direction": "forward"},
        {"t_ms": 5.0, "direction": "backward", "legs": ["hind"]},
    ]);
    let path = dir.join("leg.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let e = model::load_run_input(&path, 0.0).unwrap_err().to_string();
    assert!(
        e.contains("names a leg of a body; this scenario runs one leg's model"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// bench on a body times its first leg alone and the body in the same
/// invocation and reports the ratio (the figures are measurements; only
/// the table's shape is checked).
#[test]
fn bench_times_a_body_against_its_first_leg() {
    let body = root().join("tests/fixtures/bodies/three_weak_pathways_forward.json");
    let out = succeed(&[
        "bench",
        body.to_str().unwrap(),
        "--t-end-ms",
        "300",
        "--repeat",
        "1",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "| the first leg alone (three_legs_forward (front alone)) |",
        "| the body of 3 legs |",
        "| 1.00x |",
    ] {
        assert!(text.contains(needle), "{needle} in:\n{text}");
    }
}

/// A body exports as SBML and as a NEURON folder (libRoadRunner and
/// NEURON run them in the Python tier): the legs' ids carry the leg, the
/// pathways are their own parameters, inputs and events.
#[test]
fn a_body_exports_as_sbml_and_for_neuron() {
    let dir = scratch_dir("body-export");
    let body = root().join("tests/fixtures/bodies/three_weak_pathways_forward.json");
    let xml = dir.join("body.xml");
    succeed(&[
        "export",
        "sbml",
        body.to_str().unwrap(),
        "--out",
        xml.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&xml).unwrap();
    for id in [
        "id=\"front_C1_V\"",
        "id=\"hind_alpha\"",
        "id=\"input_front_beta_trigger\"",
        "id=\"input_hind_contact_to_middle\"",
        "id=\"pathways_0_g\"",
        "id=\"middle_retracted_to_hind_on\"",
    ] {
        assert!(text.contains(id), "{id}");
    }
    let out = dir.join("neuron");
    succeed(&[
        "export",
        "neuron",
        body.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("model.json")).unwrap()).unwrap();
    assert_eq!(spec["neurons"].as_array().unwrap().len(), 54);
    assert_eq!(spec["onsets"].as_array().unwrap().len(), 12);
    let sensors: Vec<&str> = (spec["leg"]["sensors"].as_array().unwrap().iter())
        .map(|s| {
            spec["leg"]["columns"][s.as_str().unwrap()]
                .as_str()
                .unwrap()
        })
        .collect();
    assert_eq!(
        sensors,
        [
            "front.trigger",
            "middle.trigger",
            "hind.trigger",
            "hind_contact_to_middle",
            "middle_retracted_to_hind"
        ]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The studies of one leg refuse a body before any work, saying why.
#[test]
fn the_studies_of_one_leg_refuse_a_body() {
    let dir = scratch_dir("body-studies");
    let scenario = root().join("tests/fixtures/bodies/three_weak_pathways_forward.json");
    let body = root().join("tests/fixtures/bodies/three_weak_pathways.json");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    crate::common::expect_input_error(
        &["phases", "--model", scenario.to_str().unwrap(), "--out", o],
        &["is a body of legs; the phase study studies one leg's model"],
    );
    let b = body.to_str().unwrap();
    for args in [
        vec!["sweep", "--model", b, "--out", o],
        vec!["calibrate", "--model", b, "--check"],
    ] {
        crate::common::expect_input_error(
            &args,
            &["is a body file, where one leg's model file is needed"],
        );
    }
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
