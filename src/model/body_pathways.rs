//! Checking a body's pathways: cells named `leg.neuron` that exist, joints
//! of the named leg, numbers in their units and ranges, pathways between
//! two legs (a synapse within a leg belongs in its model's connections).

use super::body::{BodyLeg, Cell, ConditionSpec, Pathway, PathwaySpec, Test, TestSpec};
use super::{ModelError, Param};

type Bad<'a> = dyn Fn(&str, &str, String) -> ModelError + 'a;

/// Pathway `i`, checked against the legs and the pathways before it.
pub(super) fn check(
    spec: &PathwaySpec,
    i: usize,
    earlier: &[PathwaySpec],
    legs: &[BodyLeg],
    bad: &Bad<'_>,
) -> Result<Pathway, ModelError> {
    let name = spec.name().to_string();
    if name.is_empty() || earlier.iter().any(|p| p.name() == name) {
        let rule = "must be a name no other pathway has";
        return Err(bad(
            &format!("pathways[{i}].name"),
            rule,
            format!("\"{name}\""),
        ));
    }
    let at = Place { i, bad };
    match spec {
        PathwaySpec::Central { .. } => central(spec, name, &at, legs),
        PathwaySpec::Sensory { .. } => sensory(spec, name, &at, legs),
    }
}

/// Where a pathway's errors point.
struct Place<'a, 'b> {
    i: usize,
    bad: &'a Bad<'b>,
}

impl Place<'_, '_> {
    fn path(&self, field: &str) -> String {
        format!("pathways[{}].{field}", self.i)
    }

    fn err(&self, field: &str, rule: &str, got: String) -> ModelError {
        (self.bad)(&self.path(field), rule, got)
    }

    /// A number of the pathway in `unit`, with `ok` its range (`rule`).
    fn number(
        &self,
        field: &str,
        p: &Param,
        unit: &str,
        ok: fn(f64) -> bool,
        rule: &str,
    ) -> Result<f64, ModelError> {
        if p.unit != unit {
            return Err(self.err(
                &format!("{field}.unit"),
                &format!("must be \"{unit}\""),
                format!("\"{}\"", p.unit),
            ));
        }
        if !(p.value.is_finite() && ok(p.value)) {
            return Err(self.err(&format!("{field}.value"), rule, p.value.to_string()));
        }
        Ok(p.value)
    }
}

fn any(_: f64) -> bool {
    true
}

fn central(
    spec: &PathwaySpec,
    name: String,
    at: &Place<'_, '_>,
    legs: &[BodyLeg],
) -> Result<Pathway, ModelError> {
    let PathwaySpec::Central {
        from,
        to,
        synapse,
        g,
        reversal,
        threshold,
        slope,
        ..
    } = spec
    else {
        unreachable!("called for a central pathway")
    };
    let from_cell = cell(from, &at.path("from"), legs, at.bad)?;
    let to_cell = cell(to, &at.path("to"), legs, at.bad)?;
    if from_cell.0 == to_cell.0 {
        let rule = "must be in another leg than `from` (a synapse within a leg belongs in its model's connections)";
        return Err(at.err("to", rule, format!("\"{to}\"")));
    }
    Ok(Pathway::Central {
        name,
        from: from_cell,
        to: to_cell,
        synapse: *synapse,
        g: at.number("g", g, "nS", |v| v >= 0.0, "must be finite and >= 0")?,
        reversal: at.number("reversal", reversal, "mV", any, "must be finite")?,
        threshold: at.number("threshold", threshold, "mV", any, "must be finite")?,
        slope: at.number("slope", slope, "mV", |v| v > 0.0, "must be finite and > 0")?,
    })
}

