//! Lowering the network from names to index tables, and its errors.

use serde_json::{json, Value};
use stickleg::model::{self, ModelError, BUILTIN_LEG};
use stickleg::system::network::{self, Network};

fn p(value: f64, unit: &str) -> Value {
    json!({"value": value, "unit": unit, "provenance": "guessed", "source": "test"})
}

fn nap() -> Value {
    json!({
        "C": p(20.0, "pF"), "g_L": p(2.8, "nS"), "E_L": p(-60.0, "mV"), "g_NaP": p(5.0, "nS"),
        "E_Na": p(50.0, "mV"), "theta_m": p(-40.0, "mV"), "sigma_m": p(6.0, "mV"),
        "theta_h": p(-48.0, "mV"), "sigma_h": p(6.0, "mV"), "tau_h_max": p(600.0, "ms")
    })
}

fn mn() -> Value {
    json!({
        "C": p(20.0, "pF"), "g_L": p(2.0, "nS"), "E_L": p(-65.0, "mV"), "g_Na": p(700.0, "nS"),
        "E_Na": p(50.0, "mV"), "g_K": p(180.0, "nS"), "E_K": p(-90.0, "mV"), "phi": p(5.0, "1"),
        "g_M": p(40.0, "nS"), "theta_q": p(-35.0, "mV"), "sigma_q": p(10.0, "mV"), "tau_q": p(80.0, "ms")
    })
}

fn syn(pre: &str, post: &str, kind: &str, g: f64) -> Value {
    json!({"pre": pre, "post": post, "kind": kind, "g": p(g, "nS"),
           "reversal": p(if kind == "inhibitory" { -75.0 } else { 0.0 }, "mV"),
           "threshold": p(-30.0, "mV"), "slope": p(4.0, "mV")})
}

fn small() -> Value {
    let mut v: Value = serde_json::from_str(BUILTIN_LEG).unwrap();
    v["neuron_types"] = json!({});
    v["neurons"] = json!([
        {"name": "C1", "kind": "cpg", "parameters": nap()},
        {"name": "C2", "kind": "cpg", "parameters": nap()},
        {"name": "IN1", "kind": "interneuron", "parameters": nap()},
        {"name": "MN_pro", "kind": "motoneuron", "parameters": mn()},
    ]);
    v["connections"] = json!([
        syn("C1", "C2", "inhibitory", 10.0),
        syn("C2", "C1", "inhibitory", 10.0),
        syn("C1", "IN1", "excitatory", 10.0),
        syn("IN1", "MN_pro", "inhibitory", 60.0),
    ]);
    v["drives"] = json!([{"name": "gMN", "targets": ["MN_pro"], "g": p(8.0, "nS"), "reversal": p(0.0, "mV")}]);
    v
}

fn lower(v: &Value) -> Result<Network, ModelError> {
    let m = model::parse(&v.to_string(), "net.json")?;
    network::lower(&m.file, "net.json")
}

fn expect(v: Value, path: &str, rule_part: &str) {
    match lower(&v) {
        Err(ModelError::Invalid { path: got, rule, .. }) => {
            assert_eq!(got, path, "rule: {rule}");
            assert!(rule.contains(rule_part), "`{rule}` lacks `{rule_part}`");
        }
        other => panic!("expected an error at {path}, got {other:?}"),
    }
}

#[test]
fn names_become_indices_and_states_are_laid_out_in_order() {
    let net = lower(&small()).unwrap();
    assert_eq!(net.n_states, 2 + 2 + 2 + 4);
    assert_eq!(net.offsets, vec![0, 2, 4, 6]);
    let names: Vec<String> = net.state_names().into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, ["C1.V", "C1.h", "C2.V", "C2.h", "IN1.V", "IN1.h", "MN_pro.V", "MN_pro.h_Na", "MN_pro.n", "MN_pro.q"]);
    assert_eq!(net.state_names()[0].1, "mV");
    let s = net.synapses[3];
    assert_eq!((s.pre, s.post, s.g, s.e_rev), (2, 3, 60.0, -75.0));
    assert_eq!(net.drives[0].post, 3);
}

