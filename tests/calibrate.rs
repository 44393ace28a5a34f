//! The open-loop targets of issue 3 on the reference model, the
//! reproducibility of the calibration, and targets that must fail when the
//! model is broken on purpose.

use stickleg::model::{self, ModelFile};
use stickleg::sim::calibrate::{self, Evaluation, KNOBS, PR_NAP};
use stickleg::system::network;

fn evaluate(file: &ModelFile) -> Evaluation {
    let net = network::lower(file, "test").unwrap();
    calibrate::evaluate(&net, -20.0, &calibrate::solver_options()).unwrap()
}

fn row<'a>(e: &'a Evaluation, starts_with: &str) -> &'a calibrate::Row {
    e.rows.iter().find(|r| r.target.starts_with(starts_with)).unwrap_or_else(|| panic!("no row {starts_with}"))
}

#[test]
fn reference_model_meets_every_open_loop_target() {
    let e = evaluate(&model::builtin().file);
    for r in &e.rows {
        assert!(r.pass, "{}: {} (needs {})", r.target, r.value, r.requirement);
    }
    // The numbers behind the verdicts, with the tolerances.
    let ld = e.ld.expect("the LD CPG oscillates");
    assert!((ld.period_mean - 500.0).abs() <= 25.0, "period {}", ld.period_mean);
    assert!((ld.share_a - 0.375).abs() <= 0.05, "C3 share {}", ld.share_a);
    // Motoneuron rows and one row per interneuron are all there.
    assert_eq!(e.rows.iter().filter(|r| r.target.starts_with("MN_")).count(), 12);
    assert_eq!(e.rows.iter().filter(|r| r.target.contains(" alone:")).count(), 8);
}

#[test]
fn calibration_from_its_fixed_start_reproduces_the_committed_values() {
    let builtin = model::builtin();
    let c = calibrate::calibrate(&builtin.file, "test", &calibrate::solver_options(), |_| {}).unwrap();
    for knob in KNOBS.iter().chain([&PR_NAP]) {
        assert_eq!(knob.get(&c.file), knob.get(&builtin.file), "{} differs from models/leg.json: rerun `stickleg calibrate --write models/leg.json`", knob.label);
    }
    let last = c.iterations.last().unwrap();
    assert!((last.period - 500.0).abs() < calibrate::PERIOD_CONVERGED_MS);
    assert!((last.share - 0.375).abs() < calibrate::SHARE_CONVERGED);
    // The PR pair sits just below its threshold: rest and rhythm bracket it tightly.
    let (lo, hi) = c.pr_bracket;
    assert!(lo < hi && hi - lo < 0.01, "{lo} {hi}");
}

#[test]
fn broken_models_fail_the_targets_they_break() {
    let base = model::builtin().file;

    // Without the β input IN4 never excites C1: the PR CPG cannot follow.
    let mut f = base.clone();
    f.drives.iter_mut().find(|d| d.name == "g_beta").unwrap().g.value = 0.0;
    let e = evaluate(&f);
    assert!(!row(&e, "PR CPG follows").pass, "{:?}", row(&e, "PR CPG follows"));

    // Without the adaptation current the motoneurons do not adapt.
    let mut f = base.clone();
    f.neuron_types.motoneuron.get_mut("g_M").unwrap().value = 0.0;
    let e = evaluate(&f);
    assert!(!row(&e, "MN_ret: worst first/last").pass, "{:?}", row(&e, "MN_ret: worst first/last"));

    // A PR pair as excitable as the LD one oscillates by itself.
    let mut f = base;
    for n in f.neurons.iter_mut().filter(|n| n.name == "C1" || n.name == "C2") {
        n.parameters.get_mut("g_NaP").unwrap().value = 5.0;
    }
    let net = network::lower(&f, "test").unwrap();
    let (switches, _, _) = calibrate::pr_without_input(&net, &calibrate::solver_options()).unwrap();
    assert!(switches > 0);
}

#[test]
fn bursts_split_at_long_gaps() {
    let b = calibrate::bursts(&[0.0, 3.0, 7.0, 100.0, 104.0, 300.0]);
    assert_eq!(b, vec![vec![0.0, 3.0, 7.0], vec![100.0, 104.0], vec![300.0]]);
    assert!(calibrate::bursts(&[]).is_empty());
}
