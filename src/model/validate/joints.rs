//! `joints`: the leg's joints, each checked against its mechanics
//! descriptor's parameter table and lowered to a
//! [`Joint`](crate::model::joint::Joint); the first two are the paper's.

use std::collections::{BTreeMap, HashSet};

use super::{Checker, Range, LENGTH, MODULUS, RATE, TIME};
use crate::joint::Registry as Mechanisms;
use crate::model::error::ModelError;
use crate::model::joint::{column_of, Joint, JointMuscle, NumberPaths, Posture, MAX_JOINTS};
use crate::model::network::Network;
use crate::model::param::Param;
use crate::model::schema::{JointSpec, PostureSpec};
use crate::model::{LdJoint, Mechanics, Muscles, PrJoint, StationaryPair};

/// The `joints` table lowered in file order; every name, motoneuron and
/// parameter checked, the first error in file order reported with its
/// JSON path. The first two entries are the paper's PR and LD joints.
pub(super) fn all(
    c: &Checker,
    specs: &[JointSpec],
    network: &Network,
    mechanisms: &Mechanisms,
) -> Result<Vec<Joint>, ModelError> {
    if !(PAPER.len()..=MAX_JOINTS).contains(&specs.len()) {
        return Err(c.invalid(
            "joints",
            format!(
                "must hold the paper's PR and LD joints, then at most {} more (a leg has at most {MAX_JOINTS})",
                MAX_JOINTS - PAPER.len()
            ),
            format!("{} entries", specs.len()),
        ));
    }
    let mut joints: Vec<Joint> = Vec::with_capacity(specs.len());
    for (i, spec) in specs.iter().enumerate() {
        let joint = one(
            c,
            &format!("joints[{i}]"),
            spec,
            &joints,
            network,
            mechanisms,
        )?;
        joints.push(joint);
        super::columns::distinct(c, &joints)?;
    }
    Ok(joints)
}

/// What the first two entries are: the paper's PR joint (α, whose
/// mechanics the Fig. 5 sweeps and the metrics read as a hinge) and its LD
/// joint (β, a lever with the sensory trigger).
const PAPER: [(&str, &str); 2] = [("hinge", "the PR joint"), ("lever", "the LD joint")];

/// The paper's two joints' numbers as the sweeps and the closed-form
/// mechanics read them; α's postures in order (α grows during
/// retraction).
pub(super) fn paper(
    c: &Checker,
    joints: &[Joint],
    inertia_scale: f64,
) -> Result<(Mechanics, Muscles), ModelError> {
    let [pr, ld] = [&joints[0], &joints[1]];
    // A descriptor registered under the paper's name must still have the
    // paper's table, which the sweeps read.
    let geometry = |at: usize, j: &Joint| -> Result<[f64; 4], ModelError> {
        let p = |name: &str| {
            let found = j.mechanics.parameters().iter().position(|f| f.name == name);
            found.map(|i| j.params[i]).ok_or_else(|| {
                c.invalid(
                    &format!("joints[{at}].mechanics"),
                    "must have the parameters r, d, inertia and b_v (the paper's joints are read so)",
                    format!("\"{}\"", j.mechanics.name()),
                )
            })
        };
        Ok([p("r")?, p("d")?, p("inertia")?, p("b_v")?])
    };
    if pr.postures[0].angle >= pr.postures[1].angle {
        return Err(c.invalid(
            "joints[0].postures[0].angle.value",
            "must be below joints[0].postures[1].angle (α grows during retraction)",
            pr.postures[0].angle.to_degrees().to_string(),
        ));
    }
    let [r, d, inertia, b_v] = geometry(0, pr)?;
    let pr_joint = PrJoint {
        r,
        d,
        inertia,
        b_v,
        l_min_protractor: pr.muscles[0].l_min,
        l_min_retractor: pr.muscles[1].l_min,
        alpha_protracted: pr.postures[0].angle,
        alpha_retracted: pr.postures[1].angle,
    };
    let [r, d, inertia, b_v] = geometry(1, ld)?;
    let ld_joint = LdJoint {
        r,
        d,
        inertia,
        b_v,
        l_min_levator: ld.muscles[0].l_min,
        l_min_depressor: ld.muscles[1].l_min,
        beta_levated: ld.postures[0].angle,
        beta_depressed: ld.postures[1].angle,
        beta_trigger: ld.trigger.expect("checked: the LD joint has the trigger"),
    };
    let mechanics = Mechanics {
        inertia_scale,
        pr: pr_joint,
        ld: ld_joint,
    };
    let muscles = Muscles {
        pr_protracted: pr.postures[0].moduli,
        pr_retracted: pr.postures[1].moduli,
        ld_levated: ld.postures[0].moduli,
        ld_depressed: ld.postures[1].moduli,
    };
    Ok((mechanics, muscles))
}

