//! The leg's joints as a list over mechanics descriptors: the list read from
//! the paper's model names the right muscles, rest lengths and moduli; the
//! leg's right-hand side, forces and Jacobian go through the descriptors;
//! and a mechanics defined here, outside the crate, drives a joint of the
//! leg without a change to the crate.

use stickleg::cli::{REFERENCE_DEFAULTS, RUN_DEFAULTS};
use stickleg::joint::{self, Field, Mechanics, MechanicsRef, Muscle, Range};
use stickleg::model;
use stickleg::sim::closed_loop;
use stickleg::sim::config::{Integration, RunConfig};
use stickleg::system::leg::{Leg, Moduli};
use stickleg::system::mechanics;

fn leg() -> Leg {
    Leg::new(&model::builtin()).unwrap()
}

fn state(leg: &Leg, alpha: f64, alpha_dot: f64, beta: f64, beta_dot: f64) -> Vec<f64> {
    let mut y = leg.network.initial_state();
    y.extend_from_slice(&[alpha, alpha_dot, beta, beta_dot]);
    y
}

/// Moduli [mN/mm²] of the paper's four muscles, in their order.
fn k() -> Moduli {
    Moduli::from_slice(&[25.0, 429.0, 1808.1, 160.0])
}

#[test]
fn the_paper_s_joints_are_the_hinge_and_the_lever_with_their_muscles() {
    let leg = leg();
    let m = &leg.mechanics;
    let names: Vec<_> = leg
        .joints
        .iter()
        .map(|j| (j.name.as_str(), j.angle.as_str(), j.mechanics.name()))
        .collect();
    assert_eq!(names, [("pr", "alpha", "hinge"), ("ld", "beta", "lever")]);
    // The sensory trigger watches β (Decision D10).
    let triggers: Vec<_> = leg.joints.iter().map(|j| j.trigger).collect();
    assert_eq!(triggers, [None, Some(m.ld.beta_trigger)]);
    let muscles: Vec<_> = leg
        .joints
        .iter()
        .flat_map(|j| {
            j.muscles.iter().map(|m| {
                let names = (m.name.as_str(), m.column.as_str(), m.motoneuron.as_str());
                (names, m.l_min, m.modulus)
            })
        })
        .collect();
    assert_eq!(
        muscles,
        [
            (("protractor", "pro", "MN_pro"), m.pr.l_min_protractor, 0),
            (("retractor", "ret", "MN_ret"), m.pr.l_min_retractor, 1),
            (("levator", "lev", "MN_lev"), m.ld.l_min_levator, 2),
            (("depressor", "dep", "MN_dep"), m.ld.l_min_depressor, 3),
        ]
    );
    // Each descriptor's table names its parameters with units and ranges.
    for j in &leg.joints {
        let table: Vec<_> = j
            .mechanics
            .parameters()
            .iter()
            .map(|f| (f.name, f.unit))
            .collect();
        assert_eq!(
            table,
            [
                ("r", "mm"),
                ("d", "mm"),
                ("inertia", "g*mm^2"),
                ("b_v", "mN/(mm/s)")
            ]
        );
        assert_eq!(j.params.len(), table.len());
    }
    let n = leg.network.n_states;
    let names = leg.state_names();
    let mech: Vec<_> = names[n..].iter().map(|(n, u)| (n.as_str(), *u)).collect();
    let paper = [
        ("alpha", "rad"),
        ("alpha_dot", "rad/s"),
        ("beta", "rad"),
        ("beta_dot", "rad/s"),
    ];
    assert_eq!(mech, paper);
    assert_eq!(leg.n_states(), names.len());
}

