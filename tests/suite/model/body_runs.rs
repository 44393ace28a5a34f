//! Running bodies: a body of one leg is that leg, number for number; a
//! three-leg body gives the same onsets and angles in both integrators.

use std::path::{Path, PathBuf};

use stickleg::cli::RUN_DEFAULTS;
use stickleg::model::{self, Scenario};
use stickleg::sim::closed_loop;
use stickleg::sim::config::{Integration, RunConfig};
use stickleg::sim::outcome::Outcome;
use stickleg::sim::setups::REFERENCE_DEFAULTS;

use crate::common::scratch_dir;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// The run's defaults, partitioned or in one instance; or (`reference`)
/// the reference setup: monolithic BDF at rtol 1e-10, atol 1e-12, on KLU
/// (the body's Jacobian of 156 states is sparse).
fn config(t_end: f64, partitioned: bool, reference: bool) -> RunConfig {
    let integration = match (partitioned, reference) {
        (_, true) => Integration::Monolithic(stickleg::cvode::Options {
            nonlinear: stickleg::cvode::Nonlinear::NEWTON_KLU,
            ..REFERENCE_DEFAULTS.options()
        }),
        (true, false) => RUN_DEFAULTS.integration(),
        (false, false) => Integration::Monolithic(RUN_DEFAULTS.options()),
    };
    RunConfig {
        keep_events: true,
        ..RunConfig::new(t_end, integration)
    }
}

/// Every output row (t, state, moduli, forces, sensors) and the outcome.
type Rows = Vec<(f64, Vec<f64>, Vec<f64>, Vec<f64>, Vec<bool>)>;

fn run(s: &Scenario, config: &RunConfig) -> (Rows, Outcome) {
    let mut rows = Vec::new();
    let outcome = closed_loop::run(s, config, |x| {
        rows.push((
            x.t,
            x.y.to_vec(),
            x.k.as_slice().to_vec(),
            x.forces.as_slice().to_vec(),
            x.sensors.to_vec(),
        ));
        Ok(())
    })
    .unwrap();
    (rows, outcome)
}

