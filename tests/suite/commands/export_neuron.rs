//! `stickleg export neuron`: the folder follows the lowered model (every
//! neuron's parameters and start, every connection, the leg's constants),
//! is written whole or not at all, and bad input is refused before
//! anything is written. NEURON itself runs the export in
//! python/tests/test_neuron.py.

use crate::common::{expect_input_error, models, scratch, scratch_dir, succeed};
use stickleg::export::{self, neuron};
use stickleg::model::{self, Scenario};

const SCENARIOS: [&str; 4] = ["forward", "backward", "switch_fb", "switch_bf"];

fn scenario(name: &str) -> Scenario {
    model::load_run_input(&models().join(format!("{name}.json")), 1.0).unwrap()
}

fn model_json(files: &std::collections::BTreeMap<String, String>) -> serde_json::Value {
    serde_json::from_str(&files["model.json"]).unwrap()
}

#[test]
fn model_json_holds_the_lowered_network_and_its_start() {
    for name in SCENARIOS {
        let s = scenario(name);
        let files = neuron::folder(&s).unwrap();
        let spec = model_json(&files);
        let net = &s.model.network;
        let neurons = spec["neurons"].as_array().unwrap();
        assert_eq!(neurons.len(), net.names.len());
        let start = s
            .file
            .start
            .as_ref()
            .expect("the shipped scenarios are settled");
        for (i, n) in neurons.iter().enumerate() {
            assert_eq!(n["name"], net.names[i].as_str());
            assert_eq!(n["cm_uF_per_cm2"], net.params[i][0]);
            let kind = net.kinds[i];
            for (k, f) in kind.parameters().iter().enumerate().skip(1) {
                assert_eq!(
                    n["parameters"][f.name], net.params[i][k],
                    "{name} {}",
                    f.name
                );
            }
            for (k, f) in kind.states().iter().enumerate() {
                let column = format!("{}.{}", net.names[i], f.name);
                assert_eq!(n["states"][k]["column"], column.as_str());
                assert_eq!(n["states"][k]["start"], start.state[&column], "{column}");
            }
            assert!(files.contains_key(&format!("{}.mod", n["mechanism"].as_str().unwrap())));
        }
        let synapses = spec["synapses"].as_array().unwrap();
        assert_eq!(synapses.len(), net.synapses.len());
        for (j, syn) in synapses.iter().zip(&net.synapses) {
            assert_eq!(j["pre"], net.names[syn.pre].as_str());
            assert_eq!(j["post"], net.names[syn.post].as_str());
            assert_eq!(j["parameters"]["g"], syn.g);
            assert_eq!(j["parameters"]["theta"], syn.theta);
            assert_eq!(j["gate"].is_null(), syn.gate.is_none());
        }
        assert_eq!(spec["drives"].as_array().unwrap().len(), net.drives.len());
        let onsets = spec["onsets"].as_array().unwrap();
        let cells = s.model.closed_loop().unwrap();
        assert_eq!(onsets.len(), cells.motoneurons.len());
        for (o, &mn) in onsets.iter().zip(&cells.motoneurons) {
            assert_eq!(o["neuron"], net.names[mn].as_str());
            assert_eq!(o["threshold_mV"], s.model.coupling.spike_threshold);
        }
    }
}

/// The leg mechanism's PARAMETER block: `name = value` lines.
fn leg_parameters(text: &str) -> Vec<(String, f64)> {
    let block = text.split("PARAMETER {").nth(1).unwrap();
    let block = block.split('}').next().unwrap();
    block
        .lines()
        .filter_map(|l| {
            let (name, rest) = l.split_once('=')?;
            let value = rest.split(':').next()?.trim().parse().ok()?;
            Some((name.trim().to_string(), value))
        })
        .collect()
}

