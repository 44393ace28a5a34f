//! The partitioned solver (one CVODE instance per cell group, Decision D12):
//! its pieces against the one-instance system they are cut from, its refusal
//! of models it cannot integrate exactly, and its work per instance. Its
//! accuracy against the golden files is in tests/suite/paper/golden.rs (it is the run
//! default).

use std::path::Path;

use stickleg::cli::RUN_DEFAULTS;
use stickleg::model::roles::MOTONEURONS;
use stickleg::model::{self, Scenario};
use stickleg::sim::closed_loop;
use stickleg::sim::config::{Integration, OnsetDetection, PartitionOptions, RunConfig};
use stickleg::sim::outcome::RunError;
use stickleg::system::leg::Leg;

fn scenario(name: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    model::load_run_input(&dir.join(name), 14_000.0).unwrap()
}

fn config(t_end: f64, onsets: OnsetDetection, partitioned: bool) -> RunConfig {
    let integration = if partitioned {
        RUN_DEFAULTS.integration()
    } else {
        Integration::Monolithic(RUN_DEFAULTS.options())
    };
    RunConfig {
        t_end,
        dt: 0.5,
        onsets,
        integration,
        keep_events: true,
        profile: false,
    }
}

/// A 64-bit LCG (Knuth's constants): the same states on every machine.
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn a_split_off_motoneuron_computes_what_the_whole_network_computes() {
    let leg = Leg::new(&model::builtin()).unwrap();
    let net = &leg.network;
    let mns: Vec<usize> = MOTONEURONS.iter().map(|n| net.neuron(n).unwrap()).collect();
    let split = net.split(&mns).unwrap();
    assert_eq!(split.leader.names.len(), 14);
    assert_eq!(split.leader.n_states, 28);
    let mut seed = 7;
    for _ in 0..200 {
        // Random voltages in [-90, 10] mV and gates in [0, 1], random inputs.
        let y: Vec<f64> = net
            .state_names()
            .iter()
            .map(|(_, u)| {
                if *u == "mV" {
                    -90.0 + 100.0 * lcg(&mut seed)
                } else {
                    lcg(&mut seed)
                }
            })
            .collect();
        let levels: Vec<f64> = (0..net.inputs.len())
            .map(|_| (lcg(&mut seed) < 0.5) as u8 as f64)
            .collect();
        let mut whole = vec![0.0; net.n_states];
        net.rhs(&y, &levels, &mut whole);
        // The leader's state vector, as the partitioned solver lays it out.
        let mut lead = vec![0.0; split.leader.n_states];
        for i in 0..net.names.len() {
            if split.leader_offset[i] != usize::MAX {
                let n = net.kinds[i].states().len();
                lead[split.leader_offset[i]..split.leader_offset[i] + n]
                    .copy_from_slice(&y[net.offsets[i]..net.offsets[i] + n]);
            }
        }
        let mut part = vec![0.0; split.leader.n_states];
        split.leader.rhs(&lead, &levels, &mut part);
        for i in 0..net.names.len() {
            if split.leader_offset[i] != usize::MAX {
                let n = net.kinds[i].states().len();
                assert_eq!(
                    &part[split.leader_offset[i]..split.leader_offset[i] + n],
                    &whole[net.offsets[i]..net.offsets[i] + n],
                    "{}",
                    net.names[i]
                );
            }
        }
        for (cell, &i) in split.cells.iter().zip(&mns) {
            let o = net.offsets[i];
            let mut dy = vec![0.0; 4];
            cell.rhs(&y[o..o + 4], |k| lead[k], &levels, &mut dy);
            // The same operations in the same order: equal to the last bit.
            assert_eq!(dy, whole[o..o + 4], "{}", cell.name);
        }
    }
}