#[test]
fn a_body_of_one_leg_is_that_leg_bit_for_bit_in_both_integrators() {
    let dir = scratch_dir("body-of-one");
    let leg = root().join("models/leg.json");
    let body = dir.join("one.json");
    let text = serde_json::json!({
        "format": "stickleg-body/1",
        "name": "one",
        "legs": [{"name": "middle", "model": leg}],
    });
    std::fs::write(&body, text.to_string()).unwrap();
    let t_end = 1200.0;
    let plain = model::load_run_input(&leg, t_end).unwrap();
    let whole = model::load_run_input(&body, t_end).unwrap();
    assert!(whole.model.is_body() && !plain.model.is_body());
    for partitioned in [false, true] {
        let config = config(t_end, partitioned, false);
        let (a, oa) = run(&plain, &config);
        let (b, ob) = run(&whole, &config);
        assert_eq!(a.len(), b.len());
        // Bit for bit: f64 equality of every number of every row.
        assert!(a == b, "partitioned {partitioned}: the rows differ");
        assert_eq!(oa.spikes, ob.spikes, "partitioned {partitioned}");
        assert_eq!(oa.sensor_changes, ob.sensor_changes);
        assert_eq!(oa.stats, ob.stats);
        assert!(oa.spikes.len() > 20, "{} onsets", oa.spikes.len());
    }
    // Only the names carry the leg.
    let names = |s: &Scenario| -> Vec<String> {
        let leg = stickleg::system::leg::Leg::new(&s.model).unwrap();
        let sensors = &s.model.closed_loop().unwrap().sensors;
        let layout = stickleg::session::run::layout(&leg, sensors);
        layout.header().split(',').map(String::from).collect()
    };
    let (p, w) = (names(&plain), names(&whole));
    assert_eq!(p.len(), w.len());
    for (p, w) in p.iter().zip(&w) {
        let stripped = w.strip_prefix("middle.").unwrap_or(w);
        assert_eq!(p, stripped);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The accuracy bar of the partitioned integration: its run defaults give
/// onsets within 10 µs and angles within 0.05° of the monolithic reference
/// solve (BDF, rtol 1e-10), on the three-leg fixture (two sensory
/// pathways, one central); so does the partitioned solve at rtol = atol =
/// 1e-10.
#[test]
fn three_legs_partitioned_meet_the_bar_against_monolithic() {
    let path = root().join("tests/fixtures/bodies/three_legs.json");
    let t_end = 1000.0;
    let s = model::load_run_input(&path, t_end).unwrap();
    let (m, om) = run(&s, &config(t_end, false, true));
    let (p, op) = run(&s, &config(t_end, true, false));
    assert_eq!(om.spikes.len(), op.spikes.len());
    assert!(om.spikes.len() > 500, "{} onsets", om.spikes.len());
    for (a, b) in om.spikes.iter().zip(&op.spikes) {
        assert_eq!(a.0, b.0);
        assert!((a.1 - b.1).abs() < 0.01, "{a:?} vs {b:?}");
    }
    // Every sensor switched the same times, each within 10 µs.
    assert_eq!(om.sensor_changes.len(), op.sensor_changes.len());
    let sensors = s.model.closed_loop().unwrap().sensors.len();
    assert_eq!(sensors, 5, "three triggers and two pathways");
    for (a, b) in om.sensor_changes.iter().zip(&op.sensor_changes) {
        assert_eq!((a.1, a.2), (b.1, b.2));
        assert!((a.0 - b.0).abs() < 0.01, "{a:?} vs {b:?}");
    }
    let switched: std::collections::BTreeSet<usize> =
        om.sensor_changes.iter().map(|c| c.1).collect();
    assert_eq!(switched.len(), sensors, "every sensor switched");
    // And partitioned at the reference's tolerances (rtol = atol = 1e-10).
    let tight = stickleg::sim::request::SolverRequest {
        partitioned: Some(true),
        rtol: Some(1e-10),
        atol: Some(1e-10),
        ..Default::default()
    };
    let integration = tight
        .integration(&RUN_DEFAULTS, &stickleg::sim::request::Flags)
        .unwrap();
    let (_, o10) = run(
        &s,
        &RunConfig {
            keep_events: true,
            ..RunConfig::new(t_end, integration)
        },
    );
    assert_eq!(om.spikes.len(), o10.spikes.len());
    for (a, b) in om.spikes.iter().zip(&o10.spikes) {
        assert!(a.0 == b.0 && (a.1 - b.1).abs() < 0.01, "{a:?} vs {b:?}");
    }
    let alpha = stickleg::system::leg::Leg::new(&s.model)
        .unwrap()
        .alpha_index();
    let mut worst: f64 = 0.0;
    for (a, b) in m.iter().zip(&p) {
        assert_eq!(a.0, b.0);
        for i in (alpha..a.1.len()).step_by(2) {
            worst = worst.max((a.1[i] - b.1[i]).abs().to_degrees());
        }
    }
    assert!(worst < 0.05, "angles {worst} deg apart");
}

/// A run holds one inertia scale and one coupling: legs that differ in
/// them are refused at load, naming the leg.
#[test]
fn legs_that_differ_in_what_a_run_shares_are_refused() {
    let dir = scratch_dir("body-shared");
    let leg = root().join("models/leg.json");
    for (path, value, rule) in [
        ("coupling.b", 0.02, "must have the first leg's coupling"),
        ("mechanics.inertia_scale", 0.5, "mechanics.inertia_scale"),
    ] {
        let body = dir.join("two.json");
        let text = serde_json::json!({
            "format": "stickleg-body/1",
            "name": "two",
            "legs": [
                {"name": "front", "model": leg},
                {"name": "hind", "model": leg, "overrides": {path: value}},
            ],
        });
        std::fs::write(&body, text.to_string()).unwrap();
        let e = model::load_run_input(&body, 100.0).unwrap_err().to_string();
        assert!(e.contains("`legs[1].model`") && e.contains(rule), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `settle --phase` starts each leg at its phase: three uncoupled copies of
/// the leg started a quarter and a half cycle apart keep those lags, which
/// run.json's `body_steps` and `run`'s lines report. A leg started at phase
/// φ after its touch-down touches down again (1 − φ) of a cycle later, so
/// its touch-downs fall at 1 − φ of the front leg's cycle.
#[test]
fn settled_phases_hold_in_uncoupled_legs_and_run_reports_them() {
    let dir = scratch_dir("body-phases");
    let leg = root().join("models/leg.json");
    let body = serde_json::json!({
        "format": "stickleg-body/1",
        "name": "uncoupled",
        "legs": [
            {"name": "front", "model": leg},
            {"name": "middle", "model": leg},
            {"name": "hind", "model": leg},
        ],
    });
    std::fs::write(dir.join("body.json"), body.to_string()).unwrap();
    let scenario = serde_json::json!({
        "format": "stickleg-scenario/1",
        "name": "uncoupled_forward",
        "model": "body.json",
        "t_end_ms": 3000.0,
        "alpha0_deg": 28.0,
        "beta0_deg": 30.0,
        "commands": [{"t_ms": 0.0, "direction": "forward"}],
    });
    let path = dir.join("scenario.json");
    std::fs::write(&path, scenario.to_string()).unwrap();
    let p = path.to_str().unwrap();
    let out = dir.join("out");
    crate::common::succeed(&[
        "settle",
        p,
        "--phase",
        "middle=0.25",
        "--phase",
        "hind=0.5",
        "--write",
    ]);
    let ran = crate::common::succeed(&["run", p, "--out", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&ran.stdout);
    assert!(
        text.contains("phase of hind touch-downs in front's cycle"),
        "{text}"
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let steps = &record["body_steps"];
    for (k, want) in [(0, 0.75), (1, 0.5)] {
        let p = &steps["phases"][k];
        let mean = p["mean_phase"].as_f64().unwrap();
        assert!((mean - want).abs() < 0.02, "{p}");
        assert!(p["vector_strength"].as_f64().unwrap() > 0.999, "{p}");
    }
    for l in steps["legs"].as_array().unwrap() {
        assert!(
            (l["period_ms"].as_f64().unwrap() - 500.0).abs() < 25.0,
            "{l}"
        );
        assert!(l["steps"].as_u64().unwrap() >= 3, "{l}");
    }
    // A phase for a leg the body lacks is refused before any work.
    crate::common::expect_input_error(
        &["settle", p, "--phase", "wing=0.5"],
        &["--phase wing: must name a leg of the body (front, middle, hind)"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
