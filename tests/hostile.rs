//! The defects a hostile pass over main found (issue 24), one test each:
//! each failed before its fix.

mod common;

use std::path::Path;

use common::{expect_input_error, scratch, scratch_dir, stickleg, succeed};
use serde_json::Value;

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A copy of models/`name` in `dir`, edited by `edit`; returns its path.
fn edited(dir: &Path, name: &str, edit: impl FnOnce(&mut Value)) -> std::path::PathBuf {
    let mut v = read_json(&common::models().join(name));
    edit(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

/// Renames neuron `from` to `to` in every place a model names it.
fn rename_neuron(v: &mut Value, from: &str, to: &str) {
    match v {
        Value::String(s) if s == from => *s = to.to_string(),
        Value::Array(a) => a.iter_mut().for_each(|x| rename_neuron(x, from, to)),
        Value::Object(o) => o.values_mut().for_each(|x| rename_neuron(x, from, to)),
        _ => {}
    }
}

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
