//! The closed loop: the closed form of k(t) against Eq. 2 integrated
//! numerically, the Appendix's switching rule, and a 2 s forward run checked
//! against the paper's targets (golden files: tests/suite/paper/golden.rs).

use std::path::Path;

use stickleg::cvode::{AbsTol, Options};
use stickleg::model::{self, CouplingRule, Scenario, StationaryPair};
use stickleg::sim::closed_loop;
use stickleg::sim::config::{Integration, RunConfig};
use stickleg::sim::metrics::{self, Record};
use stickleg::system::coupling::{PairCoupling, Side};
use stickleg::system::leg::Leg;

const B: f64 = 0.01;
const AP: f64 = 1.0;

fn ld_targets() -> [StationaryPair; 2] {
    [
        StationaryPair {
            k_first: 1808.1,
            k_second: 160.0,
            t_sw: 187.5,
        },
        StationaryPair {
            k_first: 879.21,
            k_second: 800.0,
            t_sw: 312.5,
        },
    ]
}

/// Eq. 2 with u read as the modulus and its target k∞ (Appendix), integrated
/// by RK4, written out independently of the library: dk/dt = (a0 + b)(k∞ − k)
/// while an AP that drives the muscle lasts, −b k otherwise; k∞ is the
/// posture of the MN whose AP came last. The right-hand side jumps at every
/// AP onset and end, so each smooth piece between them is integrated on its
/// own grid (RK4 is then accurate to rounding).
fn integrate_eq2(
    spikes: &[(Side, f64)],
    muscle: usize,
    rule: CouplingRule,
    k0: f64,
    t_end: f64,
    steps_per_piece: usize,
) -> Vec<(f64, f64)> {
    let targets = ld_targets();
    let a0 = [15.0, 5.0];
    let side_index = |s: Side| if s == Side::First { 0 } else { 1 };
    // The regime on (p, q) is that at its midpoint.
    let f = |mid: f64, k: f64| {
        let last = spikes.iter().rev().find(|s| s.1 <= mid);
        match last {
            Some(&(side, t0))
                if mid < t0 + AP && (rule == CouplingRule::Pair || side_index(side) == muscle) =>
            {
                let target = targets[side_index(side)];
                let k_inf = if muscle == 0 {
                    target.k_first
                } else {
                    target.k_second
                };
                (a0[muscle] + B) * (k_inf - k)
            }
            _ => -B * k,
        }
    };
    let mut breaks: Vec<f64> = vec![0.0, t_end];
    for &(_, t) in spikes {
        breaks.extend([t, t + AP]);
    }
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let mut out = vec![(0.0, k0)];
    let mut k = k0;
    for w in breaks.windows(2) {
        let (p, q) = (w[0], w[1]);
        let mid = 0.5 * (p + q);
        let h = (q - p) / steps_per_piece as f64;
        for i in 0..steps_per_piece {
            let k1 = f(mid, k);
            let k2 = f(mid, k + h / 2.0 * k1);
            let k3 = f(mid, k + h / 2.0 * k2);
            let k4 = f(mid, k + h * k3);
            k += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            out.push((p + (i + 1) as f64 * h, k));
        }
    }
    out
}

#[test]
fn closed_form_k_matches_eq2_integrated_numerically() {
    // Two depressor APs, a levator burst of three, one own-side repeat and a
    // depressor AP again: every case of the switching rule, with gaps
    // longer than the AP (as the spiking MNs give).
    let spikes = [
        (Side::Second, 2.0),
        (Side::Second, 6.0),
        (Side::First, 100.0),
        (Side::First, 103.5),
        (Side::First, 108.0),
        (Side::Second, 300.0),
    ];
    for rule in [CouplingRule::Pair, CouplingRule::OwnMuscle] {
        let mut p = PairCoupling::new(ld_targets(), [15.0, 5.0], B, AP, rule, [400.0, 50.0]);
        let exact: Vec<Vec<(f64, f64)>> = (0..2)
            .map(|m| integrate_eq2(&spikes, m, rule, [400.0, 50.0][m], 400.0, 2000))
            .collect();
        let mut next = 0;
        let mut worst: f64 = 0.0;
        for (i, &(t, _)) in exact[0].iter().enumerate().step_by(37) {
            while next < spikes.len() && spikes[next].1 <= t {
                p.spike(spikes[next].0, spikes[next].1);
                next += 1;
            }
            let k = p.moduli(t);
            for m in 0..2 {
                let e = exact[m][i].1;
                worst = worst.max((k[m] - e).abs() / e.abs().max(1.0));
            }
        }
        assert!(worst < 1e-9, "{rule:?}: worst relative deviation {worst}");
    }
}