#[test]
fn a_motoneuron_that_gates_a_synapse_cannot_be_split_off() {
    let mut s = scenario("forward.json");
    let mut file = s.model.file.clone();
    let gated = file
        .connections
        .iter_mut()
        .find(|c| c.gated_by.is_some())
        .expect("the model has gated synapses");
    gated.gated_by.as_mut().unwrap().neuron = "MN_pro".into();
    let text = serde_json::to_string(&file).unwrap();
    s.model = model::parse(&text, "edited").unwrap();
    s.file.t_end_ms = 10.0;
    match closed_loop::run(&s, &config(10.0, OnsetDetection::Roots, true), |_| Ok(())) {
        Err(RunError::Partition(msg)) => assert!(msg.contains("MN_pro"), "{msg}"),
        other => panic!(
            "expected a partition error, got {:?}",
            other.map(|o| o.stats)
        ),
    }
    // The one-instance solve takes the same model.
    assert!(closed_loop::run(&s, &config(10.0, OnsetDetection::Roots, false), |_| Ok(())).is_ok());
}

#[test]
fn seven_instances_report_their_own_work() {
    let mut s = scenario("forward.json");
    s.file.t_end_ms = 600.0;
    // Every instance on CVODE Adams (the default's followers are on ERKStep,
    // whose one-step method takes fewer steps than the network).
    let run = RunConfig {
        integration: Integration::Partitioned(PartitionOptions::from_base(&RUN_DEFAULTS.options())),
        ..config(600.0, OnsetDetection::Roots, true)
    };
    let o = closed_loop::run(&s, &run, |_| Ok(())).unwrap();
    let names: Vec<&str> = o.instances.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(
        names,
        ["network", "MN_pro", "MN_ret", "MN_lev", "MN_dep", "joint_pr", "joint_ld"]
    );
    assert_eq!(
        o.stats.steps,
        o.instances.iter().map(|i| i.stats.steps).sum::<i64>()
    );
    // The network steps at its own pace, far slower than any firing motoneuron.
    let steps = |n: &str| {
        o.instances
            .iter()
            .find(|i| i.name == n)
            .unwrap()
            .stats
            .steps
    };
    for mn in MOTONEURONS {
        assert!(
            steps("network") * 2 < steps(mn),
            "network {} vs {mn} {}",
            steps("network"),
            steps(mn)
        );
    }
}

#[test]
fn onsets_at_output_steps_work_partitioned_too() {
    let mut s = scenario("forward.json");
    s.file.t_end_ms = 1000.0;
    let run = |partitioned| {
        closed_loop::run(
            &s,
            &config(1000.0, OnsetDetection::OutputSteps, partitioned),
            |_| Ok(()),
        )
        .unwrap()
    };
    let (part, mono) = (run(true), run(false));
    for (i, name) in MOTONEURONS.iter().enumerate() {
        let p: Vec<f64> = part
            .spikes
            .iter()
            .filter(|s| s.0 == i)
            .map(|s| s.1)
            .collect();
        let m: Vec<f64> = mono
            .spikes
            .iter()
            .filter(|s| s.0 == i)
            .map(|s| s.1)
            .collect();
        assert_eq!(p.len(), m.len(), "{name}");
        // Dated to the 0.5 ms output steps, as the paper's scheme does.
        assert!(
            p.iter().all(|t| ((t / 0.5).round() * 0.5 - t).abs() < 1e-9),
            "{name}: {p:?}"
        );
        let same = p
            .iter()
            .zip(&m)
            .filter(|(a, b)| (*a - *b).abs() < 1e-9)
            .count();
        assert!(
            same * 100 >= 98 * p.len(),
            "{name}: {same} of {} onsets on the same output step",
            p.len()
        );
    }
}

