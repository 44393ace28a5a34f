//! The open-loop targets of issue 3 on the reference model, the
//! reproducibility of the calibration, and targets that must fail when the
//! model is broken on purpose.

use crate::common::pages::quotes;
use stickleg::model::{self, ModelFile};
use stickleg::sim::calibrate::{self, Evaluation, KNOBS, PR_NAP};
use stickleg::sim::switch_bench::{self, IN_KNOBS};
use stickleg::system::network;

fn evaluate(file: &ModelFile) -> Evaluation {
    let net = network::lower(file, "test").unwrap();
    calibrate::evaluate(&net, -20.0, &calibrate::solver_options()).unwrap()
}

fn row<'a>(e: &'a Evaluation, id: &str) -> &'a stickleg::sim::target::Target {
    stickleg::sim::target::find(&e.rows, id).unwrap_or_else(|| panic!("no target {id}"))
}

/// The one open-loop target the reference model misses, since IN2 has a
/// plateau (step 3): MN_ret's first interspike interval is no longer at
/// most half its last. IN2's release falls over ~20 ms after its CPG burst
/// instead of at once, so the retractor burst starts at a lower rate.
const KNOWN_SHORTFALL: &str = "mn_ret.adaptation";

#[test]
fn reference_model_meets_every_open_loop_target_but_one() {
    let e = evaluate(&model::builtin().file);
    for r in e.rows.iter().filter(|r| r.id != KNOWN_SHORTFALL) {
        assert!(
            r.passes(),
            "{}: {} (needs {})",
            r.name,
            r.shown,
            r.requirement
        );
    }
    // The shortfall, in numbers: 0.552 against <= 0.5. It still adapts (the
    // last interval is 1.8 times the first); a change past 0.6 shows here.
    let short = row(&e, KNOWN_SHORTFALL);
    assert_eq!(
        short.verdict,
        stickleg::sim::target::Verdict::Reported,
        "MN_ret adaptation: {}; if it passes again, drop KNOWN_SHORTFALL and say so in the README",
        short.shown
    );
    let ratio = short.value.expect("the ratio is the target's value");
    assert!(ratio < 0.6, "MN_ret first/last ISI {ratio}");
    // The numbers behind the verdicts, with the tolerances.
    let ld = e.ld.expect("the LD CPG oscillates");
    assert!(
        (ld.period_mean - 500.0).abs() <= 25.0,
        "period {}",
        ld.period_mean
    );
    assert!(
        (ld.share_a - 0.375).abs() <= 0.05,
        "C3 share {}",
        ld.share_a
    );
    // Motoneuron rows and one row per interneuron are all there.
    assert_eq!(
        e.rows.iter().filter(|r| r.id.starts_with("mn_")).count(),
        12
    );
    assert_eq!(
        e.rows
            .iter()
            .filter(|r| r.id.ends_with(".alone_does_not_oscillate"))
            .count(),
        8
    );
}

#[test]
fn calibration_from_its_fixed_start_reproduces_the_committed_values() {
    let builtin = model::builtin();
    let c =
        calibrate::calibrate(&builtin.file, "test", &calibrate::solver_options(), |_| {}).unwrap();
    for knob in KNOBS.iter().chain([&PR_NAP]) {
        assert_eq!(
            knob.get(&c.file),
            knob.get(&builtin.file),
            "{} differs from models/leg.json: rerun `stickleg calibrate --write models/leg.json`",
            knob.label
        );
    }
    let last = c.iterations.last().unwrap();
    assert!((last.period - 500.0).abs() < calibrate::PERIOD_CONVERGED_MS);
    assert!((last.share - 0.375).abs() < calibrate::SHARE_CONVERGED);
    // The PR pair sits just below its threshold: rest and rhythm bracket it tightly.
    let (lo, hi) = c.pr_bracket;
    assert!(lo < hi && hi - lo < 0.01, "{lo} {hi}");
}

