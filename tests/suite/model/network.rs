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
        Err(ModelError::Invalid {
            path: got, rule, ..
        }) => {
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
    assert_eq!(
        names,
        [
            "C1.V",
            "C1.h",
            "C2.V",
            "C2.h",
            "IN1.V",
            "IN1.h",
            "MN_pro.V",
            "MN_pro.h_Na",
            "MN_pro.n",
            "MN_pro.q"
        ]
    );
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
    v["connections"][2]["gated_by"] =
        json!({"neuron": "SF", "threshold": p(-30.0, "mV"), "slope": p(4.0, "mV")});
    expect(v, "connections[2].gated_by.neuron", "must name a neuron");
}

#[test]
fn duplicates_are_refused() {
    let mut v = small();
    v["connections"]
        .as_array_mut()
        .unwrap()
        .push(syn("C1", "IN1", "excitatory", 3.0));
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
    v["neurons"][3]["parameters"]
        .as_object_mut()
        .unwrap()
        .remove("g_M");
    let net = lower(&v).unwrap();
    assert_eq!(net.parameter(3, "g_M"), Some(12.0));
    // A neuron's own value wins over its kind's default.
    let mut v2 = v.clone();
    v2["neurons"][3]["parameters"]["g_M"] = p(30.0, "nS");
    assert_eq!(lower(&v2).unwrap().parameter(3, "g_M"), Some(30.0));
    let mut v3 = v.clone();
    v3["neuron_types"]["motoneuron"]["g_M"] = p(-1.0, "nS");
    expect(v3, "neuron_types.motoneuron.g_M.value", ">= 0");
    let mut v4 = v;
    v4["neuron_types"]["motoneuron"]["g_NaP"] = p(1.0, "nS");
    expect(
        v4,
        "neuron_types.motoneuron.g_NaP",
        "not a parameter of kind motoneuron",
    );
}

#[test]
fn parameters_are_checked_per_kind() {
    let mut v = small();
    v["neurons"][3]["parameters"]
        .as_object_mut()
        .unwrap()
        .remove("g_M");
    expect(
        v,
        "neurons[3].parameters.g_M",
        "required for kind motoneuron",
    );
    let mut v = small();
    v["neurons"][0]["parameters"]["g_Na"] = p(10.0, "nS");
    expect(
        v,
        "neurons[0].parameters.g_Na",
        "not a parameter of kind cpg",
    );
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
    v["connections"]
        .as_array_mut()
        .unwrap()
        .push(syn("MN_pro", "C1", "excitatory", 1.0));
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
    let text = small()
        .to_string()
        .replacen("\"value\":60.0", "\"value\":1e999", 1);
    let e = model::parse(&text, "net.json").unwrap_err();
    assert_eq!(e.json_path(), Some("connections[3].g.value"), "{e}");
}

fn s_inf(v: f64, theta: f64, sigma: f64) -> f64 {
    1.0 / (1.0 + (-(v - theta) / sigma).exp())
}