fn sensory(
    spec: &PathwaySpec,
    name: String,
    at: &Place<'_, '_>,
    legs: &[BodyLeg],
) -> Result<Pathway, ModelError> {
    let PathwaySpec::Sensory {
        when,
        to,
        g,
        reversal,
        ..
    } = spec
    else {
        unreachable!("called for a sensory pathway")
    };
    let (joint, test) = condition(when, &at.path("when"), legs, at.bad)?;
    if to.is_empty() {
        return Err(at.err("to", "must name at least one neuron", "[]".into()));
    }
    let mut cells = Vec::new();
    for (k, target) in to.iter().enumerate() {
        let field = format!("to[{k}]");
        let c = cell(target, &at.path(&field), legs, at.bad)?;
        if c.0 == joint.0 {
            let rule = "must be in another leg than the condition's (within a leg, a switched drive belongs in its model)";
            return Err(at.err(&field, rule, format!("\"{target}\"")));
        }
        if cells.contains(&c) {
            return Err(at.err(&field, "names a neuron twice", format!("\"{target}\"")));
        }
        cells.push(c);
    }
    Ok(Pathway::Sensory {
        name,
        joint,
        test,
        to: cells,
        g: at.number("g", g, "nS", |v| v >= 0.0, "must be finite and >= 0")?,
        reversal: at.number("reversal", reversal, "mV", any, "must be finite")?,
    })
}

/// The cell `leg.neuron` names.
fn cell(name: &str, path: &str, legs: &[BodyLeg], bad: &Bad<'_>) -> Result<Cell, ModelError> {
    let got = format!("\"{name}\"");
    let Some((leg, neuron)) = name.split_once('.') else {
        return Err(bad(path, "must be leg.neuron, e.g. \"front.IN4\"", got));
    };
    let l = leg_index(leg, path, legs, bad, &got)?;
    let n = legs[l].model.network.neuron(neuron).ok_or_else(|| {
        let rule = format!(
            "must name a neuron of leg {leg} (its model {} has no {neuron})",
            legs[l].model_path.display()
        );
        bad(path, &rule, got.clone())
    })?;
    Ok((l, n))
}

fn leg_index(
    leg: &str,
    path: &str,
    legs: &[BodyLeg],
    bad: &Bad<'_>,
    got: &str,
) -> Result<usize, ModelError> {
    legs.iter().position(|l| l.name == leg).ok_or_else(|| {
        let names: Vec<&str> = legs.iter().map(|l| l.name.as_str()).collect();
        bad(
            path,
            &format!("must name a leg of the body ({})", names.join(", ")),
            got.to_string(),
        )
    })
}

/// The joint and test of a sensory pathway's condition.
fn condition(
    when: &ConditionSpec,
    path: &str,
    legs: &[BodyLeg],
    bad: &Bad<'_>,
) -> Result<((usize, usize), Test), ModelError> {
    let l = leg_index(
        &when.leg,
        &format!("{path}.leg"),
        legs,
        bad,
        &format!("\"{}\"", when.leg),
    )?;
    let joints = &legs[l].model.joints;
    let j = joints
        .iter()
        .position(|j| j.name == when.joint)
        .ok_or_else(|| {
            let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
            let rule = format!(
                "must name a joint of leg {} ({})",
                when.leg,
                names.join(", ")
            );
            bad(
                &format!("{path}.joint"),
                &rule,
                format!("\"{}\"", when.joint),
            )
        })?;
    let angle = |p: &Param, field: &str| {
        let at = format!("{path}.test.{field}");
        if p.unit != "deg" {
            return Err(bad(
                &format!("{at}.unit"),
                "must be \"deg\"",
                format!("\"{}\"", p.unit),
            ));
        }
        if !(p.value.is_finite() && p.value > 0.0 && p.value < 180.0) {
            return Err(bad(
                &format!("{at}.value"),
                "must be an angle in (0, 180) deg",
                p.value.to_string(),
            ));
        }
        Ok(p.value.to_radians())
    };
    let test = match &when.test {
        TestSpec::Trigger if joints[j].trigger.is_none() => {
            let rule = format!(
                "joint {} of leg {} has no sensory trigger",
                when.joint, when.leg
            );
            return Err(bad(&format!("{path}.test"), &rule, "\"trigger\"".into()));
        }
        TestSpec::Trigger => Test::Trigger,
        TestSpec::AngleAbove(p) => Test::AngleAbove(angle(p, "angle_above")?),
        TestSpec::AngleBelow(p) => Test::AngleBelow(angle(p, "angle_below")?),
    };
    Ok(((l, j), test))
}
