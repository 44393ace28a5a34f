//! Coordination (docs/coordination.md): the three-leg body's rule-1
//! pathways settle three different starts into one wave, which the legs
//! without the pathways do not; the walking drive moves that wave from
//! tetrapod-like toward tripod-like; the six-leg body meets the accuracy
//! bar in both integrators.

use std::path::{Path, PathBuf};

use serde_json::Value;
use stickleg::cli::RUN_DEFAULTS;
use stickleg::model::{self, Scenario};
use stickleg::sim::analysis::metrics::legs::{phase_in, trigger_changes, LegPhase, LegTrigger};
use stickleg::sim::closed_loop;
use stickleg::sim::config::{Integration, RunConfig};
use stickleg::sim::outcome::Outcome;
use stickleg::sim::setups::REFERENCE_DEFAULTS;

use crate::common::{read_json, scratch_dir};

fn extensions() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/extensions")
}

/// The three starts: legs settled at phases (front, middle, hind) of
/// (0, 1/3, 2/3), (0, 0, 0) and (0, 2/3, 1/3).
const STARTS: [&str; 3] = [
    "three_legs_forward.json",
    "three_legs_in_phase.json",
    "three_legs_reversed.json",
];

/// How long each start runs \[ms\]: some 16 steps, the last 10 measured.
const T_END_MS: f64 = 8000.0;

fn run_defaults(s: &Scenario, t_end: f64) -> Outcome {
    let config = RunConfig {
        keep_events: true,
        ..RunConfig::new(t_end, RUN_DEFAULTS.integration())
    };
    closed_loop::run(s, &config, |_| Ok(())).unwrap()
}

/// The neighbours' phases over the last 10 touch-downs: the middle leg's in
/// the hind leg's cycle, the front leg's in the middle leg's.
fn neighbour_phases(s: &Scenario, o: &Outcome) -> [LegPhase; 2] {
    let changes = trigger_changes(&s.model, o).expect("a body");
    let leg = |name: &str| {
        let (leg, c) = changes.iter().find(|(l, _)| l == name).unwrap();
        LegTrigger { leg, changes: c }
    };
    let (front, middle, hind) = (leg("front"), leg("middle"), leg("hind"));
    [
        phase_in(&middle, &hind, 0.0, Some(10)),
        phase_in(&front, &middle, 0.0, Some(10)),
    ]
}

