//! A neuron kind written here, outside the crate, and registered at run
//! time: it needs only its descriptor (states, parameters with units,
//! ranges and defaults, currents, Jacobian, rest state). The loader checks a
//! model against it, the network and its Jacobian use it, and the closed
//! loop runs with it, without any edit to the crate.

use serde_json::{json, Value};
use stickleg::cli::RUN_DEFAULTS;
use stickleg::model::{self, ModelError, Scenario, BUILTIN_LEG};
use stickleg::neuron::channels::{boltzmann, boltzmann_prime};
use stickleg::neuron::{Field, Kind, Range, Registry};
use stickleg::sim::closed_loop;
use stickleg::sim::config::{Integration, RunConfig};

/// A leaky cell with a slow voltage-gated potassium current:
///   C dV/dt = −g_L (V − E_L) − g_w w (V − E_w) − I_syn
///   dw/dt   = (w∞(V) − w) / τ_w
struct Adapting;

static ADAPTING: Adapting = Adapting;

const STATES: [Field; 2] = [
    Field::new("V", "mV", Range::Any),
    Field::new("w", "1", Range::Any),
];

const fn with_default(f: Field, v: f64) -> Field {
    Field {
        default: Some(v),
        ..f
    }
}

const PARAMETERS: [Field; 7] = [
    Field::new("C", "pF", Range::Positive),
    Field::new("g_L", "nS", Range::NonNegative),
    Field::new("E_L", "mV", Range::Any),
    with_default(Field::new("g_w", "nS", Range::NonNegative), 4.0),
    with_default(Field::new("E_w", "mV", Range::Any), -90.0),
    with_default(Field::new("theta_w", "mV", Range::Any), -45.0),
    with_default(Field::new("tau_w", "ms", Range::Positive), 150.0),
];
/// The slope of w∞ is fixed by the kind [mV].
const SIGMA_W: f64 = 5.0;

impl Kind for Adapting {
    fn name(&self) -> &'static str {
        "adapting"
    }
    fn states(&self) -> &'static [Field] {
        &STATES
    }
    fn parameters(&self) -> &'static [Field] {
        &PARAMETERS
    }
    fn spiking(&self) -> bool {
        false
    }
    fn currents(&self, p: &[f64], y: &[f64], dy: &mut [f64]) {
        let (v, w) = (y[0], y[1]);
        dy[0] = -(p[1] * (v - p[2]) + p[3] * w * (v - p[4]));
        dy[1] = (boltzmann(v, p[5], SIGMA_W) - w) / p[6];
    }
    fn jacobian(&self, p: &[f64], y: &[f64], add: &mut dyn FnMut(usize, usize, f64)) {
        let (v, w) = (y[0], y[1]);
        add(0, 0, -(p[1] + p[3] * w) / p[0]);
        add(0, 1, -p[3] * (v - p[4]) / p[0]);
        add(1, 0, boltzmann_prime(v, p[5], SIGMA_W) / p[6]);
        add(1, 1, -1.0 / p[6]);
    }
    fn rest(&self, p: &[f64], y: &mut [f64]) {
        y[0] = p[2];
        y[1] = boltzmann(p[2], p[5], SIGMA_W);
    }
}

fn p(value: f64, unit: &str) -> Value {
    json!({"value": value, "unit": unit, "provenance": "guessed", "source": "test"})
}

/// The reference leg plus one cell of the test kind, driven by C1 and
/// driving nothing (so the leg's own behaviour is untouched).
fn leg_with_extra_cell() -> Value {
    let mut v: Value = serde_json::from_str(BUILTIN_LEG).unwrap();
    v["neurons"].as_array_mut().unwrap().push(json!({
        "name": "X", "kind": "adapting",
        "parameters": {"C": p(15.0, "pF"), "g_L": p(2.0, "nS"), "E_L": p(-62.0, "mV")}
    }));
    v["connections"].as_array_mut().unwrap().push(json!({
        "pre": "C1", "post": "X", "kind": "excitatory", "g": p(3.0, "nS"),
        "reversal": p(0.0, "mV"), "threshold": p(-40.0, "mV"), "slope": p(3.0, "mV")
    }));
    v
}

fn registry() -> Registry {
    Registry::standard().with(&ADAPTING)
}

fn invalid_path(r: Result<model::Model, ModelError>) -> (String, String) {
    match r {
        Err(ModelError::Invalid { path, rule, .. }) => (path, rule),
        other => panic!(
            "expected an invalid model, got {:?}",
            other.map(|m| m.label)
        ),
    }
}

#[test]
fn an_unregistered_kind_is_refused_at_its_path_naming_the_known_kinds() {
    let text = leg_with_extra_cell().to_string();
    let (path, rule) = invalid_path(model::parse(&text, "x.json"));
    let n = serde_json::from_str::<Value>(&text).unwrap()["neurons"]
        .as_array()
        .unwrap()
        .len();
    assert_eq!(path, format!("neurons[{}].kind", n - 1));
    assert!(rule.contains("cpg, interneuron, motoneuron"), "{rule}");
}

