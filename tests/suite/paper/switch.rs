//! Backward walking and the switch between directions (Figs. 9–11), on
//! short runs.

use std::path::Path;

use stickleg::cli::MONOLITHIC_RUN;
use stickleg::cvode::Options;
use stickleg::model::{self, Direction, Scenario};
use stickleg::sim::config::{Integration, RunConfig};
use stickleg::sim::metrics::{self, Metric};
use stickleg::sim::switching::{self, record_run, switch_scenario, switch_targets, Recorded};

/// One CVODE instance, so that a run with a command is bit for bit the run
/// without it up to the command (checked below): Adams + fixed point with
/// the run default's tolerances.
fn config(t_end: f64) -> RunConfig {
    let options = Options {
        max_steps: 500_000,
        ..MONOLITHIC_RUN.options()
    };
    RunConfig::new(t_end, Integration::Monolithic(options))
}

fn scenario(name: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    model::load_run_input(&dir.join(name), 14_000.0).unwrap()
}

fn run(s: &Scenario, t_end: f64) -> Recorded {
    let mut s = s.clone();
    s.file.t_end_ms = t_end;
    record_run(&s, &config(t_end)).unwrap()
}

/// The switch command of the scenario files, moved ten steps earlier
/// (10 × 500.15 ms) so that it falls at the same phase of a shorter run:
/// 25 ms into a stance, after its first PR motoneuron AP.
const T_COMMAND: f64 = 7027.1 - 10.0 * 500.15;

#[test]
fn backward_walking_meets_its_targets_and_leaves_the_cpgs_untouched() {
    let fw = run(&scenario("forward.json"), 2500.0);
    let bw = run(&scenario("backward.json"), 2500.0);
    let m = metrics::compute(&bw.record, 0.5);
    for r in metrics::walking_targets(&m, Direction::Backward) {
        assert!(
            r.passes(),
            "{}: {} (needs {})",
            r.name,
            r.shown,
            r.requirement
        );
    }
    // Retractor and protractor trade places; no CPG neuron notices.
    let mf = metrics::compute(&fw.record, 0.5);
    assert_eq!(mf.mean(Metric::RetractorBurstsInStance), 1.0);
    assert_eq!(m.mean(Metric::RetractorBurstsInStance), 0.0);
    let worst = fw
        .cpg_v
        .iter()
        .zip(&bw.cpg_v)
        .flat_map(|(a, b)| (0..4).map(move |i| (a[i] - b[i]).abs()))
        .fold(0.0, f64::max);
    assert!(
        worst < 0.05,
        "C1–C4 differ by up to {worst} mV between forward and backward walking"
    );
    assert!((m.mean(Metric::StepPeriodMs) - mf.mean(Metric::StepPeriodMs)).abs() < 0.5);
}

#[test]
fn a_switch_keeps_the_cpgs_and_takes_effect_within_a_step() {
    for (from, to, file) in [
        (Direction::Forward, Direction::Backward, "forward.json"),
        (Direction::Backward, Direction::Forward, "backward.json"),
    ] {
        let base = scenario(file);
        let unswitched = run(&base, T_COMMAND + 1200.0);
        let s = switch_scenario(&base, from, to, T_COMMAND, T_COMMAND + 1200.0);
        let rec = record_run(&s, &config(T_COMMAND + 1200.0)).unwrap();
        // Up to the command the runs are the same run.
        let n_before = (T_COMMAND / 0.5) as usize - 1;
        for (a, b) in unswitched.cpg_v[..n_before]
            .iter()
            .zip(&rec.cpg_v[..n_before])
        {
            assert_eq!(a, b, "C1–C4 before the command");
        }
        // After it the CPGs go on as before (the PR CPG follows β, which the
        // direction does not change).
        let worst = unswitched
            .cpg_v
            .iter()
            .zip(&rec.cpg_v)
            .flat_map(|(a, b)| (0..4).map(move |i| (a[i] - b[i]).abs()))
            .fold(0.0, f64::max);
        assert!(
            worst < 0.05,
            "{from:?} -> {to:?}: C1–C4 moved by {worst} mV"
        );
        let x = switching::report(&rec.record, 0.5, T_COMMAND, to, &rec.in2_release);
        assert!(
            x.in_stance,
            "the command falls in stance, as in Figs. 10 and 11"
        );
        assert!(
            x.transition_periods <= 1.0,
            "{from:?} -> {to:?}: {} ms",
            x.transition_ms
        );
        assert!((x.period_after_ms / x.period_before_ms - 1.0).abs() <= 0.02);
        let rows = switch_targets(&x, &rec.record);
        for r in rows
            .iter()
            .filter(|r| ["transition_within_one_step", "period_unchanged"].contains(&r.id.as_str()))
        {
            assert!(r.passes(), "{}: {}", r.name, r.shown);
        }
    }
}

/// Figs. 10 and 11: the transients the paper predicts, with the command
/// early in a stance.
#[test]
fn switch_transients_follow_figs_10_and_11() {
    for (from, to, file) in [
        (Direction::Forward, Direction::Backward, "forward.json"),
        (Direction::Backward, Direction::Forward, "backward.json"),
    ] {
        let s = switch_scenario(&scenario(file), from, to, T_COMMAND, T_COMMAND + 1200.0);
        let rec = record_run(&s, &config(T_COMMAND + 1200.0)).unwrap();
        let x = switching::report(&rec.record, 0.5, T_COMMAND, to, &rec.in2_release);
        for r in switch_targets(&x, &rec.record) {
            assert!(
                r.passes(),
                "{from:?} -> {to:?}: {}: {} (needs {})",
                r.name,
                r.shown,
                r.requirement
            );
        }
    }
}

#[test]
fn every_phase_switches_within_one_step() {
    let base = scenario("forward.json");
    for (from, to) in [
        (Direction::Forward, Direction::Backward),
        (Direction::Backward, Direction::Forward),
    ] {
        let rows = switching::phase_study(
            &base,
            from,
            to,
            switching::PhasePlan {
                phases: 4,
                settle_ms: 1600.0,
                after_ms: 1100.0,
            },
            &config(0.0),
            |_| {},
        )
        .unwrap();
        assert_eq!(rows.len(), 4);
        for r in &rows {
            let x = &r.report;
            assert!(
                (x.phase - r.phase_requested).abs() < 0.02,
                "phase {} for {}",
                x.phase,
                r.phase_requested
            );
            assert!(
                x.transition_periods <= 1.0,
                "{from:?} -> {to:?} at phase {:.3}: {} ms",
                x.phase,
                x.transition_ms
            );
        }
    }
}