#[test]
fn the_leg_s_right_hand_side_and_forces_are_each_joint_s_equations() {
    let leg = leg();
    let m = &leg.mechanics;
    let n = leg.network.n_states;
    let levels = vec![1.0; leg.network.inputs.len()];
    for (alpha, beta) in [(0.5, 0.66), (2.1, 0.4), (1.2, 1.0)] {
        let y = state(&leg, alpha, -0.3, beta, 2.0);
        let mut dy = vec![0.0; leg.n_states()];
        leg.rhs(&y, &levels, &k(), &mut dy);
        let pr = mechanics::pr_derivatives(&m.pr, m.inertia_scale, 25.0, 429.0, alpha, -0.3);
        let ld = mechanics::ld_derivatives(&m.ld, m.inertia_scale, 1808.1, 160.0, beta, 2.0);
        assert_eq!(dy[n..], [pr.0, pr.1, ld.0, ld.1]);
        let (l_p, l_r) = mechanics::pr_lengths(&m.pr, alpha);
        let (l_l, l_d) = mechanics::ld_lengths(&m.ld, beta);
        assert_eq!(
            leg.forces(&y, &k()).as_slice(),
            [
                mechanics::muscle_force(25.0, l_p, m.pr.l_min_protractor),
                mechanics::muscle_force(429.0, l_r, m.pr.l_min_retractor),
                mechanics::muscle_force(1808.1, l_l, m.ld.l_min_levator),
                mechanics::muscle_force(160.0, l_d, m.ld.l_min_depressor),
            ]
        );
    }
}

/// A joint of the test's own: a torsion spring in place of muscle
/// geometry, I θ̈ = κ (k₂ − k₁) (θ₀ − θ) − c θ̇, its muscles' lengths fixed.
struct Torsion;

static TORSION: Torsion = Torsion;

const TORSION_PARAMETERS: [Field; 3] = [
    Field::new("kappa", "mm^3", Range::Positive),
    Field::new("theta0", "rad", Range::Any),
    Field::new("c", "g*mm^2/s", Range::NonNegative),
];

impl Mechanics for Torsion {
    fn name(&self) -> &'static str {
        "torsion"
    }
    fn parameters(&self) -> &'static [Field] {
        &TORSION_PARAMETERS
    }
    fn lengths(&self, _p: &[f64], _angle: f64) -> [f64; 2] {
        [1.0, 1.0]
    }
    fn acceleration(
        &self,
        p: &[f64],
        scale: f64,
        [a, b]: [Muscle; 2],
        angle: f64,
        velocity: f64,
    ) -> f64 {
        (p[0] * (b.k - a.k) * (p[1] - angle) - p[2] * velocity) / scale
    }
    fn partials(&self, p: &[f64], scale: f64, [a, b]: [Muscle; 2], _angle: f64) -> (f64, f64) {
        (-p[0] * (b.k - a.k) / scale, -p[2] / scale)
    }
    fn stationary_ratio(&self, _p: &[f64], _l_min: [f64; 2], _angle: f64) -> f64 {
        1.0
    }
}

#[test]
fn a_mechanics_defined_outside_the_crate_drives_a_joint() {
    let mut leg = leg();
    leg.joints[1].mechanics = MechanicsRef(&TORSION);
    leg.joints[1].params = vec![2.0, 0.5, 3.0];
    let n = leg.network.n_states;
    let levels = vec![0.0; leg.network.inputs.len()];
    let y = state(&leg, 0.5, 0.0, 0.2, 0.1);
    let mut dy = vec![0.0; leg.n_states()];
    leg.rhs(&y, &levels, &k(), &mut dy);
    let scale = leg.mechanics.inertia_scale;
    let acc = (2.0 * (160.0 - 1808.1) * (0.5 - 0.2) - 3.0 * 0.1) / scale;
    assert_eq!(dy[n + 2..], [0.1 * joint::S_PER_MS, acc * joint::S_PER_MS]);
    // The analytic Jacobian asks the same descriptor.
    let layout = leg.jacobian_layout();
    let mut values = vec![0.0; layout.nnz()];
    leg.jacobian(&layout, &y, &levels, &k(), &mut values);
    let muscles = leg.joints[1].muscles_at(k().as_slice());
    let (d_theta, d_velocity) = TORSION.partials(&[2.0, 0.5, 3.0], scale, muscles, 0.2);
    let at = |row, col| values[layout.position(row, col).unwrap()];
    assert_eq!(at(n + 3, n + 2), d_theta * joint::S_PER_MS);
    assert_eq!(at(n + 3, n + 3), d_velocity * joint::S_PER_MS);
    assert_eq!(at(n + 2, n + 3), joint::S_PER_MS);
}