#[test]
fn unknown_neuron_names_the_json_path() {
    let mut v = small();
    v["connections"][2]["post"] = json!("IN9");
    expect(v, "connections[2].post", "must name a neuron");
    let mut v = small();
    v["drives"][0]["targets"] = json!(["MN_pro", "MN_ret"]);
    expect(v, "drives[0].targets[1]", "must name a neuron");
    let mut v = small();
    v["connections"][2]["gated_by"] = json!({"neuron": "SF", "threshold": p(-30.0, "mV"), "slope": p(4.0, "mV")});
    expect(v, "connections[2].gated_by.neuron", "must name a neuron");
}

#[test]
fn duplicates_are_refused() {
    let mut v = small();
    v["connections"].as_array_mut().unwrap().push(syn("C1", "IN1", "excitatory", 3.0));
    expect(v, "connections[4]", "duplicates connections[2]");
    let mut v = small();
    v["neurons"][2]["name"] = json!("C1");
    expect(v, "neurons[2].name", "duplicates neurons[0].name");
    let mut v = small();
    let again = v["drives"][0].clone();
    v["drives"].as_array_mut().unwrap().push(again);
    expect(v, "drives[1].name", "duplicates drives[0].name");
    let mut v = small();
    v["drives"][0]["targets"] = json!([]);
    expect(v, "drives[0].targets", "at least one");
}

#[test]
fn kind_defaults_fill_in_and_are_checked_at_their_own_path() {
    let mut v = small();
    let mut defaults = mn();
    defaults["g_M"] = p(12.0, "nS");
    v["neuron_types"] = json!({"motoneuron": defaults});
    v["neurons"][3]["parameters"].as_object_mut().unwrap().remove("g_M");
    let net = lower(&v).unwrap();
    match net.params[3] {
        network::NeuronParams::Mn(m) => assert_eq!(m.g_m, 12.0),
        other => panic!("{other:?}"),
    }
    // A neuron's own value wins over its kind's default.
    let mut v2 = v.clone();
    v2["neurons"][3]["parameters"]["g_M"] = p(30.0, "nS");
    match lower(&v2).unwrap().params[3] {
        network::NeuronParams::Mn(m) => assert_eq!(m.g_m, 30.0),
        other => panic!("{other:?}"),
    }
    let mut v3 = v.clone();
    v3["neuron_types"]["motoneuron"]["g_M"] = p(-1.0, "nS");
    expect(v3, "neuron_types.motoneuron.g_M.value", ">= 0");
    let mut v4 = v;
    v4["neuron_types"]["motoneuron"]["g_NaP"] = p(1.0, "nS");
    expect(v4, "neuron_types.motoneuron.g_NaP", "not a parameter of kind motoneuron");
}

#[test]
fn parameters_are_checked_per_kind() {
    let mut v = small();
    v["neurons"][3]["parameters"].as_object_mut().unwrap().remove("g_M");
    expect(v, "neurons[3].parameters.g_M", "required for kind motoneuron");
    let mut v = small();
    v["neurons"][0]["parameters"]["g_Na"] = p(10.0, "nS");
    expect(v, "neurons[0].parameters.g_Na", "not a parameter of kind cpg");
    let mut v = small();
    v["neurons"][1]["parameters"]["C"] = p(-20.0, "pF");
    expect(v, "neurons[1].parameters.C.value", "> 0");
    let mut v = small();
    v["neurons"][1]["parameters"]["g_L"] = p(2.8, "mS");
    expect(v, "neurons[1].parameters.g_L.unit", "\"nS\"");
}

#[test]
fn synapses_follow_the_model_rules() {
    let mut v = small();
    v["connections"].as_array_mut().unwrap().push(syn("MN_pro", "C1", "excitatory", 1.0));
    expect(v, "connections[4].pre", "nonspiking");
    let mut v = small();
    v["connections"][0]["post"] = json!("C1");
    expect(v, "connections[0].post", "must differ from pre");
    let mut v = small();
    v["connections"][0]["g"]["value"] = json!(-1.0);
    match lower(&v) {
        Err(e) => assert_eq!(e.json_path(), Some("connections[0].g.value")),
        Ok(_) => panic!("negative conductance accepted"),
    }
    // A conductance beyond f64 (non-finite) is refused by the parser at its path.
    let text = small().to_string().replacen("\"value\":60.0", "\"value\":1e999", 1);
    let e = model::parse(&text, "net.json").unwrap_err();
    assert_eq!(e.json_path(), Some("connections[3].g.value"), "{e}");
}