#[test]
fn the_leg_declares_the_documents_constants_with_their_values() {
    let s = scenario("switch_fb");
    let doc = export::document(&s).unwrap();
    let files = neuron::folder(&s).unwrap();
    let leg = &files["stickleg_leg.mod"];
    let params = leg_parameters(leg);
    assert!(params.len() > 30, "{params:?}");
    for (name, value) in &params {
        let q = doc
            .quantity(name)
            .unwrap_or_else(|| panic!("{name} is no quantity"));
        assert!(q.constant, "{name}");
        assert_eq!(q.value, Some(*value), "{name}");
    }
    // Every event reaches the leg: 4 onsets by NetCon, 4 AP ends as self
    // events, the trigger's two WATCHes, one command sent at INITIAL.
    assert_eq!(leg.matches("if (w == ").count(), 4);
    assert_eq!(leg.matches("WATCH (").count(), 2);
    assert_eq!(leg.matches("net_send(commands_1_t_ms, ").count(), 1);
    assert_eq!(leg.matches("if (t >= k_").count(), 4);
    // Each kind's mechanism has a STATE for every gate and its rate.
    for kind in s.model.network.kinds.iter() {
        let text = &files[&format!("{}.mod", neuron::cells::kind_mechanism(&**kind))];
        for f in &kind.states()[1..] {
            assert!(text.contains(&format!("    {}' = ", f.name)), "{}", f.name);
        }
    }
}

fn export(args: &[&str]) {
    let mut all = vec!["export", "neuron"];
    all.extend_from_slice(args);
    succeed(&all);
}

#[test]
fn the_cli_writes_the_folder_whole_and_refuses_bad_input_before_writing() {
    let dir = scratch_dir("export-neuron");
    let out = dir.join("forward");
    let fwd = models().join("forward.json");
    let (fwd, out_s) = (fwd.to_str().unwrap(), out.to_str().unwrap());
    export(&[fwd, "--out", out_s]);
    succeed(&["verify", out_s]);
    let build = std::fs::read_to_string(out.join("build.py")).unwrap();
    assert!(build.contains("condition_order(2)"));
    // A re-export keeps the user's own files, but not nrnivmodl's build of
    // the mechanisms it replaces.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::create_dir_all(out.join("x86_64/.libs")).unwrap();
    std::fs::write(out.join("x86_64/.libs/libnrnmech.so"), "old").unwrap();
    std::fs::write(out.join("x86_64/special"), "old").unwrap();
    export(&[fwd, "--out", out_s]);
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(!out.join("x86_64").exists());
    let before = std::fs::read(out.join("model.json")).unwrap();
    // A missing scenario, a model that fails validation and an --out that
    // is a file: exit 2, the folder as it was.
    let missing = dir.join("nope.json");
    expect_input_error(
        &[
            "export",
            "neuron",
            missing.to_str().unwrap(),
            "--out",
            out_s,
        ],
        &["nope.json"],
    );
    let mut bad: serde_json::Value = serde_json::from_str(model::BUILTIN_LEG).unwrap();
    bad["coupling"]["ap_duration"]["value"] = serde_json::json!(-1.0);
    let bad_path = dir.join("bad_leg.json");
    std::fs::write(&bad_path, bad.to_string()).unwrap();
    let bad_s = bad_path.to_str().unwrap();
    expect_input_error(
        &["export", "neuron", fwd, "--model", bad_s, "--out", out_s],
        &["coupling.ap_duration"],
    );
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    expect_input_error(
        &["export", "neuron", fwd, "--out", file.to_str().unwrap()],
        &["--out"],
    );
    expect_input_error(&["export", "neuron", fwd], &["--out"]);
    assert_eq!(std::fs::read(out.join("model.json")).unwrap(), before);
    let fresh = scratch("export-neuron-none");
    let fresh_s = fresh.to_str().unwrap();
    expect_input_error(
        &["export", "neuron", fwd, "--model", bad_s, "--out", fresh_s],
        &[],
    );
    assert!(!fresh.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
