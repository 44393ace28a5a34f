//! A body's export: each leg's own document (its scenario alone,
//! [`Scenario::leg_alone`]) with every id and name carrying the leg
//! (`front_C1_V`, named `front.C1.V`), then the pathways: each central one
//! a synaptic current in its target's voltage rule, each sensory one a
//! switched input with its drives and the two events that switch it where
//! its joint's angle crosses the threshold, as the legs' own triggers do.

use crate::expr::{named, num, one, Expr, Rel, Var};
use crate::model::body::{Body, Pathway, PathwaySpec, Test, TestSpec};
use crate::model::{Param, Scenario};

use super::document::{sbml_id, Condition, Document, Event, Quantity};
use super::network::{drive_current, input_id, neuron_param_id, synapse_current};
use super::ExportError;

/// The document of a body's scenario.
pub fn document(scenario: &Scenario, body: &Body) -> Result<Document, ExportError> {
    let mut doc = Document {
        id: sbml_id(&format!("stickleg_{}", scenario.file.name)),
        name: format!("{} ({})", scenario.file.name, body.file.name),
        description: body.file.description.clone(),
        numbers_sha256: crate::model::numbers_sha256(&scenario.model_text).unwrap_or_default(),
        ..Document::default()
    };
    for (i, leg) in body.legs.iter().enumerate() {
        let alone = scenario.leg_alone(i).expect("a leg of this body");
        let own = super::document(&alone)?;
        merge(&mut doc, own, &leg.name);
    }
    doc.quantities.push(Quantity {
        id: "t_end_ms".into(),
        name: "t_end_ms".into(),
        unit: "ms",
        value: Some(scenario.file.t_end_ms),
        constant: true,
        notes: format!("scenario {}", scenario.file.name),
    });
    let start = start_angles(scenario);
    for (i, (p, spec)) in body.pathways.iter().zip(&body.file.pathways).enumerate() {
        pathway(&mut doc, body, i, p, spec, &start);
    }
    Ok(doc)
}

/// Each joint's angle at t = 0 \[rad\], by its state id in the whole.
fn start_angles(scenario: &Scenario) -> Vec<(String, f64)> {
    let joints = &scenario.model.joints;
    let angles: Vec<f64> = match &scenario.file.start {
        Some(s) => joints.iter().map(|j| s.state[&j.angle]).collect(),
        None => scenario.start_angles(),
    };
    (joints.iter().zip(angles))
        .map(|(j, a)| (sbml_id(&j.angle), a))
        .collect()
}

/// An id of a leg's own document as the body's: prefixed by the leg, a
/// switched input's after `input_` (`input_front_beta_trigger`, as the
/// merged network's input `front.beta_trigger` is named).
fn leg_id(leg: &str, id: &str) -> String {
    match id.strip_prefix("input_") {
        Some(rest) => format!("input_{leg}_{rest}"),
        None => format!("{leg}_{id}"),
    }
}

/// `own` with every id prefixed by the leg, its names too, added to `doc`.
fn merge(doc: &mut Document, own: Document, leg: &str) {
    let id = |s: &str| leg_id(leg, s);
    let rename = |e: &Expr| {
        e.substitute(&|v| match v {
            Var::Named(n) => named(id(n)),
            other => Expr::Var(other.clone()),
        })
    };
    doc.quantities
        .extend(own.quantities.into_iter().map(|q| Quantity {
            id: id(&q.id),
            name: format!("{leg}.{}", q.name),
            notes: format!("leg {leg}: {}", q.notes),
            ..q
        }));
    let pairs = |v: Vec<(String, Expr)>| -> Vec<(String, Expr)> {
        v.into_iter().map(|(k, e)| (id(&k), rename(&e))).collect()
    };
    doc.initial_assignments
        .extend(pairs(own.initial_assignments));
    doc.assignment_rules.extend(pairs(own.assignment_rules));
    doc.rate_rules.extend(pairs(own.rate_rules));
    doc.events.extend(own.events.into_iter().map(|e| Event {
        id: id(&e.id),
        trigger: Condition {
            a: rename(&e.trigger.a),
            rel: e.trigger.rel,
            b: rename(&e.trigger.b),
        },
        assignments: pairs(e.assignments),
        ..e
    }));
}

/// A number of pathway `i` as a constant, with its unit and provenance.
fn number(doc: &mut Document, i: usize, key: &str, p: &Param, unit: &'static str) -> Expr {
    let path = format!("pathways[{i}].{key}");
    doc.quantities.push(Quantity {
        id: sbml_id(&path),
        name: path.clone(),
        unit,
        value: Some(p.value),
        constant: true,
        notes: format!(
            "{}: {}",
            format!("{:?}", p.provenance).to_lowercase(),
            p.source
        ),
    });
    named(sbml_id(&path))
}

/// The voltage state of cell `(leg, neuron)` and its capacitance's id.
fn voltage(body: &Body, (leg, neuron): (usize, usize)) -> (String, Expr) {
    let l = &body.legs[leg];
    let kind = l.model.network.kinds[neuron];
    let c_key = kind.parameters()[0].name;
    let c = neuron_param_id(&l.model.file, neuron, kind.name(), c_key);
    let v = sbml_id(&body.cell_name((leg, neuron))) + "_V";
    (v, named(format!("{}_{c}", l.name)))
}

/// Subtracts `current` \[pA\] from the voltage rule of `cell`.
fn inject(doc: &mut Document, body: &Body, cell: (usize, usize), current: Expr) {
    let (v, c) = voltage(body, cell);
    let rule = (doc.rate_rules.iter_mut())
        .find(|(id, _)| *id == v)
        .expect("every voltage has a rate rule");
    rule.1 = rule.1.clone() - current / c;
}

