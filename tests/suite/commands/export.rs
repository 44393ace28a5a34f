//! `stickleg export sbml`: the exported equations evaluated against the
//! Rust right-hand side, the closed-form moduli against the coupling's
//! own law, the rest start against the network's, and bad input refused
//! before anything is written. The SBML run in other simulators is checked
//! in python/tests/test_sbml.py.

use std::collections::HashMap;

use crate::common::{expect_input_error, models, scratch, scratch_dir, succeed};
use stickleg::export::{self, Document};
use stickleg::expr::{Expr, Var};
use stickleg::model::{self, Scenario};
use stickleg::system::coupling::MuscleLaw;
use stickleg::system::leg::{Leg, Moduli};

const SCENARIOS: [&str; 4] = ["forward", "backward", "switch_fb", "switch_bf"];

/// A small deterministic generator (xorshift64*), so every run checks the
/// same states.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn within(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

fn scenario(name: &str) -> Scenario {
    model::load_run_input(&models().join(format!("{name}.json")), 1.0).unwrap()
}

fn eval(e: &Expr, values: &HashMap<String, f64>) -> f64 {
    e.eval(&|v| match v {
        Var::Named(id) => *values
            .get(id)
            .unwrap_or_else(|| panic!("{id} has no value")),
        other => panic!("{other:?} in an exported expression"),
    })
}

/// A random state of the leg in the ranges a run visits, and random inputs.
fn random_point(leg: &Leg, rng: &mut Rng) -> (Vec<f64>, Vec<f64>, Moduli) {
    let y: Vec<f64> = leg
        .state_names()
        .iter()
        .map(|(name, unit)| match (name.as_str(), *unit) {
            (_, "mV") => rng.within(-90.0, 40.0),
            ("alpha", _) => rng.within(0.3, 2.5),
            ("beta", _) => rng.within(0.3, 1.3),
            (_, "rad/s") => rng.within(-8.0, 8.0),
            _ => rng.unit(),
        })
        .collect();
    let levels = leg
        .network
        .inputs
        .iter()
        .map(|_| (rng.unit() < 0.5) as u8 as f64)
        .collect();
    let mut k = || rng.within(0.0, 2000.0);
    let moduli = Moduli::from_slice(&[k(), k(), k(), k()]);
    (y, levels, moduli)
}

/// The document's constants, the state `y`, the inputs and the moduli by id.
fn values(
    doc: &Document,
    leg: &Leg,
    y: &[f64],
    levels: &[f64],
    k: &Moduli,
) -> HashMap<String, f64> {
    let mut v: HashMap<String, f64> = doc
        .quantities
        .iter()
        .filter(|q| q.constant)
        .map(|q| (q.id.clone(), q.value.unwrap()))
        .collect();
    for ((name, _), &x) in leg.state_names().iter().zip(y) {
        v.insert(export::sbml_id(name), x);
    }
    for (name, &l) in leg.network.inputs.iter().zip(levels) {
        v.insert(export::network::input_id(name), l);
    }
    for (id, x) in [
        ("k_pro", k[0]),
        ("k_ret", k[1]),
        ("k_lev", k[2]),
        ("k_dep", k[3]),
    ] {
        v.insert(id.into(), x);
    }
    // The muscles' lengths and forces, in rule order (the moduli are given).
    for (id, e) in doc
        .assignment_rules
        .iter()
        .filter(|(id, _)| !id.starts_with("k_"))
    {
        let x = eval(e, &v);
        v.insert(id.clone(), x);
    }
    v
}