/// A name used as an SBML id, an NMODL name and a CSV column: a letter,
/// then letters, digits or underscores.
fn identifier(c: &Checker, path: &str, name: &str) -> Result<(), ModelError> {
    if crate::model::body::is_identifier(name) {
        Ok(())
    } else {
        Err(c.invalid(
            path,
            "must be a letter followed by letters, digits or underscores",
            format!("\"{name}\""),
        ))
    }
}

fn one(
    c: &Checker,
    at: &str,
    spec: &JointSpec,
    before: &[Joint],
    network: &Network,
    mechanisms: &Mechanisms,
) -> Result<Joint, ModelError> {
    names(c, at, spec, before, network)?;
    let mechanics = mechanics_of(c, at, spec, before.len(), mechanisms)?;
    let params = parameters(c, at, spec, mechanics.parameters())?;
    let muscles = muscles(c, at, spec, before, network)?;
    let names = muscles.each_ref().map(|m| m.name.as_str());
    let postures =
        [0, 1].map(|p| posture(c, &format!("{at}.postures[{p}]"), &spec.postures[p], names));
    let [a, b] = postures;
    let postures = [a?, b?];
    if postures[0].name == postures[1].name || postures[0].angle == postures[1].angle {
        return Err(c.invalid(
            &format!("{at}.postures[1]"),
            "must differ from postures[0] in name and angle",
            format!("\"{}\"", spec.postures[1].name),
        ));
    }
    let trigger = trigger(c, at, spec, before.len(), &postures)?;
    overshortening(c, at, mechanics, &params, &muscles, &postures)?;
    super::finite::at_postures(c, at, mechanics, &params, &muscles, &postures)?;
    let paths = NumberPaths::of_table(
        &spec.name,
        &mechanics
            .parameters()
            .iter()
            .map(|f| f.name)
            .collect::<Vec<_>>(),
        muscles.each_ref().map(|m| m.name.as_str()),
        postures.each_ref().map(|p| p.name.as_str()),
    );
    Ok(Joint {
        name: spec.name.clone(),
        angle: spec.angle.clone(),
        mechanics,
        params,
        muscles,
        postures,
        trigger,
        paths: NumberPaths {
            trigger: trigger.map(|_| format!("joints.{}.trigger", spec.name)),
            ..paths
        },
    })
}

/// The entry's name and angle: identifiers, neither another joint's, the
/// angle no neuron's name either.
fn names(
    c: &Checker,
    at: &str,
    spec: &JointSpec,
    before: &[Joint],
    network: &Network,
) -> Result<(), ModelError> {
    identifier(c, &format!("{at}.name"), &spec.name)?;
    if before.iter().any(|j| j.name == spec.name) {
        return Err(c.invalid(
            &format!("{at}.name"),
            "must differ from every other joint's name",
            format!("\"{}\"", spec.name),
        ));
    }
    identifier(c, &format!("{at}.angle"), &spec.angle)?;
    if before.iter().any(|j| j.angle == spec.angle) || network.neuron(&spec.angle).is_some() {
        return Err(c.invalid(
            &format!("{at}.angle"),
            "must differ from every other joint's angle and every neuron's name",
            format!("\"{}\"", spec.angle),
        ));
    }
    Ok(())
}

