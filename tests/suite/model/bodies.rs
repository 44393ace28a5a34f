//! Body files (`stickleg-body/1`): several legs, each a model file with its
//! own overrides, and pathways between legs. A body is read and checked with
//! every error naming its JSON path; `describe` lists it; `run` runs it,
//! every column named by its leg.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use stickleg::model::body::{Pathway, Test};
use stickleg::model::{load_body, parse_body};

use crate::common::{scratch_dir, succeed};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bodies/three_legs.json")
}

fn fixture_value() -> Value {
    serde_json::from_str(&std::fs::read_to_string(fixture()).unwrap()).unwrap()
}

#[test]
fn a_body_reads_its_legs_overrides_and_pathways() {
    let body = load_body(&fixture()).unwrap();
    let names: Vec<&str> = body.legs.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["front", "middle", "hind"]);
    // The front leg's override changed its model's number, the others not.
    let gapp3 = |leg: usize| {
        let m = &body.legs[leg].model;
        let d = m.file.drives.iter().find(|d| d.name == "gapp3").unwrap();
        d.g.value
    };
    assert_eq!(
        (gapp3(0), gapp3(1)),
        (
            0.14,
            stickleg::model::builtin()
                .file
                .drives
                .iter()
                .find(|d| d.name == "gapp3")
                .unwrap()
                .g
                .value
        )
    );
    assert_eq!(body.pathways.len(), 3);
    match &body.pathways[0] {
        Pathway::Central { from, to, g, .. } => {
            assert_eq!(
                (body.cell_name(*from), body.cell_name(*to)),
                ("middle.C1".into(), "front.C1".into())
            );
            assert_eq!(*g, 0.5);
        }
        other => panic!("{other:?}"),
    }
    match &body.pathways[1] {
        Pathway::Sensory {
            joint, test, to, ..
        } => {
            assert_eq!((*joint, *test), ((2, 1), Test::Trigger));
            let names: Vec<String> = to.iter().map(|c| body.cell_name(*c)).collect();
            assert_eq!(names, ["middle.C3", "middle.IN4"]);
        }
        other => panic!("{other:?}"),
    }
    match body.pathways[2] {
        Pathway::Sensory {
            test: Test::AngleAbove(a),
            ..
        } => assert!((a - 90f64.to_radians()).abs() < 1e-12),
        ref other => panic!("{other:?}"),
    }
}