#[test]
fn appendix_rule_switches_targets_only_when_the_mn_changes() {
    let mut p = PairCoupling::new(
        ld_targets(),
        [15.0, 5.0],
        B,
        AP,
        CouplingRule::Pair,
        [879.21, 800.0],
    );
    assert_eq!(p.last, None);
    // Depressor APs keep the depressed posture: k_D rises toward 800.
    p.spike(Side::Second, 10.0);
    p.spike(Side::Second, 14.0);
    assert_eq!(p.last, Some(Side::Second));
    let k = p.moduli(15.0);
    assert!(
        (k[1] - 800.0).abs() < 5.0 && (k[0] - 879.21).abs() < 5.0,
        "{k:?}"
    );
    // The first levator AP switches to the levated posture, starting from
    // the moduli at its onset: k_L heads to 1808.1, k_D to 160.
    let before = p.moduli(50.0);
    p.spike(Side::First, 50.0);
    let at = p.moduli(50.0);
    assert!(
        (at[0] - before[0]).abs() < 1e-9 && (at[1] - before[1]).abs() < 1e-9,
        "moduli are continuous at the switch"
    );
    let k = p.moduli(51.0);
    let expect_l = 1808.1 - (1808.1 - before[0]) * (-(15.0 + B) * 1.0_f64).exp();
    let expect_d = 160.0 - (160.0 - before[1]) * (-(5.0 + B) * 1.0_f64).exp();
    assert!(
        (k[0] - expect_l).abs() < 1e-9 && (k[1] - expect_d).abs() < 1e-9,
        "{k:?}"
    );
    // After the AP both decay with b.
    let k60 = p.moduli(60.0);
    assert!((k60[0] - k[0] * (-B * 9.0_f64).exp()).abs() < 1e-9);
    // Rule own_muscle: a levator AP leaves the depressor decaying.
    let mut q = PairCoupling::new(
        ld_targets(),
        [15.0, 5.0],
        B,
        AP,
        CouplingRule::OwnMuscle,
        [879.21, 800.0],
    );
    q.spike(Side::First, 0.0);
    let k = q.moduli(1.0);
    assert!((k[1] - 800.0 * (-B * 1.0_f64).exp()).abs() < 1e-9);
    assert!(k[0] > 1800.0);
}

fn forward(t_end: f64) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let mut s = model::load_run_input(&dir.join("forward.json"), t_end).unwrap();
    s.file.t_end_ms = t_end;
    s
}

/// One run at rtol = atol = `tol`: its metrics record.
fn run(t_end: f64, tol: f64) -> Record {
    let scenario = forward(t_end);
    let leg = Leg::new(&scenario.model).unwrap();
    let options = Options {
        rtol: tol,
        atol: AbsTol::Scalar(tol),
        max_steps: 500_000,
        ..Options::default()
    };
    let config = RunConfig::new(t_end, Integration::Monolithic(options));
    let mut record = Record::default();
    let a = leg.alpha_index();
    let outcome = closed_loop::run(&scenario, &config, |s| {
        record.push(s, a);
        Ok(())
    })
    .unwrap();
    record.add_events(&outcome);
    record
}

/// The paper's targets (issue 4) on the cycle after the first second of a
/// short run; the golden files of all scenarios are in tests/suite/paper/golden.rs.
#[test]
fn two_second_forward_run_meets_the_targets() {
    let record = run(2000.0, 1e-7);
    let m = metrics::compute(&record, 0.5);
    for r in metrics::forward_targets(&m) {
        assert!(
            r.passes(),
            "{}: {} (needs {})",
            r.name,
            r.shown,
            r.requirement
        );
    }
}