/// The entry's mechanics descriptor, the paper's kind for its two joints.
fn mechanics_of(
    c: &Checker,
    at: &str,
    spec: &JointSpec,
    index: usize,
    mechanisms: &Mechanisms,
) -> Result<crate::joint::MechanicsRef, ModelError> {
    let Some(mechanics) = mechanisms.find(&spec.mechanics) else {
        return Err(c.invalid(
            &format!("{at}.mechanics"),
            format!("must name a mechanics ({})", mechanisms.names().join(", ")),
            format!("\"{}\"", spec.mechanics),
        ));
    };
    if let Some((kind, which)) = PAPER.get(index) {
        if mechanics.name() != *kind {
            return Err(c.invalid(
                &format!("{at}.mechanics"),
                format!("must be \"{kind}\": entry {} is the paper's {which}", index),
                format!("\"{}\"", spec.mechanics),
            ));
        }
    }
    Ok(mechanics)
}

/// The LD joint's trigger angle \[rad\], strictly between its postures; no
/// other joint has one (the model has one sensory input, `beta_trigger`).
fn trigger(
    c: &Checker,
    at: &str,
    spec: &JointSpec,
    index: usize,
    postures: &[Posture; 2],
) -> Result<Option<f64>, ModelError> {
    let path = format!("{at}.trigger");
    match (&spec.trigger, index == 1) {
        (None, false) => Ok(None),
        (None, true) => Err(c.invalid(
            &path,
            "is required: the LD joint's angle below it turns beta_trigger on (Decision D10)",
            "nothing",
        )),
        (Some(_), false) => Err(c.invalid(
            &path,
            "belongs to the LD joint (joints[1]) only",
            "a trigger",
        )),
        (Some(p), true) => {
            let angle = c.angle(&path, p)?;
            let [a, b] = postures.each_ref().map(|p| p.angle);
            if !(a.min(b) < angle && angle < a.max(b)) {
                return Err(c.invalid(
                    &format!("{path}.value"),
                    "must lie between the joint's two posture angles",
                    p.value.to_string(),
                ));
            }
            Ok(Some(angle))
        }
    }
}

/// A lever's muscle must stay longer than its rest length at both
/// postures, or its force (Eq. 15) would grow again as it overshortens.
fn overshortening(
    c: &Checker,
    at: &str,
    mechanics: crate::joint::MechanicsRef,
    params: &[f64],
    muscles: &[JointMuscle; 2],
    postures: &[Posture; 2],
) -> Result<(), ModelError> {
    if mechanics.name() != "lever" {
        return Ok(());
    }
    for (m, muscle) in muscles.iter().enumerate() {
        for p in postures {
            let l = mechanics.lengths(params, p.angle)[m];
            if l <= muscle.l_min {
                return Err(c.invalid(
                    &format!("{at}.muscles[{m}].l_min.value"),
                    format!(
                        "must be below the {} length {l:.4} mm at the {} posture",
                        muscle.name, p.name
                    ),
                    muscle.l_min.to_string(),
                ));
            }
        }
    }
    Ok(())
}