/// Each broken copy of the fixture is refused naming the JSON path and the rule.
#[test]
fn a_bad_body_is_refused_naming_the_json_path() {
    let dir = fixture().parent().unwrap().to_path_buf();
    type Edit = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|v| v["format"] = json!("stickleg-body/9")),
            "`format`: must be \"stickleg-body/1\"",
        ),
        (
            Box::new(|v| v["legs"] = json!([])),
            "`legs`: must name 1 to 6 legs",
        ),
        (
            Box::new(|v| v["legs"][1]["name"] = json!("front")),
            "`legs[1].name`: must differ",
        ),
        (
            Box::new(|v| v["legs"][0]["name"] = json!("front leg")),
            "`legs[0].name`: must be a letter",
        ),
        (
            Box::new(|v| v["legs"][0]["overrides"] = json!({"drives.nope.g": 1.0})),
            "legs[0].overrides[\"drives.nope.g\"]",
        ),
        (
            Box::new(|v| v["legs"][0]["overrides"] = json!({"commands[0].t_ms": 1.0})),
            "addresses a scenario file",
        ),
        (
            Box::new(|v| v["pathways"][0]["from"] = json!("wing.C1")),
            "`pathways[0].from`: must name a leg of the body (front, middle, hind)",
        ),
        (
            Box::new(|v| v["pathways"][0]["to"] = json!("front.C9")),
            "`pathways[0].to`: must name a neuron of leg front",
        ),
        (
            Box::new(|v| v["pathways"][0]["to"] = json!("middle.C2")),
            "must be in another leg than `from`",
        ),
        (
            Box::new(|v| v["pathways"][0]["g"]["unit"] = json!("uS")),
            "`pathways[0].g.unit`: must be \"nS\"",
        ),
        (
            Box::new(|v| v["pathways"][0]["slope"]["value"] = json!(0.0)),
            "`pathways[0].slope.value`: must be finite and > 0",
        ),
        (
            Box::new(|v| v["pathways"][1]["name"] = json!("middle_c1_to_front_c1")),
            "`pathways[1].name`: must be a name no other pathway has",
        ),
        (
            Box::new(|v| v["pathways"][1]["when"]["joint"] = json!("fti")),
            "`pathways[1].when.joint`: must name a joint of leg hind (pr, ld)",
        ),
        (
            Box::new(|v| v["pathways"][1]["when"]["joint"] = json!("pr")),
            "joint pr of leg hind has no sensory trigger",
        ),
        (
            Box::new(|v| v["pathways"][1]["to"] = json!(["hind.C3"])),
            "`pathways[1].to[0]`: must be in another leg than the condition's",
        ),
        (
            Box::new(|v| v["pathways"][1]["to"] = json!(["middle.C3", "middle.C3"])),
            "names a neuron twice",
        ),
        (
            Box::new(|v| v["pathways"][2]["when"]["test"]["angle_above"]["value"] = json!(200.0)),
            "must be an angle in (0, 180) deg",
        ),
        (
            Box::new(|v| {
                v["pathways"][0]["g"]
                    .as_object_mut()
                    .unwrap()
                    .remove("provenance")
                    .map(|_| ())
                    .unwrap()
            }),
            "provenance",
        ),
        (
            Box::new(|v| v["pathways"][0]["kind"] = json!("telepathic")),
            "pathways[0]",
        ),
    ];
    for (edit, needle) in cases {
        let mut v = fixture_value();
        edit(&mut v);
        let e = parse_body(&v.to_string(), "body.json", &dir)
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "expected {needle:?} in: {e}");
        assert!(e.starts_with("body.json") || e.contains("leg.json"), "{e}");
    }
}