/// The circular distance of two phases in cycles.
fn apart(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// `name`'s scenario, its body's pathways' conductances scaled by `scale`
/// and its legs' `overrides` set, written beside a copy of the body in
/// `dir` (the legs' models named by their absolute paths).
fn variant(dir: &Path, name: &str, scale: f64, overrides: &[(&str, f64)]) -> Scenario {
    let mut body = read_json(&extensions().join("three_legs.json"));
    for leg in body["legs"].as_array_mut().unwrap() {
        let model = extensions().join(leg["model"].as_str().unwrap());
        leg["model"] = Value::from(model.to_str().unwrap());
        for (path, x) in overrides {
            leg["overrides"][*path] = Value::from(*x);
        }
    }
    for p in body["pathways"].as_array_mut().unwrap() {
        let g = p["g"]["value"].as_f64().unwrap();
        p["g"]["value"] = Value::from(g * scale);
    }
    let tag = format!(
        "{}-{scale}-{}",
        name.trim_end_matches(".json"),
        overrides.len()
    );
    std::fs::write(dir.join(format!("body-{tag}.json")), body.to_string()).unwrap();
    let mut scenario = read_json(&extensions().join(name));
    scenario["model"] = Value::from(format!("body-{tag}.json"));
    let path = dir.join(format!("scenario-{tag}.json"));
    std::fs::write(&path, scenario.to_string()).unwrap();
    model::load_run_input(&path, T_END_MS).unwrap()
}

/// From each start the neighbours lock (R ≥ 0.9 over the last 10 steps)
/// at the same phases (within 0.05 cycle across the starts); without the
/// pathways each start keeps its own offsets, 1/3 of a cycle apart. The
/// table of docs/coordination.md is written from these runs.
#[test]
#[ignore = "long tier: cargo test --release -- --ignored"]
fn three_legs_find_one_wave_from_three_starts_and_not_without_pathways() {
    let dir = scratch_dir("coordination");
    let (mut coupled, mut uncoupled) = (Vec::new(), Vec::new());
    let mut table = String::from(
        "| start (front, middle, hind) | pathways | middle in hind's cycle | front in middle's cycle |\n|---|---|---|---|\n",
    );
    let cell = |p: &LegPhase| format!("{:.3} (R {:.3})", p.mean_phase, p.vector_strength);
    for (name, start) in STARTS.iter().zip(["0, 1/3, 2/3", "0, 0, 0", "0, 2/3, 1/3"]) {
        for (scale, kept) in [(1.0, &mut coupled), (0.0, &mut uncoupled)] {
            let s = variant(&dir, name, scale, &[]);
            let phases = neighbour_phases(&s, &run_defaults(&s, T_END_MS));
            for p in phases.iter().filter(|_| scale > 0.0) {
                assert_eq!(p.touchdowns, 10, "{name}: {p:?}");
                assert!(p.vector_strength >= 0.9, "{name}: {p:?}");
            }
            let on = if scale > 0.0 { "on" } else { "zero" };
            table.push_str(&format!(
                "| {start} | {on} | {} | {} |\n",
                cell(&phases[0]),
                cell(&phases[1])
            ));
            kept.push(phases.map(|p| p.mean_phase));
        }
    }
    for pair in 0..2 {
        for k in 1..STARTS.len() {
            let d = apart(coupled[0][pair], coupled[k][pair]);
            assert!(d <= 0.05, "coupled {coupled:?}: start {k} {d} apart");
        }
    }
    // Without the pathways: the offsets the legs started at (1/3, 0 and
    // 2/3 of a cycle for both neighbours), each within 0.05.
    for (k, want) in [1.0 / 3.0, 0.0, 2.0 / 3.0].iter().enumerate() {
        for pair in 0..2 {
            let d = apart(uncoupled[k][pair], *want);
            assert!(
                d <= 0.05,
                "uncoupled {uncoupled:?}: start {k} {d} from {want}"
            );
        }
    }
    crate::common::pages::region("docs/coordination.md", "starts", &table);
}

/// What a neighbour phase is called (docs/coordination.md): tetrapod-like
/// within 1/12 cycle of 1/3, tripod-like within 1/12 of 1/2.
fn called(phase: f64) -> &'static str {
    match phase {
        p if apart(p, 1.0 / 3.0) <= 1.0 / 12.0 => "tetrapod-like",
        p if apart(p, 0.5) <= 1.0 / 12.0 => "tripod-like",
        _ => "neither",
    }
}

/// `examples/coordination_sweep.json`: the walking drive gapp4 (onto each
/// leg's depressor CPG neuron C4) from 0.4 to 0.8 nS, 20 s each. Every run
/// steps and locks (R ≥ 0.9); the neighbour phase falls as the drive
/// lengthens the stance, from tripod-like at the leg's own 0.55 nS to
/// tetrapod-like at 0.8 nS. The table of docs/coordination.md is written
/// from it.
#[test]
#[ignore = "long tier: cargo test --release -- --ignored"]
fn the_walking_drive_moves_the_wave_from_tripod_to_tetrapod() {
    let dir = scratch_dir("coordination-sweep");
    let spec = extensions().join("../../examples/coordination_sweep.json");
    let out = dir.join("sweep");
    let (s, o) = (spec.to_str().unwrap(), out.to_str().unwrap());
    crate::common::succeed(&["batch", s, "--out", o, "--jobs", "2", "--quiet"]);
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let (header, rows) = crate::common::pages::csv_table(&text);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let num = |r: &Vec<&str>, name: &str| -> f64 { r[col(name)].parse().unwrap() };
    let mut table = String::from(
        "| gapp4 [nS] | period [ms] | duty factor | middle in hind's cycle | front in middle's cycle | called |\n|---|---|---|---|---|---|\n",
    );
    let mut last = f64::INFINITY;
    for r in &rows {
        assert_eq!(r[col("status")], "ok");
        let g4 = num(r, "legs.middle.drives.gapp4.g");
        let (m, f) = (
            num(r, "middle.phase_in_hind"),
            num(r, "front.phase_in_middle"),
        );
        for k in ["middle.R_in_hind", "front.R_in_middle"] {
            assert!(num(r, k) >= 0.9, "gapp4 {g4}: {k} {}", num(r, k));
        }
        assert!(apart(m, f) <= 0.05, "gapp4 {g4}: {m} and {f}");
        assert!(m < last, "gapp4 {g4}: the phase {m} does not fall");
        last = m;
        let want = match g4 {
            x if (x - 0.55).abs() < 1e-9 => Some("tripod-like"),
            x if (x - 0.8).abs() < 1e-9 => Some("tetrapod-like"),
            _ => None,
        };
        assert!(want.is_none_or(|w| w == called(m)), "gapp4 {g4}: {m}");
        table.push_str(&format!(
            "| {g4} | {:.0} | {:.3} | {m:.3} | {f:.3} | {} |\n",
            num(r, "middle.period_ms"),
            num(r, "middle.duty_factor"),
            called(m)
        ));
    }
    crate::common::pages::region("docs/coordination.md", "sweep", &table);
}