/// Step 3 from its fixed start lands on the committed IN1/IN2 values, and
/// the reference model passes every requirement of the IN bench. The long
/// tier (45 s, a compass search): `cargo test --release -- --ignored`,
/// which CI runs after the default tier.
#[test]
#[ignore = "long tier: cargo test --release -- --ignored"]
fn step3_reproduces_the_committed_interneurons_and_passes_the_bench() {
    let builtin = model::builtin();
    let schedule = switch_bench::schedule_for(&builtin.file, "test").unwrap();
    let options = calibrate::solver_options();
    let bench = switch_bench::evaluate(&builtin.file, "test", &schedule, &options).unwrap();
    for r in &bench.rows {
        assert!(
            r.passes(),
            "{}: {} (needs {})",
            r.name,
            r.shown,
            r.requirement
        );
    }
    assert!(bench.margin > 0.0);
    let step3 =
        switch_bench::calibrate(&builtin.file, "test", &schedule, &options, |_| {}).unwrap();
    for knob in &IN_KNOBS {
        assert_eq!(
            knob.get(&step3.file),
            knob.get(&builtin.file),
            "{} differs from models/leg.json: rerun `stickleg calibrate --write models/leg.json`",
            knob.label
        );
    }
    quotes(
        "docs/calibration.md",
        &format!(
            "after {} evaluations, smallest margin {:.3}",
            step3.evaluations, step3.bench.margin
        ),
    );
    // Passive interneurons (the starting point before step 3) fail the bench:
    // the cut interneuron falls silent at once.
    let mut passive = builtin.file.clone();
    for n in passive
        .neurons
        .iter_mut()
        .filter(|n| n.name == "IN1" || n.name == "IN2")
    {
        n.parameters.clear();
    }
    let bench = switch_bench::evaluate(&passive, "test", &schedule, &options).unwrap();
    let held: Vec<_> = bench
        .rows
        .iter()
        .filter(|r| r.id.ends_with(".held_release"))
        .collect();
    assert_eq!(held.len(), 4);
    assert!(held.iter().all(|r| !r.passes()), "{held:?}");
}

#[test]
fn broken_models_fail_the_targets_they_break() {
    let base = model::builtin().file;

    // Without the β input IN4 never excites C1: the PR CPG cannot follow.
    let mut f = base.clone();
    f.drives
        .iter_mut()
        .find(|d| d.name == "g_beta")
        .unwrap()
        .g
        .value = 0.0;
    let e = evaluate(&f);
    assert!(
        !row(&e, "pr_cpg.follows_input").passes(),
        "{:?}",
        row(&e, "pr_cpg.follows_input")
    );

    // Without the adaptation current the motoneurons do not adapt.
    let mut f = base.clone();
    f.neuron_types
        .of_mut("motoneuron")
        .get_mut("g_M")
        .unwrap()
        .value = 0.0;
    let e = evaluate(&f);
    assert!(
        !row(&e, "mn_ret.adaptation").passes(),
        "{:?}",
        row(&e, "mn_ret.adaptation")
    );

    // A PR pair as excitable as the LD one oscillates by itself.
    let mut f = base;
    for n in f
        .neurons
        .iter_mut()
        .filter(|n| n.name == "C1" || n.name == "C2")
    {
        n.parameters.get_mut("g_NaP").unwrap().value = 5.0;
    }
    let net = network::lower(&f, "test").unwrap();
    let (switches, _, _) = calibrate::pr_without_input(&net, &calibrate::solver_options()).unwrap();
    assert!(switches > 0);
}

#[test]
fn bursts_split_at_long_gaps() {
    let b = stickleg::sim::analysis::bursts(&[0.0, 3.0, 7.0, 100.0, 104.0, 300.0]);
    assert_eq!(
        b,
        vec![vec![0.0, 3.0, 7.0], vec![100.0, 104.0], vec![300.0]]
    );
    assert!(stickleg::sim::analysis::bursts(&[]).is_empty());
}