/// The paper's model with two more motoneurons, MN_x1 and MN_x2: copies of
/// MN_pro and MN_ret with the same inputs. Motoneurons drive nothing in the
/// network, so the copies leave it as it was.
fn model_with_two_more_motoneurons() -> String {
    let text = std::fs::read_to_string("models/leg.json").unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
    let copies = [("MN_pro", "MN_x1"), ("MN_ret", "MN_x2")];
    for (from, to) in copies {
        m["neurons"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!({"name": to, "kind": "motoneuron", "parameters": {}}));
        let extra: Vec<_> = (m["connections"].as_array().unwrap().iter())
            .filter(|c| c["post"] == from)
            .map(|c| {
                let mut c = c.clone();
                c["post"] = to.into();
                c
            })
            .collect();
        m["connections"].as_array_mut().unwrap().extend(extra);
        for d in m["drives"].as_array_mut().unwrap() {
            let targets = d["targets"].as_array_mut().unwrap();
            if targets.iter().any(|t| t == from) {
                targets.push(to.into());
            }
        }
    }
    m.to_string()
}

/// A damped spring whose rest angle the two moduli shift:
/// I θ̈ = κ (k₂ − k₁) − s (θ − θ₀) − c θ̇ (I = 1 g·mm² scaled by D4's
/// factor), so it settles at θ₀ + κ (k₂ − k₁)/s, following its muscles.
struct Spring;

static SPRING: Spring = Spring;

const SPRING_PARAMETERS: [Field; 4] = [
    Field::new("kappa", "mm^2/(g*s^2)", Range::Positive),
    Field::new("s", "1/s^2", Range::Positive),
    Field::new("theta0", "rad", Range::Any),
    Field::new("c", "1/s", Range::NonNegative),
];

impl Mechanics for Spring {
    fn name(&self) -> &'static str {
        "spring"
    }
    fn parameters(&self) -> &'static [Field] {
        &SPRING_PARAMETERS
    }
    fn lengths(&self, _p: &[f64], _angle: f64) -> [f64; 2] {
        [1.0, 1.0]
    }
    fn acceleration(&self, p: &[f64], scale: f64, [a, b]: [Muscle; 2], th: f64, v: f64) -> f64 {
        (p[0] * (b.k - a.k) - p[1] * (th - p[2]) - p[3] * v) / scale
    }
    fn partials(&self, p: &[f64], scale: f64, _m: [Muscle; 2], _angle: f64) -> (f64, f64) {
        (-p[1] / scale, -p[3] / scale)
    }
    fn stationary_ratio(&self, _p: &[f64], _l_min: [f64; 2], _angle: f64) -> f64 {
        1.0
    }
}

/// A parameter as a model file writes it.
fn param(value: f64, unit: &str) -> serde_json::Value {
    serde_json::json!({"value": value, "unit": unit, "provenance": "guessed", "source": "test"})
}

/// The model with two more motoneurons and a third joint γ appended to its
/// `joints` table: the test's spring, driven by MN_x1 and MN_x2 with the paper's PR
/// coupling numbers (its postures' moduli and a0s).
fn model_with_a_spring_joint() -> String {
    let mut m: serde_json::Value =
        serde_json::from_str(&model_with_two_more_motoneurons()).unwrap();
    let k = |flexor: f64, extensor: f64| serde_json::json!({"flexor": param(flexor, "mN/mm^2"), "extensor": param(extensor, "mN/mm^2")});
    m["joints"].as_array_mut().unwrap().push(serde_json::json!({
        "name": "spring",
        "angle": "gamma",
        "mechanics": "spring",
        "parameters": {
            "kappa": param(0.4, "mm^2/(g*s^2)"),
            "s": param(400.0, "1/s^2"),
            "theta0": param(0.6, "rad"),
            "c": param(28.0, "1/s"),
        },
        "muscles": [
            {"name": "flexor", "motoneuron": "MN_x1", "l_min": param(1.0, "mm"), "a0": param(0.2, "1/ms")},
            {"name": "extensor", "motoneuron": "MN_x2", "l_min": param(1.5, "mm"), "a0": param(5.0, "1/ms")},
        ],
        "postures": [
            {"name": "flexed", "angle": param(0.2f64.to_degrees(), "deg"), "k": k(1000.0, 16.0), "t_sw": param(125.0, "ms")},
            {"name": "extended", "angle": param(1.0f64.to_degrees(), "deg"), "k": k(25.0, 429.0), "t_sw": param(375.0, "ms")},
        ],
    }));
    m.to_string()
}