#[test]
fn describe_lists_a_body_and_run_names_every_column_by_leg() {
    let body = fixture();
    let out = succeed(&["describe", body.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "3 legs, 3 pathways",
        "leg front",
        "drives.gapp3.g=0.14",
        "pathway middle_c1_to_front_c1 central middle.C1 -> front.C1",
        "pathway hind_contact_to_middle sensory while hind.ld trigger -> middle.C3, middle.IN4",
        "middle.pr above 90.00 deg -> hind.C1",
    ] {
        assert!(text.contains(needle), "{needle:?} in:\n{text}");
    }
    let dir = scratch_dir("body-run");
    let out = dir.join("out");
    succeed(&[
        "run",
        body.to_str().unwrap(),
        "--t-end-ms",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header: Vec<&str> = trace.lines().nth(1).unwrap().split(',').collect();
    for column in [
        "front.alpha_deg",
        "hind.beta_deg",
        "middle.IN4.V",
        "front.k_pro",
        "hind.F_dep",
        "front.trigger",
        "middle.trigger",
        "hind.trigger",
        "hind_contact_to_middle",
        "middle_retracted_to_hind",
    ] {
        assert!(header.contains(&column), "{column} in {header:?}");
    }
    let spikes = std::fs::read_to_string(out.join("spikes.csv")).unwrap();
    for leg in ["front", "middle", "hind"] {
        assert!(spikes.contains(&format!("\n{leg}.MN_dep,")), "{leg}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A state for the merged network: each leg's rest state, moved off rest
/// so that synapses and gates are partly open (a different shift per leg).
fn legs_state(body: &stickleg::model::Body) -> Vec<Vec<f64>> {
    body.legs
        .iter()
        .enumerate()
        .map(|(l, leg)| {
            let net = &leg.model.network;
            let mut y = net.initial_state();
            for (i, &o) in net.offsets.iter().enumerate() {
                y[o] += 3.0 * ((i + 7 * l) % 11) as f64 - 15.0;
            }
            y
        })
        .collect()
}

/// The body's network with its pathways silenced (every g 0, every sensory
/// input off) is the legs' networks side by side, bit for bit; each
/// central pathway adds its synaptic current and nothing else; a sensory
/// input switched on adds its drive to its targets.
#[test]
fn the_body_network_is_the_legs_networks_and_the_pathways() {
    let mut v = fixture_value();
    for p in v["pathways"].as_array_mut().unwrap() {
        p["g"]["value"] = json!(0.0);
    }
    let dir = fixture().parent().unwrap().to_path_buf();
    let silent = parse_body(&v.to_string(), "body.json", &dir).unwrap();
    let body = load_body(&fixture()).unwrap();
    let states = legs_state(&body);
    let y: Vec<f64> = states.concat();
    let merged = silent.network();
    assert_eq!(merged.names[18], "middle.C1");
    assert_eq!(merged.n_states, y.len());
    // Each leg's inputs as its model has them at a forward stance, then
    // the body's sensory inputs (off).
    let mut levels = Vec::new();
    let mut expected = Vec::new();
    for (leg, ys) in body.legs.iter().zip(&states) {
        let net = &leg.model.network;
        let own: Vec<f64> = net
            .inputs
            .iter()
            .map(|n| f64::from(n != "backward"))
            .collect();
        let mut dy = vec![0.0; ys.len()];
        net.rhs(ys, &own, &mut dy);
        expected.extend(dy);
        levels.extend(own);
    }
    assert_eq!(merged.inputs.len(), levels.len() + 2);
    assert_eq!(
        &merged.inputs[merged.inputs.len() - 2..],
        ["hind_contact_to_middle", "middle_retracted_to_hind"]
    );
    let mut with_sensory = levels.clone();
    levels.extend([0.0, 0.0]);
    let mut dy = vec![0.0; y.len()];
    merged.rhs(&y, &levels, &mut dy);
    assert_eq!(
        dy, expected,
        "silenced pathways leave each leg's right-hand side as it is"
    );

    // The central pathway middle.C1 → front.C1 (g 0.5 nS, E −75 mV, θ −30, σ 4).
    let net = body.network();
    let mut with = vec![0.0; y.len()];
    net.rhs(&y, &levels, &mut with);
    let (pre, post) = (
        net.offsets[net.neuron("middle.C1").unwrap()],
        net.offsets[net.neuron("front.C1").unwrap()],
    );
    let c = net.kinds[0].capacitance(&net.params[0]);
    let current =
        0.5 * stickleg::neuron::channels::boltzmann(y[pre], -30.0, 4.0) * (y[post] - (-75.0));
    assert!(((with[post] - dy[post]) - (-current / c)).abs() < 1e-12 * (1.0 + current.abs()));
    for i in (0..y.len()).filter(|&i| i != post) {
        assert_eq!(
            with[i], dy[i],
            "state {i}: only front.C1's V sees the central pathway"
        );
    }
    // The sensory pathway onto middle.C3 and middle.IN4 (0.2 nS, E 0 mV), on.
    with_sensory.extend([1.0, 0.0]);
    let mut on = vec![0.0; y.len()];
    net.rhs(&y, &with_sensory, &mut on);
    for name in ["middle.C3", "middle.IN4"] {
        let i = net.neuron(name).unwrap();
        let o = net.offsets[i];
        let c = net.kinds[i].capacitance(&net.params[i]);
        assert!(
            ((on[o] - with[o]) - (-0.2 * (y[o] - 0.0) / c)).abs() < 1e-12,
            "{name}"
        );
    }
    let changed = (0..y.len()).filter(|&i| on[i] != with[i]).count();
    assert_eq!(changed, 2, "the sensory input drives its two targets only");
}
