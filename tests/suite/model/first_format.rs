//! The first model format (`stickleg-model/1`, the paper's joints in
//! blocks of their own) is read into the current one on load, with a note:
//! the same model, the same numbers' hash, the same run, errors and
//! override paths named as that file names them; `stickleg upgrade`
//! writes it in the current format. tests/fixtures/leg_model1.json is
//! models/leg.json as it was written before the second format.

use crate::common::{scratch_dir, stickleg, succeed};
use serde_json::{json, Value};
use stickleg::model::{self, ModelError};
use stickleg::sim::studies::batch::overridden;

const OLD: &str = "tests/fixtures/leg_model1.json";

fn old_text() -> String {
    std::fs::read_to_string(OLD).unwrap()
}

#[test]
fn a_first_format_file_is_the_same_model_with_a_note() {
    let old = model::load(std::path::Path::new(OLD)).unwrap();
    let new = model::builtin();
    assert_eq!(old.file, new.file, "the upgrade is the committed file");
    assert_eq!(old.joints, new.joints);
    assert_eq!(old.mechanics, new.mechanics);
    assert_eq!(old.muscles, new.muscles);
    assert_eq!(old.coupling, new.coupling);
    assert_eq!(old.network, new.network);
    assert_eq!(new.note, None);
    let note = old.note.expect("a note");
    assert!(
        note.contains("stickleg-model/1") && note.contains("stickleg upgrade"),
        "{note}"
    );
    assert_eq!(
        model::numbers_sha256(&old_text()),
        model::numbers_sha256(model::BUILTIN_LEG)
    );
}

/// The rule broken in a first-format file, at the path that file has.
fn refusal(v: &Value) -> (String, String) {
    match model::parse(&v.to_string(), "old.json") {
        Err(e @ ModelError::Invalid { .. }) => {
            let path = e.json_path().unwrap().to_string();
            (path, e.to_string())
        }
        other => panic!("expected a refusal, got {:?}", other.map(|_| ())),
    }
}

#[test]
fn errors_in_a_first_format_file_name_its_own_paths() {
    let base: Value = serde_json::from_str(&old_text()).unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["mechanics", "pr", "b_v"], "mechanics.pr.b_v.value"),
        (
            &["muscles", "ld_levated", "k_levator"],
            "muscles.ld_levated.k_levator.value",
        ),
        (&["coupling", "a0_levator"], "coupling.a0_levator.value"),
        (&["mechanics", "ld", "r"], "mechanics.ld.r.value"),
    ];
    for (at, path) in cases {
        let mut v = base.clone();
        let p = at.iter().fold(&mut v, |v, k| &mut v[*k]);
        p["value"] = json!(-1.0);
        assert_eq!(refusal(&v).0, path);
    }
    // A further joint of such a file is its joints[0].
    let mut v = base.clone();
    let fti: Value =
        serde_json::from_str(&std::fs::read_to_string("models/extensions/leg_fti.json").unwrap())
            .unwrap();
    let mut entry = fti["joints"][2].clone();
    entry["parameters"]["b_v"]["value"] = json!(-1.0);
    v["joints"] = json!([entry]);
    v["neurons"] = fti["neurons"].clone();
    assert_eq!(refusal(&v).0, "joints[0].parameters.b_v.value");
    // The current layout under the old tag is named as that.
    let current: Value = serde_json::from_str(model::BUILTIN_LEG).unwrap();
    let mut v = current;
    v["format"] = json!("stickleg-model/1");
    let e = model::parse(&v.to_string(), "old.json").unwrap_err();
    assert_eq!(e.json_path(), Some("format"));
    assert!(
        e.to_string().contains("laid out as \"stickleg-model/2\""),
        "{e}"
    );
    // A parse error names the first-format path as written.
    let mut v = base;
    v["mechanics"]["pr"]["elbow"] = json!({});
    let e = model::parse(&v.to_string(), "old.json").unwrap_err();
    assert_eq!(e.json_path(), Some("mechanics.pr.elbow"));
}

/// The value at `path` of the model an override of `path` to `x` gives.
fn overridden_model(base: &model::Scenario, path: &str, x: f64) -> model::Model {
    overridden(base, &[(path.to_string(), x)], "test")
        .unwrap()
        .model
}

#[test]
fn first_format_override_paths_reach_the_same_numbers() {
    let models = crate::common::models();
    let new = model::load_run_input(&models.join("forward.json"), 100.0).unwrap();
    let dir = scratch_dir("old-format-overrides");
    let old_leg = dir.join("leg.json");
    std::fs::write(&old_leg, old_text()).unwrap();
    let mut scenario: Value =
        serde_json::from_str(&std::fs::read_to_string(models.join("forward.json")).unwrap())
            .unwrap();
    scenario["model"] = json!(old_leg.display().to_string());
    let old_path = dir.join("forward.json");
    std::fs::write(&old_path, scenario.to_string()).unwrap();
    let old = model::load_run_input(&old_path, 100.0).unwrap();
    for (old_name, new_name, x) in [
        ("mechanics.pr.b_v", "joints.pr.parameters.b_v", 30.0),
        ("mechanics.ld.beta_trigger", "joints.ld.trigger", 40.0),
        (
            "muscles.pr_retracted.k_retractor",
            "joints[0].postures[1].k.retractor",
            400.0,
        ),
        (
            "coupling.a0_levator.value",
            "joints.ld.muscles.levator.a0",
            12.0,
        ),
        (
            "mechanics.pr.alpha_retracted",
            "joints.pr.postures.retracted.angle",
            120.0,
        ),
    ] {
        let want = overridden_model(&new, new_name, x);
        assert_ne!(want.joints, new.model.joints, "{new_name} changes a number");
        for base in [&new, &old] {
            let got = overridden_model(base, old_name, x);
            assert_eq!(got.joints, want.joints, "{old_name}");
            assert_eq!(got.mechanics, want.mechanics, "{old_name}");
        }
    }
}