/// Forward walking from rest for `t_end` ms with the spring joint γ, which
/// the model file's table adds and the test's descriptor moves: nothing
/// else is written for it.
fn three_joints(t_end: f64) -> model::Scenario {
    let forward = std::fs::read_to_string("models/forward.json").unwrap();
    let mut file: serde_json::Value = serde_json::from_str(&forward).unwrap();
    file.as_object_mut().unwrap().remove("start");
    file["t_end_ms"] = t_end.into();
    let text = model_with_a_spring_joint();
    let mechanisms = stickleg::joint::Registry::standard().with(&SPRING);
    let kinds = stickleg::neuron::Registry::standard();
    let model = model::parse_extended(&text, "three joints", &kinds, &mechanisms).unwrap();
    let s = model::scenario_with_model(
        &file.to_string(),
        "three joints",
        model,
        text,
        "x.json".into(),
    )
    .unwrap();
    let gamma = &s.model.joints[2];
    assert_eq!(
        (gamma.name.as_str(), gamma.mechanics.name()),
        ("spring", "spring")
    );
    assert_eq!([gamma.muscles[0].modulus, gamma.muscles[1].modulus], [4, 5]);
    s
}

/// Every sample's γ [rad] and every onset (motoneuron index, time [ms]).
fn run(s: &model::Scenario, integration: Integration) -> (Vec<[f64; 3]>, Vec<(usize, f64)>) {
    let config = RunConfig::new(s.file.t_end_ms, integration);
    let leg = Leg::new(&s.model).unwrap();
    let a = leg.alpha_index();
    let mut angles = Vec::new();
    let outcome = closed_loop::run(s, &config, |x| {
        angles.push([x.y[a], x.y[a + 2], x.y[a + 4]]);
        assert_eq!(x.k.as_slice().len(), 6);
        Ok(())
    })
    .unwrap();
    (angles, outcome.spikes)
}

#[test]
fn a_third_joint_added_to_the_list_runs_in_both_integrators() {
    let s = three_joints(1500.0);
    let leg = Leg::new(&s.model).unwrap();
    let names: Vec<String> = leg.state_names().into_iter().map(|(n, _)| n).collect();
    assert_eq!(names[names.len() - 2..], ["gamma", "gamma_dot"]);
    let layout = stickleg::session::run::layout(&leg, &s.model.closed_loop().unwrap().sensors);
    assert!(layout
        .header()
        .ends_with(",k_x1,k_x2,F_pro,F_ret,F_lev,F_dep,F_x1,F_x2,trigger"));

    let (partitioned, p_onsets) = run(&s, RUN_DEFAULTS.integration());
    let (monolithic, m_onsets) = run(&s, Integration::Monolithic(REFERENCE_DEFAULTS.options()));
    // The copies spike with their originals, in both integrators (the same
    // equations, inputs and start): MN_x1 (4) with MN_pro (0), MN_x2 (5)
    // with MN_ret (1).
    for onsets in [&p_onsets, &m_onsets] {
        let of = |k| {
            onsets
                .iter()
                .filter(|o| o.0 == k)
                .map(|o| o.1)
                .collect::<Vec<_>>()
        };
        assert!(of(0).len() > 3, "MN_pro spikes");
        assert_eq!(of(4), of(0));
        assert_eq!(of(5), of(1));
    }
    // γ swings between its postures, driven by its motoneurons.
    let gamma: Vec<f64> = monolithic.iter().map(|a| a[2]).collect();
    let (lo, hi) = gamma
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &g| (l.min(g), h.max(g)));
    assert!(hi - lo > 0.1, "gamma from {lo} to {hi} rad");
    // The two integrators agree on all three angles within the accuracy bar
    // the paper's joints are held to (1e-3 degrees).
    assert_eq!(partitioned.len(), monolithic.len());
    let worst = (partitioned.iter().zip(&monolithic))
        .flat_map(|(p, m)| (0..3).map(move |j| (p[j] - m[j]).abs().to_degrees()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "largest angle difference {worst} deg");
}

