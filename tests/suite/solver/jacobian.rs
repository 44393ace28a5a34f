//! The analytic Jacobian of the leg against difference quotients at states
//! taken from the four scenarios' own trajectories, and the solvers that use
//! it against each other.

use std::path::Path;

use stickleg::cli::RUN_DEFAULTS;
use stickleg::model::{self, Scenario};
use stickleg::sim::closed_loop;
use stickleg::sim::config::{Integration, RunConfig};
use stickleg::system::leg::{Leg, Moduli};

const SCENARIOS: [&str; 4] = [
    "forward.json",
    "backward.json",
    "switch_fb.json",
    "switch_bf.json",
];
/// States checked per scenario (4 × 260 = 1040 in all).
const STATES_PER_SCENARIO: usize = 260;

fn scenario(name: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    model::load_run_input(&dir.join(name), 14_000.0).unwrap()
}

/// Every output step of a run: (state, moduli).
fn trajectory(s: &Scenario, t_end: f64) -> Vec<(Vec<f64>, Moduli)> {
    let mut s = s.clone();
    s.file.t_end_ms = t_end;
    let config = RunConfig {
        keep_events: false,
        ..RunConfig::new(t_end, Integration::Monolithic(RUN_DEFAULTS.options()))
    };
    let mut out = Vec::new();
    closed_loop::run(&s, &config, |sample| {
        out.push((sample.y.to_vec(), sample.k));
        Ok(())
    })
    .unwrap();
    out
}

/// A small deterministic generator (64-bit LCG, Knuth's constants), so the
/// sampled states are the same on every machine.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 11
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Central differences with one Richardson step: truncation error O(h⁴).
fn numeric_jacobian(
    leg: &Leg,
    y: &[f64],
    levels: &[f64],
    k: &Moduli,
    units: &[&str],
) -> Vec<Vec<f64>> {
    let n = y.len();
    let f = |y: &[f64]| {
        let mut dy = vec![0.0; n];
        leg.rhs(y, levels, k, &mut dy);
        dy
    };
    let mut jac = vec![vec![0.0; n]; n];
    for j in 0..n {
        // Steps well inside each state's scale: 1e-3 mV, 1e-5 for gates and radians.
        let h = match units[j] {
            "mV" => 1e-3,
            _ => 1e-5,
        };
        let diff = |h: f64| {
            let (mut up, mut down) = (y.to_vec(), y.to_vec());
            up[j] += h;
            down[j] -= h;
            let (fu, fd) = (f(&up), f(&down));
            (0..n)
                .map(|i| (fu[i] - fd[i]) / (2.0 * h))
                .collect::<Vec<_>>()
        };
        let (d1, d2) = (diff(h), diff(h / 2.0));
        for i in 0..n {
            jac[i][j] = (4.0 * d2[i] - d1[i]) / 3.0;
        }
    }
    jac
}

#[test]
#[allow(clippy::needless_range_loop)] // (row, column) indexing reads as the matrix it is
fn the_analytic_jacobian_matches_difference_quotients_along_every_scenario() {
    let mut rng = Lcg(20120613);
    let mut checked = 0;
    for name in SCENARIOS {
        let s = scenario(name);
        let leg = Leg::new(&s.model).unwrap();
        let layout = leg.jacobian_layout();
        let units: Vec<&str> = leg.state_names().into_iter().map(|(_, u)| u).collect();
        let n = leg.n_states();
        // 1.5 s of each scenario: two steps, several hundred spikes, trigger on and off.
        let traj = trajectory(&s, 1500.0);
        let mut values = vec![0.0; layout.nnz()];
        for _ in 0..STATES_PER_SCENARIO {
            let (y, k) = &traj[rng.below(traj.len())];
            // Any input may be on: the direction commands and the β trigger.
            let levels: Vec<f64> = (0..leg.network.inputs.len())
                .map(|_| (rng.next() % 2) as f64)
                .collect();
            leg.jacobian(&layout, y, &levels, k, &mut values);
            let fd = numeric_jacobian(&leg, y, &levels, k, &units);
            for i in 0..n {
                let row_scale = fd[i].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for j in 0..n {
                    match layout.position(i, j) {
                        Some(p) => {
                            // The difference quotient is good to ~1e-10 of the row's
                            // scale (O(h⁴) truncation, rounding ε|f|/h); 1e-6 leaves a
                            // wide margin while a wrong term is off by O(1).
                            let bound = 1e-6 * fd[i][j].abs().max(1e-4 * row_scale) + 1e-12;
                            assert!(
                                (values[p] - fd[i][j]).abs() <= bound,
                                "{name}: d f[{i}] / d y[{j}] ({} / {}): analytic {} vs difference quotient {}",
                                leg.state_names()[i].0,
                                leg.state_names()[j].0,
                                values[p],
                                fd[i][j]
                            );
                        }
                        // Outside the pattern f_i does not read y_j at all, so the
                        // quotient is exactly zero: the pattern is complete.
                        None => assert_eq!(
                            fd[i][j], 0.0,
                            "{name}: ({i}, {j}) is missing from the pattern"
                        ),
                    }
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 1000, "{checked} states");
}

#[test]
fn the_pattern_is_sparse_and_holds_the_diagonal() {
    let leg = Leg::new(&model::builtin()).unwrap();
    let layout = leg.jacobian_layout();
    assert_eq!(layout.dim(), 48);
    for i in 0..48 {
        assert!(layout.position(i, i).is_some(), "diagonal entry {i}");
    }
    // 48 × 48 = 2304 entries; the structure has a small fraction of them.
    assert!(layout.nnz() < 300, "{} nonzeros", layout.nnz());
}