/// The reference network's right-hand side, term by term, against the
/// membrane equations written out by hand for one interneuron (two gated
/// synapses and a tonic inhibitory drive) and one CPG neuron (persistent
/// sodium, mutual inhibition, drive, IN7 inhibition).
#[test]
fn rhs_matches_the_membrane_equations_written_out() {
    let m = model::builtin();
    let net = network::lower(&m.file, "leg.json").unwrap();
    let mut y = net.initial_state();
    let v = |name: &str| net.offsets[net.neuron(name).unwrap()];
    for (name, volts) in [
        ("C1", -30.0),
        ("C2", -50.0),
        ("SF", -20.0),
        ("SB", -55.0),
        ("IN1", -45.0),
        ("C3", -35.0),
        ("C4", -58.0),
        ("IN7", -40.0),
    ] {
        y[v(name)] = volts;
    }
    y[v("C3") + 1] = 0.4;
    y[v("IN1") + 1] = 0.5;
    let levels = vec![0.0, 1.0, 0.0]; // beta_trigger off, forward on, backward off
    assert_eq!(net.inputs, ["beta_trigger", "forward", "backward"]);
    let mut dy = vec![0.0; net.n_states];
    net.rhs(&y, &levels, &mut dy);

    // IN1: C 20 pF, g_L 2.8 nS at −60 mV, the calibrated persistent sodium
    // (g_NaP 8 nS at 50 mV, m∞ θ −40 σ 6, h = 0.5 here); C1→IN1 gated by SB,
    // C2→IN1 gated by SF, both 10 nS at 0 mV with θ −45 mV, gates at θ −40 mV;
    // gd1 1.6 nS at −75 mV.
    let vin = -45.0;
    let g_nap = m
        .file
        .neurons
        .iter()
        .find(|n| n.name == "IN1")
        .unwrap()
        .parameters["g_NaP"]
        .value;
    assert_eq!(g_nap, 8.0);
    let i = g_nap * s_inf(vin, -40.0, 6.0) * 0.5 * (vin - 50.0)
        + 2.8 * (vin + 60.0)
        + 10.0 * s_inf(-30.0, -45.0, 4.0) * (1.0 - s_inf(-55.0, -40.0, 4.0)) * vin
        + 10.0 * s_inf(-50.0, -45.0, 4.0) * (1.0 - s_inf(-20.0, -40.0, 4.0)) * vin
        + 1.6 * (vin + 75.0);
    approx::assert_relative_eq!(dy[v("IN1")], -i / 20.0, max_relative = 1e-12);

    // C3: type A with the calibrated τ̄_h, g_NaP 5 nS; C4→C3 10 nS and IN7→C3 2 nS
    // inhibitory at −75 mV (θ −30 mV); gapp3 at 0 mV.
    let gapp3 = m
        .file
        .drives
        .iter()
        .find(|d| d.name == "gapp3")
        .unwrap()
        .g
        .value;
    let tau_h_max = m.file.neuron_types.of("cpg")["tau_h_max"].value;
    let (vc, h) = (-35.0, 0.4);
    let m_inf = s_inf(vc, -40.0, 6.0);
    let i = 5.0 * m_inf * h * (vc - 50.0)
        + 2.8 * (vc + 60.0)
        + 10.0 * s_inf(-58.0, -30.0, 4.0) * (vc + 75.0)
        + 2.0 * s_inf(-40.0, -30.0, 4.0) * (vc + 75.0)
        + gapp3 * vc;
    approx::assert_relative_eq!(dy[v("C3")], -i / 20.0, max_relative = 1e-12);
    let h_inf = 1.0 - s_inf(vc, -48.0, 6.0);
    let tau_h = tau_h_max / ((vc + 48.0) / 12.0).cosh();
    approx::assert_relative_eq!(dy[v("C3") + 1], (h_inf - h) / tau_h, max_relative = 1e-12);
}

