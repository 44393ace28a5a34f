//! The joints' part of the export: muscle lengths and forces as assignment
//! rules, each joint's equation of motion (Eqs. 11 and 17 for the paper's)
//! as rate rules, written from its mechanics' expressions (t in s,
//! converted to the model's ms at the boundary as `joint::derivatives`
//! does).

use crate::expr::{named, num, piecewise, pow, Expr, Rel, Var};
use crate::joint::input;
use crate::model::joint::Joint;

use super::document::{Document, Quantity};
use super::ExportError;

fn p(path: &str) -> Expr {
    named(super::document::sbml_id(path))
}

/// Seconds per millisecond, 1e-3 s/ms.
fn s_per_ms() -> Expr {
    num(1e-3, "s/ms")
}

/// Eq. 1: k (l − l_min)² while stretched, 0 while slack \[mN\].
fn force(k: &str, l: &str, l_min: Expr) -> Expr {
    let stretch = named(l) - l_min.clone();
    named(k)
        * pow(
            piecewise(stretch, Rel::Gt, named(l), l_min, num(0.0, "mm")),
            2,
        )
}

/// The muscles' lengths and forces (assignment rules) and each joint's two
/// rate rules, from the joints' mechanics' expressions: lengths first
/// (`l_{muscle}`), then forces (`F_{muscle}`), then the angles and
/// velocities in state order.
pub fn add(doc: &mut Document, joints: &[Joint]) -> Result<(), ExportError> {
    let mut equations = Vec::with_capacity(joints.len());
    for joint in joints {
        let e = joint
            .mechanics
            .expressions()
            .ok_or_else(|| ExportError::Mechanics {
                joint: joint.name.clone(),
                mechanics: joint.mechanics.name().into(),
            })?;
        equations.push(e);
    }
    let params = |joint: &Joint| -> Vec<Expr> { joint.paths.params.iter().map(|f| p(f)).collect() };
    let column =
        |joint: &Joint, i: usize, what: &str| format!("{what}_{}", joint.muscles[i].column);
    let mut rules = Vec::new();
    for (joint, e) in joints.iter().zip(&equations) {
        let params = params(joint);
        for (i, length) in e.lengths.iter().enumerate() {
            let angle = named(joint.angle.clone());
            let l = length.substitute(&|v| match v {
                Var::Param(k) => params[*k].clone(),
                Var::State(_) => angle.clone(),
                other => panic!("a length reads only parameters and the angle, not {other:?}"),
            });
            rules.push((column(joint, i, "l"), l));
        }
    }
    for joint in joints {
        for i in 0..joint.muscles.len() {
            let l_min = p(&joint.paths.l_min[i]);
            let f = force(&column(joint, i, "k"), &column(joint, i, "l"), l_min);
            rules.push((column(joint, i, "F"), f));
        }
    }
    for (id, e) in rules {
        let (unit, what) = if id.starts_with('l') {
            ("mm", "muscle length (Eqs. 9-10, 12-13)")
        } else {
            ("mN", "muscle force (Eq. 1)")
        };
        doc.quantities.push(Quantity {
            id: id.clone(),
            name: id.clone(),
            unit,
            value: None,
            constant: false,
            notes: what.to_string(),
        });
        doc.assignment_rules.push((id, e));
    }
    let scale = p("mechanics.inertia_scale");
    for (joint, e) in joints.iter().zip(&equations) {
        let params = params(joint);
        let velocity = format!("{}_dot", joint.angle);
        let inputs = [
            named(joint.angle.clone()),
            named(velocity.clone()),
            named(column(joint, 0, "l")),
            named(column(joint, 1, "l")),
            named(column(joint, 0, "F")),
            named(column(joint, 1, "F")),
            scale.clone(),
        ];
        debug_assert_eq!(inputs.len(), input::INERTIA_SCALE + 1);
        let acceleration = e.acceleration.substitute(&|v| match v {
            Var::Param(k) => params[*k].clone(),
            Var::State(k) => inputs[*k].clone(),
            other => panic!("an acceleration reads parameters and inputs, not {other:?}"),
        });
        doc.rate_rules
            .push((joint.angle.clone(), named(velocity.clone()) * s_per_ms()));
        doc.rate_rules.push((velocity, acceleration * s_per_ms()));
    }
    Ok(())
}