#[test]
fn the_descriptors_expressions_compute_what_their_rust_computes() {
    use stickleg::expr::Var;
    use stickleg::joint::input;
    // The paper's hinge and lever, and leg_fti.json's two-arm hinge.
    let fti = model::load(std::path::Path::new("models/extensions/leg_fti.json")).unwrap();
    let leg = Leg::new(&fti).unwrap();
    assert_eq!(leg.joints[2].mechanics.name(), "two_arm_hinge");
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut unit = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for joint in &leg.joints {
        let e = joint
            .mechanics
            .expressions()
            .expect("the standard mechanics export");
        for _ in 0..200 {
            let (angle, velocity) = (0.2 + 2.0 * unit(), 20.0 * unit() - 10.0);
            let k = [2000.0 * unit(), 2000.0 * unit()];
            let scale = if unit() < 0.5 { 1.0 } else { 1e-3 };
            let muscles = joint.muscles_with(k);
            let lengths = joint.mechanics.lengths(&joint.params, angle);
            let forces = [0, 1].map(|i| joint::force(muscles[i], lengths[i]));
            let inputs = [
                angle, velocity, lengths[0], lengths[1], forces[0], forces[1], scale,
            ];
            assert_eq!(inputs.len(), input::INERTIA_SCALE + 1);
            let var = |v: &Var| match v {
                Var::Param(i) => joint.params[*i],
                Var::State(i) => inputs[*i],
                other => panic!("{other:?}"),
            };
            for (l, want) in e.lengths.iter().zip(lengths) {
                assert!(
                    (l.eval(&var) - want).abs() <= 1e-12 * want.abs(),
                    "{}",
                    joint.name
                );
            }
            let want = joint
                .mechanics
                .acceleration(&joint.params, scale, muscles, angle, velocity);
            let got = e.acceleration.eval(&var);
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "{}: {got} against {want}",
                joint.name
            );
        }
    }
}

#[test]
fn the_export_refuses_a_joint_it_cannot_write() {
    let mut s = model::load_run_input(std::path::Path::new("models/forward.json"), 1000.0).unwrap();
    s.model.joints[1].mechanics = MechanicsRef(&TORSION);
    s.model.joints[1].params = vec![2.0, 0.5, 3.0];
    let e = stickleg::export::document(&s).unwrap_err().to_string();
    assert!(
        e.contains("joint ld: mechanics torsion states no expressions"),
        "{e}"
    );
    // The spring of the test has no trees: the third joint is named.
    let three = three_joints(1000.0);
    let e = stickleg::export::document(&three).unwrap_err().to_string();
    assert!(
        e.contains("joint spring: mechanics spring states no expressions"),
        "{e}"
    );
}

/// The test's spring registered under the paper's name "hinge": the PR
/// joint may then name it, but the sweeps read r, d, inertia and b_v from
/// the PR joint, so a table without them is refused at its mechanics.
struct SpringNamedHinge;

static SPRING_NAMED_HINGE: SpringNamedHinge = SpringNamedHinge;

impl Mechanics for SpringNamedHinge {
    fn name(&self) -> &'static str {
        "hinge"
    }
    fn parameters(&self) -> &'static [Field] {
        SPRING.parameters()
    }
    fn lengths(&self, p: &[f64], angle: f64) -> [f64; 2] {
        SPRING.lengths(p, angle)
    }
    fn acceleration(&self, p: &[f64], scale: f64, m: [Muscle; 2], th: f64, v: f64) -> f64 {
        SPRING.acceleration(p, scale, m, th, v)
    }
    fn partials(&self, p: &[f64], scale: f64, m: [Muscle; 2], angle: f64) -> (f64, f64) {
        SPRING.partials(p, scale, m, angle)
    }
    fn stationary_ratio(&self, p: &[f64], l_min: [f64; 2], angle: f64) -> f64 {
        SPRING.stationary_ratio(p, l_min, angle)
    }
}

#[test]
fn a_hinge_without_the_paper_s_table_is_refused_at_the_pr_joint() {
    let mut m: serde_json::Value = serde_json::from_str(model::BUILTIN_LEG).unwrap();
    m["joints"][0]["parameters"] = serde_json::json!({
        "kappa": param(0.4, "mm^2/(g*s^2)"),
        "s": param(400.0, "1/s^2"),
        "theta0": param(0.6, "rad"),
        "c": param(28.0, "1/s"),
    });
    let mechanisms = stickleg::joint::Registry::standard().with(&SPRING_NAMED_HINGE);
    let kinds = stickleg::neuron::Registry::standard();
    let e = model::parse_extended(&m.to_string(), "renamed", &kinds, &mechanisms).unwrap_err();
    assert_eq!(e.json_path(), Some("joints[0].mechanics"), "{e}");
    assert!(e.to_string().contains("r, d, inertia and b_v"), "{e}");
}