#[test]
fn a_further_joint_by_index_in_a_first_format_file_is_that_joint() {
    // leg_fti.json written in the first format: its FTi joint is joints[0].
    let new_text = std::fs::read_to_string("models/extensions/leg_fti.json").unwrap();
    let fti: Value = serde_json::from_str(&new_text).unwrap();
    let mut v: Value = serde_json::from_str(&old_text()).unwrap();
    v["joints"] = json!([fti["joints"][2].clone()]);
    for key in ["neurons", "connections", "drives", "neuron_types"] {
        v[key] = fti[key].clone();
    }
    let dir = scratch_dir("old-format-fti");
    std::fs::write(dir.join("leg.json"), v.to_string()).unwrap();
    let s = json!({"format": "stickleg-scenario/1", "name": "t", "model": "leg.json",
        "t_end_ms": 100.0, "alpha0_deg": 28.0, "beta0_deg": 30.0,
        "commands": [{"t_ms": 0.0, "direction": "forward"}]});
    std::fs::write(dir.join("s.json"), s.to_string()).unwrap();
    let old = model::load_run_input(&dir.join("s.json"), 100.0).unwrap();
    assert_eq!(old.model.joints[2].name, "fti");
    let got = overridden_model(&old, "joints[0].parameters.b_v", 0.75);
    let fti = &got.joints[2];
    let b_v = (fti.mechanics.parameters().iter()).position(|f| f.name == "b_v");
    assert_eq!(fti.params[b_v.unwrap()], 0.75, "the FTi joint's b_v");
    assert_eq!(got.joints[0], old.model.joints[0], "the PR joint untouched");
    // A further joint the file does not have is named by its own index
    // (it was "has no element [4] there" for the file's joints[2]).
    let with = [("joints[2].parameters.b_v".to_string(), 0.75)];
    match overridden(&old, &with, "t") {
        Err(stickleg::sim::studies::batch::OverrideError::Path { rule, .. }) => {
            assert_eq!(rule, "has no element [2] there")
        }
        other => panic!("expected a refusal, got {:?}", other.map(|s| s.file.name)),
    }
}

/// A first-format file that is not JSON (cut short) is refused for that,
/// not for what the current layout makes of its first part ("unknown field
/// `pr`").
#[test]
fn a_broken_first_format_file_is_refused_as_not_json() {
    let text = old_text();
    let cut = &text[..text.len() - 10];
    match model::parse(cut, "cut.json") {
        Err(ModelError::Parse { message, .. }) => {
            assert!(message.contains("EOF while parsing"), "{message}");
            assert!(!message.contains("unknown field"), "{message}");
        }
        other => panic!("expected a refusal, got {:?}", other.map(|m| m.label)),
    }
}

#[test]
fn upgrade_writes_the_current_format_and_a_run_is_unchanged() {
    let dir = scratch_dir("upgrade");
    let old = dir.join("leg.json");
    std::fs::write(&old, old_text()).unwrap();
    // Printed: the committed models/leg.json, byte for byte.
    let out = succeed(&["upgrade", old.to_str().unwrap()]);
    assert_eq!(String::from_utf8(out.stdout).unwrap(), model::BUILTIN_LEG);
    // A run of the old file says so on stderr and writes the bytes a run
    // of the current file writes.
    let mut scenario: Value = serde_json::from_str(
        &std::fs::read_to_string(crate::common::models().join("forward.json")).unwrap(),
    )
    .unwrap();
    scenario["model"] = json!("leg.json");
    std::fs::write(dir.join("forward.json"), scenario.to_string()).unwrap();
    let run = |input: &std::path::Path, out: &str| {
        let o = succeed(&[
            "run",
            input.to_str().unwrap(),
            "--t-end-ms",
            "300",
            "--no-metrics",
            "--out",
            dir.join(out).to_str().unwrap(),
        ]);
        String::from_utf8(o.stderr).unwrap()
    };
    let noted = run(&dir.join("forward.json"), "old");
    assert!(
        noted.contains("note: ") && noted.contains("stickleg-model/1"),
        "{noted}"
    );
    let quiet = run(&crate::common::models().join("forward.json"), "new");
    assert!(!quiet.contains("note: "), "{quiet}");
    for f in ["trace.csv", "spikes.csv"] {
        let read = |d: &str| std::fs::read(dir.join(d).join(f)).unwrap();
        assert!(read("old") == read("new"), "{f}");
    }
    // --write replaces the file; a second upgrade is refused, the file kept.
    succeed(&["upgrade", old.to_str().unwrap(), "--write"]);
    assert_eq!(std::fs::read_to_string(&old).unwrap(), model::BUILTIN_LEG);
    let again = stickleg(&["upgrade", old.to_str().unwrap(), "--write"]);
    assert_eq!(again.status.code(), Some(2));
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("`format`") && err.contains("already"), "{err}");
    assert_eq!(std::fs::read_to_string(&old).unwrap(), model::BUILTIN_LEG);
}