/// One pathway's part of the document, its checked form `p` and its spec
/// (the numbers with their provenance) taken apart once.
fn pathway(
    doc: &mut Document,
    body: &Body,
    i: usize,
    p: &Pathway,
    spec: &PathwaySpec,
    start: &[(String, f64)],
) {
    match (p, spec) {
        (
            Pathway::Central { from, to, .. },
            PathwaySpec::Central {
                g,
                reversal,
                threshold,
                slope,
                ..
            },
        ) => {
            let numbers = [
                ("g", g, "nS"),
                ("reversal", reversal, "mV"),
                ("threshold", threshold, "mV"),
                ("slope", slope, "mV"),
            ];
            central(doc, body, i, (*from, *to), numbers)
        }
        (
            Pathway::Sensory {
                joint, test, to, ..
            },
            PathwaySpec::Sensory {
                name,
                when,
                g,
                reversal,
                ..
            },
        ) => {
            let s = Sensed {
                name,
                to,
                g,
                reversal,
                joint: *joint,
                test: *test,
                spec: &when.test,
            };
            sensory(doc, body, i, &s, start)
        }
        _ => unreachable!("a checked pathway is of its spec's kind"),
    }
}

/// A central pathway: its synaptic current in its target's voltage rule.
fn central(
    doc: &mut Document,
    body: &Body,
    i: usize,
    (from, to): ((usize, usize), (usize, usize)),
    numbers: [(&str, &Param, &'static str); 4],
) {
    let params: Vec<(&str, Expr)> = (numbers.iter())
        .map(|&(key, value, unit)| (key, number(doc, i, key, value, unit)))
        .collect();
    let p = |key: &str| {
        let found = params.iter().find(|(k, _)| *k == key);
        found.expect("a central pathway's number").1.clone()
    };
    let v = |cell| named(voltage(body, cell).0);
    let current = synapse_current(&p, v(from), None, v(to));
    inject(doc, body, to, current);
}

/// A sensory pathway's parts: from its spec the name and the numbers with
/// their provenance, from its checked form the targets, the watched joint
/// (leg, joint) and its test (angles in rad).
struct Sensed<'a> {
    name: &'a str,
    to: &'a [(usize, usize)],
    g: &'a Param,
    reversal: &'a Param,
    joint: (usize, usize),
    test: Test,
    spec: &'a TestSpec,
}

/// A sensory pathway: its switched input, its drives onto its targets and
/// the two events that switch the input.
fn sensory(doc: &mut Document, body: &Body, i: usize, s: &Sensed<'_>, start: &[(String, f64)]) {
    let (g, e) = (
        number(doc, i, "g", s.g, "nS"),
        number(doc, i, "reversal", s.reversal, "mV"),
    );
    let name = s.name;
    let level = input_id(name);
    let (angle_id, threshold, below, t) = condition(doc, body, i, s);
    let a0 = start.iter().find(|(id, _)| *id == angle_id).map(|s| s.1);
    let a0 = a0.expect("the joint's angle");
    // The driver's rule for a sensor's state at the start.
    let on = if below { a0 < t } else { a0 > t };
    doc.quantities.push(Quantity {
        id: level.clone(),
        name: format!("input {name}"),
        unit: "1",
        value: Some(if on { 1.0 } else { 0.0 }),
        constant: false,
        notes: "level of a switched input: 1 on, 0 off".into(),
    });
    for &cell in s.to {
        let v = named(voltage(body, cell).0);
        let current = drive_current(g.clone(), e.clone(), Some(named(level.clone())), v);
        inject(doc, body, cell, current);
    }
    let (on_rel, off_rel) = if below {
        (Rel::Lt, Rel::Gt)
    } else {
        (Rel::Gt, Rel::Lt)
    };
    for (suffix, rel, value) in [("on", on_rel, 1.0), ("off", off_rel, 0.0)] {
        doc.events.push(Event {
            id: sbml_id(&format!("{name}_{suffix}")),
            trigger: Condition {
                a: named(angle_id.clone()),
                rel,
                b: threshold.clone(),
            },
            priority: 2,
            persistent: true,
            assignments: vec![(level.clone(), one(value))],
        });
    }
}

/// A sensory pathway's condition: the watched angle's state id, the
/// threshold \[rad\] as an expression over the document's constants,
/// whether the input is on below it, and the threshold's value \[rad\].
fn condition(
    doc: &mut Document,
    body: &Body,
    i: usize,
    s: &Sensed<'_>,
) -> (String, Expr, bool, f64) {
    let (leg, j) = s.joint;
    let l = &body.legs[leg];
    let joint = &l.model.joints[j];
    let angle = sbml_id(&format!("{}.{}", l.name, joint.angle));
    let per_deg = num(std::f64::consts::PI / 180.0, "rad/deg");
    match (s.spec, s.test) {
        (TestSpec::Trigger, Test::Trigger) => {
            let path = joint
                .paths
                .trigger
                .as_ref()
                .expect("checked: a trigger joint");
            let id = format!("{}_{}", l.name, sbml_id(path));
            let t = joint.trigger.expect("checked: a trigger joint");
            (angle, named(id) * per_deg, true, t)
        }
        (TestSpec::AngleAbove(a), Test::AngleAbove(t)) => {
            let x = number(doc, i, "when.test.angle_above", a, "deg");
            (angle, x * per_deg, false, t)
        }
        (TestSpec::AngleBelow(a), Test::AngleBelow(t)) => {
            let x = number(doc, i, "when.test.angle_below", a, "deg");
            (angle, x * per_deg, true, t)
        }
        _ => unreachable!("a checked test is of its spec's kind"),
    }
}
