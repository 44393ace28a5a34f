//! The scenarios' settled start: reproducible from its procedure, and not
//! on a knife-edge. Perturbing any initial voltage by 1e-3 mV must change
//! no spike count and move α by less than 0.01° after 100 ms; the rest
//! start (every neuron at its leak reversal) fails the same check, which is
//! why the scenarios do not use it.

use std::path::Path;

use stickleg::cli::RUN_DEFAULTS;
use stickleg::model::{self, Scenario, StartModuli, StartState};
use stickleg::sim::closed_loop;
use stickleg::sim::config::RunConfig;
use stickleg::sim::start;

fn scenario(name: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    model::load_run_input(&dir.join(name), 14_000.0).unwrap()
}

const T_END_MS: f64 = 500.0;

/// α [deg] at every output step and the spike count per motoneuron.
fn run(s: &Scenario) -> (Vec<(f64, f64)>, [usize; 4]) {
    let mut s = s.clone();
    s.file.t_end_ms = T_END_MS;
    s.file.commands.truncate(1);
    let config = RunConfig::new(T_END_MS, RUN_DEFAULTS.integration());
    let leg = stickleg::system::leg::Leg::new(&s.model).unwrap();
    let a = leg.alpha_index();
    let mut alpha = Vec::new();
    let outcome = closed_loop::run(&s, &config, |x| {
        alpha.push((x.t, x.y[a].to_degrees()));
        Ok(())
    })
    .unwrap();
    let mut counts = [0; 4];
    for &(i, _) in &outcome.spikes {
        counts[i] += 1;
    }
    (alpha, counts)
}

/// The largest |Δα| after 100 ms and the number of perturbations (each
/// voltage +1e-3 mV) that changed a spike count.
fn sensitivity(s: &Scenario) -> (f64, usize) {
    let (alpha, counts) = run(s);
    let start = s.file.start.as_ref().unwrap();
    let (mut worst, mut changed) = (0.0f64, 0);
    for name in start.state.keys().filter(|k| k.ends_with(".V")) {
        let mut p = s.clone();
        *p.file.start.as_mut().unwrap().state.get_mut(name).unwrap() += 1e-3;
        let (a, c) = run(&p);
        if c != counts {
            changed += 1;
        }
        let d = alpha
            .iter()
            .zip(&a)
            .filter(|(x, _)| x.0 >= 100.0)
            .map(|(x, y)| (x.1 - y.1).abs())
            .fold(0.0, f64::max);
        worst = worst.max(d);
    }
    (worst, changed)
}

#[test]
fn the_settled_starts_are_robust_and_the_rest_start_is_not() {
    for name in ["forward.json", "backward.json"] {
        let s = scenario(name);
        let (worst, changed) = sensitivity(&s);
        eprintln!(
            "{name}: settled start, each voltage +1e-3 mV: largest |dalpha| after 100 ms {worst:.3e} deg, {changed} spike counts changed"
        );
        assert_eq!(changed, 0, "{name}");
        assert!(worst < 0.01, "{name}: alpha moved by {worst} deg");
    }
    // The rest start written as a start block: the same check fails.
    let mut rest = scenario("forward.json");
    rest.file.start = None;
    rest.file.alpha0_deg = 28.0;
    rest.file.beta0_deg = 30.0;
    let leg = stickleg::system::leg::Leg::new(&rest.model).unwrap();
    let mut y = leg.network.initial_state();
    y.extend_from_slice(&[28f64.to_radians(), 0.0, 30f64.to_radians(), 0.0]);
    let mu = &rest.model.muscles;
    rest.file.start = Some(StartState {
        procedure: "the rest start".into(),
        state: leg
            .state_names()
            .into_iter()
            .map(|(n, _)| n)
            .zip(y)
            .collect(),
        moduli: StartModuli(vec![
            ("k_pro".into(), mu.pr_protracted.k_first),
            ("k_ret".into(), mu.pr_protracted.k_second),
            ("k_lev".into(), mu.ld_depressed.k_first),
            ("k_dep".into(), mu.ld_depressed.k_second),
        ]),
    });
    // The block reproduces the rest start exactly.
    let mut plain = rest.clone();
    plain.file.start = None;
    assert_eq!(run(&rest), run(&plain), "the start block is the rest start");
    let (worst, changed) = sensitivity(&rest);
    eprintln!("rest start, each voltage +1e-3 mV: largest |dalpha| after 100 ms {worst:.3e} deg, {changed} spike counts changed");
    assert!(
        worst > 0.01,
        "the rest start was expected on a knife-edge (|dalpha| {worst})"
    );
}

/// `stickleg settle`'s procedure, rerun, gives the committed start.
#[test]
fn the_committed_starts_are_what_settle_computes() {
    for name in [
        "forward.json",
        "backward.json",
        "switch_fb.json",
        "switch_bf.json",
        "extensions/fti_forward.json",
    ] {
        let s = scenario(name);
        let committed = s.file.start.clone().expect("the scenario has a start");
        let warmup: f64 = committed
            .procedure
            .split("--warmup-ms ")
            .nth(1)
            .and_then(|r| r.split(':').next())
            .and_then(|w| w.parse().ok())
            .expect("the procedure names its warm-up");
        let settled = start::settle(&s, warmup).unwrap().start;
        assert_eq!(settled.procedure, committed.procedure, "{name}");
        for (k, v) in &committed.state {
            let got = settled.state[k];
            assert!(
                (got - v).abs() <= 1e-9 * v.abs().max(1.0),
                "{name}: {k} = {got}, committed {v}"
            );
        }
        let (a, b) = (settled.moduli, committed.moduli);
        let keys: Vec<&str> = a.0.iter().map(|(k, _)| k.as_str()).collect();
        let muscles = model::joint::moduli_keys(&s.model.joints);
        assert_eq!(keys, muscles, "{name}: in the muscles' order");
        for key in keys {
            let (x, y) = (a.get(key).unwrap(), b.get(key).unwrap());
            assert!(
                (x - y).abs() <= 1e-9 * y.abs().max(1.0),
                "{name}: moduli {a:?} vs {b:?}"
            );
        }
    }
}
