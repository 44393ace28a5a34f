//! The neuromuscular coupling as SBML carries it: each modulus k(t) in the
//! closed form of Eqs. 3–4 as an assignment rule over parameters that
//! events set (Decisions D2, D3), and the events of stickleg's closed loop:
//! spike onsets with the AP filter, AP ends, the β trigger and the
//! direction commands.

use crate::expr::{exp, named, one, piecewise, time, Expr, Rel};
use crate::model::joint::Joint;
use crate::model::{CouplingRule, Direction, Scenario};

use super::document::{sbml_id, Condition, Document, Event, Quantity};
use super::network::input_id;

/// The joints' muscles in the order of the motoneurons that drive them:
/// each one's joint, its place in the joint's pair and its trace column.
fn muscles(joints: &[Joint]) -> Vec<(&Joint, usize, &str)> {
    joints
        .iter()
        .flat_map(|j| (0..2).map(move |i| (j, i, j.muscles[i].column.as_str())))
        .collect()
}

/// The parameters of muscle `m`'s current piece, by suffix and unit.
const PIECE: [(&str, &str, &str); 7] = [
    ("t0", "ms", "start of the current piece of k(t)"),
    ("k0", "mN/mm^2", "modulus at the start of the current AP"),
    (
        "target",
        "mN/mm^2",
        "stationary modulus the current AP drives toward",
    ),
    ("rate", "1/ms", "a0 + b of the current AP"),
    (
        "ap_end",
        "ms",
        "end of the current AP (the decay starts here)",
    ),
    ("k_end", "mN/mm^2", "modulus at ap_end"),
    ("in_ap", "1", "1 while an AP drives the muscle, else 0"),
];

/// The id of muscle `muscle`'s stationary modulus in `joint`'s posture
/// `posture` (both indices; named after its path in the model file).
pub fn posture_modulus(joint: &Joint, posture: usize, muscle: usize) -> Expr {
    named(sbml_id(&joint.paths.k[posture][muscle]))
}

fn c(key: &str) -> Expr {
    named(sbml_id(&format!("coupling.{key}")))
}

/// The id of a parameter of muscle `column`'s current piece.
fn piece(column: &str, suffix: &str) -> String {
    format!("k_{column}_{suffix}")
}

/// The moduli's rules and parameters, starting at rest at `k_start`
/// (expressions for each muscle's modulus at t = 0, in the muscles'
/// order), and every event.
pub fn add(scenario: &Scenario, doc: &mut Document, k_start: Vec<Expr>) {
    let muscles = muscles(&scenario.model.joints);
    for (&(_, _, m), k0) in muscles.iter().zip(k_start) {
        for (suffix, unit, what) in PIECE {
            let value = match suffix {
                "in_ap" | "t0" | "ap_end" | "rate" => Some(0.0),
                _ => None,
            };
            doc.quantities.push(Quantity {
                id: piece(m, suffix),
                name: piece(m, suffix),
                unit,
                value,
                constant: false,
                notes: format!("set by the events: {what}"),
            });
            if value.is_none() {
                doc.initial_assignments.push((piece(m, suffix), k0.clone()));
            }
        }
        let v = |s: &str| named(piece(m, s));
        let rising = v("target") - (v("target") - v("k0")) * exp(-(v("rate") * (time() - v("t0"))));
        let decaying = v("k_end") * exp(-(c("b") * (time() - v("ap_end"))));
        doc.quantities.push(Quantity {
            id: format!("k_{m}"),
            name: format!("k_{m}"),
            unit: "mN/mm^2",
            value: None,
            constant: false,
            notes: "elasticity modulus in closed form (Eqs. 3-4, Decision D2)".into(),
        });
        doc.assignment_rules.push((
            format!("k_{m}"),
            v("in_ap") * rising + (one(1.0) - v("in_ap")) * decaying,
        ));
    }
    onsets(scenario, doc);
    trigger(scenario, doc);
    commands(scenario, doc);
}

/// A motoneuron's counters, by suffix: (id suffix, unit, value at t = 0 or
/// `None` for an initial assignment, what it is).
const COUNTERS: [(&str, &str, Option<f64>, &str); 3] = [
    (
        "last_onset",
        "ms",
        None,
        "time of the last accepted spike onset",
    ),
    (
        "onsets",
        "1",
        Some(0.0),
        "number of accepted spike onsets so far",
    ),
    (
        "crossings",
        "1",
        Some(0.0),
        "number of upward threshold crossings, accepted or inside an AP",
    ),
];