/// Six legs (L1–L3, R1–R3; rule 1 on each side and between the legs of
/// each segment), 2000 ms: the run defaults against the monolithic BDF
/// reference (rtol 1e-10) give every onset within 10 µs, every angle
/// within 0.05° and the same sensor switches, each within 10 µs.
#[test]
#[ignore = "long tier: cargo test --release -- --ignored"]
fn six_legs_meet_the_bar_in_both_integrators() {
    let t_end = 2000.0;
    let s = model::load_run_input(&extensions().join("six_legs_forward.json"), t_end).unwrap();
    assert_eq!(s.model.body.as_ref().unwrap().legs.len(), 6);
    let reference = Integration::Monolithic(stickleg::cvode::Options {
        nonlinear: stickleg::cvode::Nonlinear::NEWTON_KLU,
        ..REFERENCE_DEFAULTS.options()
    });
    let alpha = stickleg::system::leg::Leg::new(&s.model)
        .unwrap()
        .alpha_index();
    let record = |integration: Integration| {
        let mut angles = Vec::new();
        let config = RunConfig {
            keep_events: true,
            ..RunConfig::new(t_end, integration)
        };
        let o = closed_loop::run(&s, &config, |x| {
            angles.push(x.y[alpha..].iter().step_by(2).copied().collect::<Vec<_>>());
            Ok(())
        })
        .unwrap();
        (o, angles)
    };
    let (om, am) = record(reference);
    let (op, ap) = record(RUN_DEFAULTS.integration());
    assert!(om.spikes.len() > 2000, "{} onsets", om.spikes.len());
    // Per motoneuron: onsets of two cells less than a µs apart may come
    // in either order.
    let of = |o: &Outcome, k: usize| -> Vec<f64> {
        o.spikes.iter().filter(|s| s.0 == k).map(|s| s.1).collect()
    };
    let cells = s.model.closed_loop().unwrap().motoneurons.len();
    assert_eq!(
        1 + om.spikes.iter().map(|s| s.0).max().unwrap(),
        cells,
        "every motoneuron fired"
    );
    for k in 0..cells {
        let (want, got) = (of(&om, k), of(&op, k));
        assert_eq!(want.len(), got.len(), "motoneuron {k}");
        for (a, b) in want.iter().zip(&got) {
            assert!((a - b).abs() < 0.01, "motoneuron {k}: {a} vs {b}");
        }
    }
    assert_eq!(om.sensor_changes.len(), op.sensor_changes.len());
    for (a, b) in om.sensor_changes.iter().zip(&op.sensor_changes) {
        assert!(
            (a.1, a.2) == (b.1, b.2) && (a.0 - b.0).abs() < 0.01,
            "{a:?} vs {b:?}"
        );
    }
    let worst = (am.iter().zip(&ap))
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs().to_degrees()))
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "angles {worst} deg apart");
    // Every leg stepped: 6 triggers, each on and off at least twice.
    let sensors = &s.model.closed_loop().unwrap().sensors;
    for (i, sensor) in sensors
        .iter()
        .enumerate()
        .filter(|(_, x)| x.name.ends_with(".trigger"))
    {
        assert!(op.changes_of(i).len() >= 4, "{}", sensor.name);
    }
}