/// The entry's two muscles, each with a motoneuron of the model that no
/// other muscle has, a trace column of its own, and its numbers checked;
/// joint `before.len()`'s muscles take the moduli 2j and 2j + 1.
fn muscles(
    c: &Checker,
    at: &str,
    spec: &JointSpec,
    before: &[Joint],
    network: &Network,
) -> Result<[JointMuscle; 2], ModelError> {
    let index = before.len();
    let mut muscles = Vec::with_capacity(2);
    for (m, mu) in spec.muscles.iter().enumerate() {
        let path = format!("{at}.muscles[{m}]");
        identifier(c, &format!("{path}.name"), &mu.name)?;
        if m == 1 && mu.name == spec.muscles[0].name {
            return Err(c.invalid(
                &format!("{path}.name"),
                "must differ from the other muscle's",
                format!("\"{}\"", mu.name),
            ));
        }
        let taken = before.iter().flat_map(|j| j.muscles.iter()).chain(&muscles);
        // The paper's joints' motoneurons are the closed loop's roles: a
        // network without them is refused when a run needs them.
        let absent = network.neuron(&mu.motoneuron).is_none() && index >= PAPER.len();
        if absent
            || taken
                .clone()
                .any(|o: &JointMuscle| o.motoneuron == mu.motoneuron)
        {
            return Err(c.invalid(
                &format!("{path}.motoneuron"),
                "must name a neuron of the model that drives no other muscle",
                format!("\"{}\"", mu.motoneuron),
            ));
        }
        let column = column_of(&mu.motoneuron);
        identifier(c, &format!("{path}.motoneuron"), column)?;
        if taken.clone().any(|o: &JointMuscle| o.column == column) {
            return Err(c.invalid(
                &format!("{path}.motoneuron"),
                "must give a trace column (its name after MN_) no other muscle has",
                format!("\"{}\"", mu.motoneuron),
            ));
        }
        muscles.push(JointMuscle {
            name: mu.name.clone(),
            column: column.to_string(),
            motoneuron: mu.motoneuron.clone(),
            l_min: c.num(&format!("{path}.l_min"), &mu.l_min, LENGTH, Range::Positive)?,
            modulus: 2 * index + m,
            a0: c.num(&format!("{path}.a0"), &mu.a0, RATE, Range::Positive)?,
        });
    }
    Ok(muscles.try_into().expect("two muscles"))
}

/// The mechanics' parameters in its table's order, each present once, in
/// its unit and range; a name the table lacks is an error too.
fn parameters(
    c: &Checker,
    at: &str,
    spec: &JointSpec,
    table: &[crate::joint::Field],
) -> Result<Vec<f64>, ModelError> {
    let known: HashSet<&str> = table.iter().map(|f| f.name).collect();
    if let Some(extra) = spec.parameters.keys().find(|k| !known.contains(k.as_str())) {
        return Err(c.invalid(
            &format!("{at}.parameters.{extra}"),
            format!(
                "is not a parameter of mechanics \"{}\" ({})",
                spec.mechanics,
                table.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
            ),
            "an unknown name",
        ));
    }
    table
        .iter()
        .map(|f| {
            let path = format!("{at}.parameters.{}", f.name);
            let p = spec.parameters.get(f.name).ok_or_else(|| {
                c.invalid(
                    &path,
                    format!("is required by mechanics \"{}\"", spec.mechanics),
                    "nothing",
                )
            })?;
            let range = match f.range {
                crate::joint::Range::Any => Range::Any,
                crate::joint::Range::NonNegative => Range::NonNegative,
                crate::joint::Range::Positive => Range::Positive,
            };
            c.num(&path, p, f.unit, range)
        })
        .collect()
}

fn posture(
    c: &Checker,
    at: &str,
    spec: &PostureSpec,
    muscles: [&str; 2],
) -> Result<Posture, ModelError> {
    identifier(c, &format!("{at}.name"), &spec.name)?;
    let angle = c.angle(&format!("{at}.angle"), &spec.angle)?;
    let k = |name: &str, k: &BTreeMap<String, Param>| {
        let path = format!("{at}.k.{name}");
        let p = k
            .get(name)
            .ok_or_else(|| c.invalid(&path, "is required (one modulus per muscle)", "nothing"))?;
        c.num(&path, p, MODULUS, Range::NonNegative)
    };
    if let Some(extra) = spec.k.keys().find(|n| !muscles.contains(&n.as_str())) {
        return Err(c.invalid(
            &format!("{at}.k.{extra}"),
            format!(
                "must name one of the joint's muscles ({})",
                muscles.join(", ")
            ),
            "another name",
        ));
    }
    Ok(Posture {
        name: spec.name.clone(),
        angle,
        moduli: StationaryPair {
            k_first: k(muscles[0], &spec.k)?,
            k_second: k(muscles[1], &spec.k)?,
            t_sw: c.num(&format!("{at}.t_sw"), &spec.t_sw, TIME, Range::Positive)?,
        },
    })
}