/// One event per motoneuron: V above the spike threshold. Every assignment
/// holds only if the last onset is an AP duration ago (the AP filter), so
/// that a crossing inside an AP changes nothing, as in stickleg's driver.
fn onsets(scenario: &Scenario, doc: &mut Document) {
    let model = &scenario.model;
    let cells = model.closed_loop().expect("checked before the export");
    for (j, &mn) in cells.motoneurons.iter().enumerate() {
        let name = &model.network.names[mn];
        let [last, count, crossings] = COUNTERS.map(|(suffix, unit, value, what)| {
            let id = sbml_id(&format!("{name}.{suffix}"));
            doc.quantities.push(Quantity {
                id: id.clone(),
                name: format!("{name}.{suffix}"),
                unit,
                value,
                constant: false,
                notes: what.into(),
            });
            id
        });
        doc.initial_assignments
            .push((last.clone(), -c("ap_duration")));
        let accept = |new: Expr, id: &str| {
            let since = time() - named(last.clone());
            let kept = piecewise(new, Rel::Geq, since, c("ap_duration"), named(id));
            (id.to_string(), kept)
        };
        let mut assignments = vec![
            accept(time(), &last),
            accept(named(count.clone()) + one(1.0), &count),
            (crossings.clone(), named(crossings.clone()) + one(1.0)),
        ];
        for (id, value) in drive(&model.joints, model.coupling.rule, j) {
            assignments.push(accept(value, &id));
        }
        doc.events.push(Event {
            id: sbml_id(&format!("{name}.onset")),
            trigger: Condition {
                a: named(sbml_id(&format!("{name}.V"))),
                rel: Rel::Gt,
                b: c("spike_threshold"),
            },
            priority: 4,
            persistent: true,
            assignments,
        });
    }
    for (_, _, m) in muscles(&model.joints) {
        doc.events.push(Event {
            id: piece(m, "ap_ends"),
            trigger: Condition {
                a: time(),
                rel: Rel::Geq,
                b: named(piece(m, "ap_end")),
            },
            priority: 3,
            // An onset at the same instant moves ap_end and cancels it.
            persistent: false,
            assignments: vec![(piece(m, "in_ap"), one(0.0))],
        });
    }
}

/// What an AP of motoneuron `j` assigns (`MuscleLaw::drive`): each muscle
/// it drives starts a new piece toward the target posture of `j` (the
/// posture of its muscle's place in the joint's pair).
fn drive(joints: &[Joint], rule: CouplingRule, j: usize) -> Vec<(String, Expr)> {
    let muscles = muscles(joints);
    let (joint, side, _) = muscles[j];
    let mut out = Vec::new();
    for (i, muscle) in joint.muscles.iter().enumerate() {
        if rule == CouplingRule::OwnMuscle && i != side {
            continue;
        }
        let m = muscle.column.as_str();
        let target = posture_modulus(joint, side, i);
        let rate = named(sbml_id(&joint.paths.a0[i])) + c("b");
        let k_now = named(format!("k_{m}"));
        let k_end = target.clone()
            - (target.clone() - k_now.clone()) * exp(-(rate.clone() * c("ap_duration")));
        for (suffix, value) in [
            ("k0", k_now),
            ("t0", time()),
            ("target", target),
            ("rate", rate),
            ("ap_end", time() + c("ap_duration")),
            ("k_end", k_end),
            ("in_ap", one(1.0)),
        ] {
            out.push((piece(m, suffix), value));
        }
    }
    out
}

/// The β trigger to IN4 (Decision D10): on while β is below its angle.
fn trigger(scenario: &Scenario, doc: &mut Document) {
    let net = &scenario.model.network;
    let cells = scenario
        .model
        .closed_loop()
        .expect("checked before the export");
    let level = input_id(&net.inputs[cells.beta_trigger()]);
    let joint = (scenario.model.joints.iter())
        .find(|j| j.trigger.is_some())
        .expect("the closed loop has a trigger joint");
    let path = joint.paths.trigger.as_ref().expect("the trigger joint's");
    let angle = named(sbml_id(path)) * crate::expr::num(std::f64::consts::PI / 180.0, "rad/deg");
    for (id, rel, on) in [
        ("beta_trigger_on", Rel::Lt, 1.0),
        ("beta_trigger_off", Rel::Gt, 0.0),
    ] {
        doc.events.push(Event {
            id: id.into(),
            trigger: Condition {
                a: named(joint.angle.clone()),
                rel,
                b: angle.clone(),
            },
            priority: 2,
            persistent: true,
            assignments: vec![(level.clone(), one(on))],
        });
    }
}

/// The scenario's direction commands after the first, as time events.
fn commands(scenario: &Scenario, doc: &mut Document) {
    let net = &scenario.model.network;
    let cells = scenario
        .model
        .closed_loop()
        .expect("checked before the export");
    for (k, cmd) in scenario.file.commands.iter().enumerate().skip(1) {
        let levels = [
            (cells.forward(), cmd.direction == Direction::Forward),
            (cells.backward(), cmd.direction == Direction::Backward),
        ];
        doc.events.push(Event {
            id: format!("command_{k}"),
            trigger: Condition {
                a: time(),
                rel: Rel::Geq,
                b: named(sbml_id(&format!("commands[{k}].t_ms"))),
            },
            priority: 1,
            persistent: true,
            assignments: levels
                .iter()
                .map(|&(i, on)| (input_id(&net.inputs[i]), one(if on { 1.0 } else { 0.0 })))
                .collect(),
        });
    }
}