#[test]
fn the_descriptor_supplies_defaults_state_names_and_range_rules() {
    let m = model::parse_with(&leg_with_extra_cell().to_string(), "x.json", &registry()).unwrap();
    let net = &m.network;
    let x = net.neuron("X").unwrap();
    assert_eq!(net.parameter(x, "g_w"), Some(4.0), "the kind's default");
    assert_eq!(net.parameter(x, "C"), Some(15.0), "the neuron's own value");
    let names: Vec<String> = net.state_names().into_iter().map(|(n, _)| n).collect();
    assert_eq!(&names[names.len() - 2..], ["X.V", "X.w"]);
    assert_eq!(net.n_states, 44 + 2);
    // A kind's default entry in the file is checked by the same table.
    let mut v = leg_with_extra_cell();
    v["neuron_types"]["adapting"] = json!({"tau_w": p(-1.0, "ms")});
    let (path, rule) = invalid_path(model::parse_with(&v.to_string(), "x.json", &registry()));
    assert_eq!(
        (path.as_str(), rule.as_str()),
        ("neuron_types.adapting.tau_w.value", "must be > 0")
    );
    let mut v = leg_with_extra_cell();
    v["neurons"].as_array_mut().unwrap().last_mut().unwrap()["parameters"]["g_w"] = p(1.0, "mS");
    let (path, _) = invalid_path(model::parse_with(&v.to_string(), "x.json", &registry()));
    assert!(path.ends_with("].parameters.g_w.unit"), "{path}");
}

#[test]
fn the_network_uses_its_currents_and_its_jacobian() {
    let m = model::parse_with(&leg_with_extra_cell().to_string(), "x.json", &registry()).unwrap();
    let net = &m.network;
    let x = net.neuron("X").unwrap();
    let c1 = net.neuron("C1").unwrap();
    let o = net.offsets[x];
    let mut y = net.initial_state();
    // The rest state is the kind's: V at E_L, w at w∞(E_L).
    assert_eq!(y[o], -62.0);
    assert_eq!(y[o + 1], boltzmann(-62.0, -45.0, SIGMA_W));
    y[o] = -50.0;
    y[o + 1] = 0.3;
    y[net.offsets[c1]] = -35.0;
    let levels = vec![1.0; net.inputs.len()];
    let mut dy = vec![0.0; net.n_states];
    net.rhs(&y, &levels, &mut dy);
    let s = boltzmann(-35.0, -40.0, 3.0);
    let want_v = -(2.0 * (-50.0 + 62.0) + 4.0 * 0.3 * (-50.0 + 90.0) + 3.0 * s * (-50.0)) / 15.0;
    assert!((dy[o] - want_v).abs() < 1e-12, "{} vs {want_v}", dy[o]);
    let want_w = (boltzmann(-50.0, -45.0, SIGMA_W) - 0.3) / 150.0;
    assert!((dy[o + 1] - want_w).abs() < 1e-15);

    let layout = net.jacobian_layout();
    let mut values = vec![0.0; layout.nnz()];
    net.add_jacobian(&layout, 0, &y, &levels, &mut values);
    let entry = |r: usize, c: usize| layout.position(r, c).map_or(0.0, |k| values[k]);
    for col in [o, o + 1, net.offsets[c1]] {
        let h = 1e-4;
        let (mut up, mut down) = (y.clone(), y.clone());
        up[col] += h;
        down[col] -= h;
        let (mut fu, mut fd) = (vec![0.0; net.n_states], vec![0.0; net.n_states]);
        net.rhs(&up, &levels, &mut fu);
        net.rhs(&down, &levels, &mut fd);
        for row in [o, o + 1] {
            let numeric = (fu[row] - fd[row]) / (2.0 * h);
            assert!(
                (entry(row, col) - numeric).abs() <= 1e-6 * (1.0 + numeric.abs()),
                "J[{row}][{col}] = {} vs {numeric}",
                entry(row, col)
            );
        }
    }
}

#[test]
fn the_closed_loop_runs_with_the_new_kind() {
    let text = leg_with_extra_cell().to_string();
    let m = model::parse_with(&text, "x.json", &registry()).unwrap();
    let x = m.network.neuron("X").unwrap();
    let v_index = m.network.offsets[x];
    let scenario = Scenario::default_for(m, None, text, 300.0);
    let mut v = Vec::new();
    let outcome = closed_loop::run(
        &scenario,
        &RunConfig::new(300.0, Integration::Monolithic(RUN_DEFAULTS.options())),
        |s| {
            v.push(s.y[v_index]);
            Ok(())
        },
    )
    .unwrap();
    assert!(!outcome.spikes.is_empty(), "the motoneurons fire");
    // Driven between its leak (and w's) reversal and the synapse's 0 mV.
    assert!(v.iter().all(|&v| (-90.0..0.0).contains(&v)), "{v:?}");
    assert!(v.iter().any(|&vx| vx > -62.0 + 1.0), "C1 depolarises X");
}

#[test]
fn a_kind_without_expressions_cannot_be_exported_and_the_error_names_it() {
    let text = leg_with_extra_cell().to_string();
    let m = model::parse_with(&text, "x.json", &registry()).unwrap();
    let scenario = Scenario::default_for(m, None, text, 300.0);
    let e = stickleg::export::document(&scenario).unwrap_err();
    assert_eq!(
        e.to_string(),
        "neuron X: kind adapting states no expressions, so it cannot be exported"
    );
}