/// The size of `e`'s terms: |x| for a leaf or function value, sums of
/// sizes through + and −, products through × and ÷. Rounding errors of
/// an evaluation are bounded by a few ulps of it; a sum that cancels (dV/dt
/// near a rest point) is judged against its terms, not its small result.
fn magnitude(e: &Expr, values: &HashMap<String, f64>) -> f64 {
    let m = |x: &Expr| magnitude(x, values);
    match e {
        Expr::Add(a, b) | Expr::Sub(a, b) => m(a) + m(b),
        Expr::Mul(a, b) => m(a) * m(b),
        Expr::Div(a, b) => m(a) / eval(b, values).abs(),
        Expr::Neg(a) => m(a),
        _ => eval(e, values).abs(),
    }
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn the_exported_rate_rules_are_the_rust_right_hand_side_at_random_states() {
    let mut rng = Rng(0x5EED_0F57_1CC1_E6E6);
    let mut worst = (0.0, String::new());
    let mut points = 0;
    for name in SCENARIOS {
        let s = scenario(name);
        let doc = export::document(&s).unwrap();
        let leg = Leg::new(&s.model).unwrap();
        // Relative to the size of each rule's terms (see `magnitude`).
        let names: Vec<String> = leg
            .state_names()
            .iter()
            .map(|(n, _)| export::sbml_id(n))
            .collect();
        assert_eq!(doc.rate_rules.len(), names.len(), "one rate rule per state");
        let mut dy = vec![0.0; leg.n_states()];
        for _ in 0..300 {
            let (y, levels, k) = random_point(&leg, &mut rng);
            leg.rhs(&y, &levels, &k, &mut dy);
            let v = values(&doc, &leg, &y, &levels, &k);
            for (id, e) in &doc.rate_rules {
                let i = names.iter().position(|n| n == id).unwrap();
                let r = (eval(e, &v) - dy[i]).abs() / magnitude(e, &v).max(1e-300);
                assert!(
                    r <= 1e-12,
                    "{name}: d{id}/dt: {} vs {} (relative {r:e})",
                    eval(e, &v),
                    dy[i]
                );
                if r > worst.0 {
                    worst = (r, format!("{name} {id}"));
                }
            }
            points += 1;
        }
    }
    assert!(points >= 1000, "{points} states");
    eprintln!(
        "{points} random states; largest relative difference {:e} ({})",
        worst.0, worst.1
    );
}

#[test]
fn the_moduli_in_closed_form_follow_the_coupling_law() {
    let doc = export::document(&scenario("forward")).unwrap();
    let rule = &doc
        .assignment_rules
        .iter()
        .find(|(id, _)| id == "k_ret")
        .unwrap()
        .1;
    let b = doc.quantity("coupling_b").unwrap().value.unwrap();
    let mut rng = Rng(42);
    for _ in 0..1000 {
        let (t0, k0, k_inf) = (
            rng.within(0.0, 1e4),
            rng.within(0.0, 2000.0),
            rng.within(0.0, 2000.0),
        );
        let (a0, dur) = (rng.within(0.1, 20.0), rng.within(0.1, 5.0));
        let mut law = MuscleLaw::resting(0.0, k0, b);
        law.drive(t0, k_inf, a0, dur);
        let t = t0 + rng.within(0.0, 3.0 * dur);
        let rate = a0 + b;
        let k_start = law.value(t0);
        let mut v: HashMap<String, f64> = HashMap::new();
        for (id, x) in [
            ("coupling_b", b),
            ("k_ret_t0", t0),
            ("k_ret_k0", k_start),
            ("k_ret_target", k_inf),
            ("k_ret_rate", rate),
            ("k_ret_ap_end", t0 + dur),
            (
                "k_ret_k_end",
                k_inf - (k_inf - k_start) * (-rate * dur).exp(),
            ),
            ("k_ret_in_ap", if t < t0 + dur { 1.0 } else { 0.0 }),
        ] {
            v.insert(id.into(), x);
        }
        let exported = rule.eval(&|var| match var {
            Var::Named(id) => v[id],
            Var::Time => t,
            other => panic!("{other:?}"),
        });
        assert!(
            relative(exported, law.value(t)) <= 1e-12,
            "t = {t}: {exported} vs {}",
            law.value(t)
        );
    }
}

#[test]
fn a_rest_start_is_the_networks_rest_state_through_initial_assignments() {
    let s = model::load_run_input(&models().join("leg.json"), 1000.0).unwrap();
    assert!(s.file.start.is_none());
    let doc = export::document(&s).unwrap();
    let leg = Leg::new(&s.model).unwrap();
    let y0 = leg.network.initial_state();
    let v: HashMap<String, f64> = doc
        .quantities
        .iter()
        .filter(|q| q.constant)
        .map(|q| (q.id.clone(), q.value.unwrap()))
        .collect();
    for ((name, _), &x) in leg.network.state_names().iter().zip(&y0) {
        let id = export::sbml_id(name);
        let e = &doc
            .initial_assignments
            .iter()
            .find(|(i, _)| *i == id)
            .unwrap()
            .1;
        assert!(
            relative(eval(e, &v), x) <= 1e-12,
            "{name}: {} vs {x}",
            eval(e, &v)
        );
    }
}

#[test]
fn the_cli_writes_sbml_and_refuses_bad_input_before_writing() {
    let dir = scratch_dir("export-sbml");
    let out = dir.join("forward.xml");
    let fwd = models().join("forward.json");
    succeed(&[
        "export",
        "sbml",
        fwd.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    for needle in [
        "level=\"3\" version=\"1\"",
        "<parameter id=\"MN_pro_V\" name=\"MN_pro.V\" units=\"mV\"",
        "id=\"neurons_IN2_parameters_g_NaP\"",
        "https://doi.org/10.1152/jn.01124.2011",
        "numbers_sha256=\"",
    ] {
        assert!(text.contains(needle), "lacks {needle}");
    }
    // --omex: a zip of the manifest, the same SBML and the SED-ML.
    let omex = dir.join("forward.omex");
    succeed(&[
        "export",
        "sbml",
        fwd.to_str().unwrap(),
        "--omex",
        omex.to_str().unwrap(),
    ]);
    let archive = std::fs::read(&omex).unwrap();
    assert_eq!(&archive[..2], b"PK");
    for name in ["manifest.xml", "model.xml", "simulation.sedml"] {
        assert!(
            archive.windows(name.len()).any(|w| w == name.as_bytes()),
            "lacks {name}"
        );
    }
    assert!(
        archive.windows(text.len()).any(|w| w == text.as_bytes()),
        "the same SBML, stored"
    );
    expect_input_error(&["export", "sbml", fwd.to_str().unwrap()], &["--out"]);
    expect_input_error(
        &[
            "export",
            "sbml",
            fwd.to_str().unwrap(),
            "--omex",
            omex.to_str().unwrap(),
            "--rtol",
            "0",
        ],
        &["--rtol"],
    );
    // A missing scenario, an unwritable --out and a model that fails
    // validation: exit 2 and the file already there untouched.
    let missing = dir.join("nope.json");
    expect_input_error(
        &[
            "export",
            "sbml",
            missing.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &["nope.json"],
    );
    expect_input_error(
        &[
            "export",
            "sbml",
            fwd.to_str().unwrap(),
            "--out",
            "/nonexistent-dir/x.xml",
        ],
        &["--out /nonexistent-dir/x.xml"],
    );
    let mut bad: serde_json::Value = serde_json::from_str(model::BUILTIN_LEG).unwrap();
    bad["coupling"]["ap_duration"]["value"] = serde_json::json!(-1.0);
    let bad_path = dir.join("bad_leg.json");
    std::fs::write(&bad_path, bad.to_string()).unwrap();
    expect_input_error(
        &[
            "export",
            "sbml",
            fwd.to_str().unwrap(),
            "--model",
            bad_path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &["coupling.ap_duration"],
    );
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        text,
        "the earlier file is untouched"
    );
    let fresh = scratch("export-sbml-none");
    expect_input_error(
        &[
            "export",
            "sbml",
            missing.to_str().unwrap(),
            "--out",
            fresh.to_str().unwrap(),
        ],
        &["nope.json"],
    );
    assert!(!fresh.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