/// The run default, its followers on ARKODE's explicit Runge–Kutta stepper
/// (each motoneuron at 30 times the common tolerances, each joint at them;
/// the network on CVODE), against the 1e-10 monolithic BDF reference: the same
/// onsets per motoneuron within the accuracy bar (10 µs), α and β within
/// 0.05°, the same trigger switches.
fn erk_followers_meet_the_accuracy_bar(name: &str, t_end: f64) {
    use stickleg::sim::config::Follower;
    use stickleg::sim::setups::REFERENCE_DEFAULTS;
    let record = |integration: Integration, s: &Scenario| {
        let mut alpha_beta = Vec::new();
        let leg = Leg::new(&s.model).unwrap();
        let a = leg.alpha_index();
        let run = RunConfig {
            integration,
            ..config(s.file.t_end_ms, OnsetDetection::Roots, true)
        };
        let o = closed_loop::run(s, &run, |x| {
            alpha_beta.push((x.t, x.y[a], x.y[a + 2]));
            Ok(())
        })
        .unwrap();
        (o, alpha_beta)
    };
    {
        let mut s = scenario(name);
        s.file.t_end_ms = t_end;
        s.file.commands.retain(|c| c.t_ms < t_end);
        let reference = record(Integration::Monolithic(REFERENCE_DEFAULTS.options()), &s);
        let Integration::Partitioned(p) = RUN_DEFAULTS.integration() else {
            panic!("the run default is partitioned")
        };
        for follower in [&p.motoneurons, &p.joints] {
            assert!(
                matches!(follower, Follower::Erk(e) if e.order == 5),
                "{follower:?}"
            );
        }
        let (o, ab) = record(Integration::Partitioned(p), &s);
        assert!(o
            .instances
            .iter()
            .any(|i| i.name == "MN_pro" && i.stats.nonlin_iters == 0));
        for (k, mn) in MOTONEURONS.iter().enumerate() {
            let of = |o: &stickleg::sim::outcome::Outcome| -> Vec<f64> {
                o.spikes.iter().filter(|s| s.0 == k).map(|s| s.1).collect()
            };
            let (want, got) = (of(&reference.0), of(&o));
            assert_eq!(want.len(), got.len(), "{name}: {} onsets", mn);
            let worst = want
                .iter()
                .zip(&got)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst < 0.01, "{name}: {} onsets off by {worst} ms", mn);
        }
        assert_eq!(
            reference.0.trigger_changes().len(),
            o.trigger_changes().len(),
            "{name}"
        );
        assert_eq!(reference.1.len(), ab.len());
        let deg = |x: f64| x.to_degrees();
        let worst = reference.1.iter().zip(&ab).fold(0.0f64, |m, (r, x)| {
            assert_eq!(r.0, x.0, "the same output times");
            m.max((deg(r.1) - deg(x.1)).abs())
                .max((deg(r.2) - deg(x.2)).abs())
        });
        assert!(worst < 0.05, "{name}: α or β off by {worst}°");
    }
}

#[test]
fn explicit_runge_kutta_followers_meet_the_accuracy_bar_walking_forward() {
    erk_followers_meet_the_accuracy_bar("forward.json", 2000.0);
}

#[test]
#[ignore = "long tier: cargo test --release -- --ignored"]
fn explicit_runge_kutta_followers_meet_the_accuracy_bar_through_the_switch() {
    erk_followers_meet_the_accuracy_bar("switch_fb.json", 7600.0);
}

/// An explicit motoneuron step whose stage turns non-finite is taken again
/// from the last point its follower returned. The three-joint leg at
/// rtol = atol = 1e-6 meets such steps (MN_flx, first near 790 ms): before
/// the restart the run failed there; with it the run goes on, says so in
/// run.json, and every motoneuron's onsets stay within 0.05 ms of the
/// 1e-10 monolithic reference (the others' at this tolerance: 0.03 ms).
#[test]
fn a_non_finite_explicit_stage_is_stepped_again_from_the_last_point() {
    use crate::common::{read_json, scratch_dir, stickleg, succeed};
    let dir = scratch_dir("erk-restart");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/extensions/fti_forward.json");
    let (s, loose, reference) = (
        scenario.to_str().unwrap(),
        dir.join("loose"),
        dir.join("reference"),
    );
    let common = ["run", s, "--t-end-ms", "1500", "--out"];
    let tol = ["--rtol", "1e-6", "--atol", "1e-6"];
    succeed(&[&common[..], &[loose.to_str().unwrap()], &tol[..]].concat());
    let exact = [
        "--solver",
        "monolithic",
        "--method",
        "bdf",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-10",
    ];
    succeed(&[&common[..], &[reference.to_str().unwrap()], &exact[..]].concat());
    let record = read_json(&loose.join("run.json"));
    let warned = record["solver_warnings_first"].to_string();
    assert!(
        warned.contains("taken again") && warned.contains("MN_flx"),
        "{warned}"
    );
    let spikes = |d: &Path| d.join("spikes.csv").to_str().unwrap().to_string();
    let out = stickleg(&[
        "compare",
        &spikes(&reference),
        &spikes(&loose),
        "--onset-tol-ms",
        "0.05",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}