/// A switched drive onto a passive cell: the solver's trajectory against the
/// piecewise exponential solution, across both switching times.
#[test]
fn switched_input_onto_a_passive_cell_follows_the_exact_solution() {
    use stickleg::sim::calibrate::solver_options;
    use stickleg::sim::openloop::{simulate, Run, Switch};
    let m = model::builtin();
    let full = network::lower(&m.file, "leg.json").unwrap();
    let keep: Vec<bool> = full.names.iter().map(|n| n == "IN4").collect();
    let net = full.subnetwork(&keep);
    assert_eq!(net.drives.len(), 1, "IN4 alone keeps only its beta input");
    let beta = net.input("beta_trigger").unwrap();
    let (c, g_l, e_l, g_b) = (20.0, 2.8, -60.0, 5.0);
    let mut y0 = net.initial_state();
    y0[0] = -40.0;
    let run = Run {
        y0,
        t_end: 80.0,
        levels: vec![0.0; net.inputs.len()],
        switches: vec![
            Switch {
                t: 20.0,
                input: beta,
                level: 1.0,
            },
            Switch {
                t: 50.0,
                input: beta,
                level: 0.0,
            },
        ],
        probes: &[],
        sample_dt: Some(1.0),
    };
    let trace = simulate(&net, &run, &solver_options()).unwrap();
    assert_eq!(trace.samples.len(), 81);
    let relax = |v0: f64, v_inf: f64, tau: f64, t: f64| v_inf + (v0 - v_inf) * (-t / tau).exp();
    let tau_off = c / g_l;
    let (v_on, tau_on) = ((g_l * e_l) / (g_l + g_b), c / (g_l + g_b));
    let v20 = relax(-40.0, e_l, tau_off, 20.0);
    let v50 = relax(v20, v_on, tau_on, 30.0);
    let mut worst: f64 = 0.0;
    for (t, y) in &trace.samples {
        let exact = if *t <= 20.0 {
            relax(-40.0, e_l, tau_off, *t)
        } else if *t <= 50.0 {
            relax(v20, v_on, tau_on, t - 20.0)
        } else {
            relax(v50, e_l, tau_off, t - 50.0)
        };
        worst = worst.max((y[0] - exact).abs());
    }
    assert!(worst < 1e-5, "largest deviation {worst} mV");
    assert_eq!(trace.stats.reinits, 2, "one restart per switch");
}

/// A motoneuron's four equations written out (Wang–Buzsáki kinetics with
/// φ = 5, M-current adaptation, gMN drive, IN1 inhibition).
#[test]
fn motoneuron_rhs_matches_its_equations_written_out() {
    let m = model::builtin();
    let net = network::lower(&m.file, "leg.json").unwrap();
    let mut y = net.initial_state();
    let o = net.offsets[net.neuron("MN_pro").unwrap()];
    let vin1 = net.offsets[net.neuron("IN1").unwrap()];
    let (v, h, n, q) = (-52.0, 0.6, 0.3, 0.2);
    y[o..o + 4].copy_from_slice(&[v, h, n, q]);
    y[vin1] = -33.0;
    let mut dy = vec![0.0; net.n_states];
    net.rhs(&y, &[0.0, 1.0, 0.0], &mut dy);

    let am = 0.1 * (v + 35.0) / (1.0 - (-(v + 35.0) / 10.0_f64).exp());
    let bm = 4.0 * (-(v + 60.0) / 18.0_f64).exp();
    let minf = am / (am + bm);
    let ah = 0.07 * (-(v + 58.0) / 20.0_f64).exp();
    let bh = 1.0 / (1.0 + (-(v + 28.0) / 10.0_f64).exp());
    let an = 0.01 * (v + 34.0) / (1.0 - (-(v + 34.0) / 10.0_f64).exp());
    let bn = 0.125 * (-(v + 44.0) / 80.0_f64).exp();
    let i = 700.0 * minf.powi(3) * h * (v - 50.0)
        + 180.0 * n.powi(4) * (v + 90.0)
        + 2.0 * (v + 65.0)
        + 40.0 * q * (v + 90.0)
        + 8.0 * v
        + 60.0 * s_inf(-33.0, -30.0, 4.0) * (v + 75.0);
    approx::assert_relative_eq!(dy[o], -i / 20.0, max_relative = 1e-12);
    approx::assert_relative_eq!(
        dy[o + 1],
        5.0 * (ah * (1.0 - h) - bh * h),
        max_relative = 1e-12
    );
    approx::assert_relative_eq!(
        dy[o + 2],
        5.0 * (an * (1.0 - n) - bn * n),
        max_relative = 1e-12
    );
    let qinf = s_inf(v, -35.0, 10.0);
    approx::assert_relative_eq!(dy[o + 3], (qinf - q) / 80.0, max_relative = 1e-12);
}
