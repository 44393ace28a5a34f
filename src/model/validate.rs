//! From parsed file to checked numbers: every value finite, in its physical
//! range and in the unit the field requires; angles converted to radians.

use super::error::ModelError;
use super::network::{lower_with, Network};
use super::param::Param;
use super::roles::{ClosedLoopCells, PaperCells, Roles};
use super::schema::{CouplingRule, ModelFile, FORMAT};
use crate::neuron::Registry;

mod checked;
mod columns;
mod finite;
mod joints;
pub use checked::{Coupling, LdJoint, Mechanics, Model, Muscles, PrJoint, StationaryPair};

/// A rule a number must satisfy.
#[derive(Clone, Copy)]
enum Range {
    Positive,
    NonNegative,
    /// Open interval (lo, hi).
    Between(f64, f64),
    Any,
}

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn invalid(&self, path: &str, rule: impl Into<String>, got: impl Into<String>) -> ModelError {
        ModelError::invalid(self.file, path, rule, got)
    }

    fn num(&self, path: &str, p: &Param, unit: &str, range: Range) -> Result<f64, ModelError> {
        if p.unit != unit {
            return Err(self.invalid(
                &format!("{path}.unit"),
                format!("must be \"{unit}\""),
                format!("\"{}\"", p.unit),
            ));
        }
        let v = p.value;
        let vpath = format!("{path}.value");
        if !v.is_finite() {
            return Err(self.invalid(&vpath, "must be finite", v.to_string()));
        }
        let ok = match range {
            Range::Positive => v > 0.0,
            Range::NonNegative => v >= 0.0,
            Range::Between(lo, hi) => v > lo && v < hi,
            Range::Any => true,
        };
        if !ok {
            let rule = match range {
                Range::Positive => "must be > 0".to_string(),
                Range::NonNegative => "must be >= 0".to_string(),
                Range::Between(lo, hi) => format!("must lie strictly between {lo} and {hi}"),
                Range::Any => unreachable!(),
            };
            return Err(self.invalid(&vpath, rule, v.to_string()));
        }
        if p.source.trim().is_empty() {
            return Err(self.invalid(
                &format!("{path}.source"),
                "must say where the value comes from",
                "an empty string",
            ));
        }
        Ok(v)
    }

    fn angle(&self, path: &str, p: &Param) -> Result<f64, ModelError> {
        Ok(self
            .num(path, p, "deg", Range::Between(0.0, 180.0))?
            .to_radians())
    }
}

const LENGTH: &str = "mm";
const MODULUS: &str = "mN/mm^2";
const TIME: &str = "ms";
const RATE: &str = "1/ms";

/// Checks a parsed model file; `file` labels errors (a path or "built-in").
pub fn validate(
    model: ModelFile,
    file: &str,
    kinds: &Registry,
    mechanisms: &crate::joint::Registry,
) -> Result<Model, ModelError> {
    let c = Checker { file };
    if model.format != FORMAT {
        return Err(c.invalid(
            "format",
            format!("must be \"{FORMAT}\""),
            format!("\"{}\"", model.format),
        ));
    }
    let inertia_scale = c.num(
        "mechanics.inertia_scale",
        &model.mechanics.inertia_scale,
        "1",
        Range::Positive,
    )?;
    let coupling = coupling(&c, &model.coupling)?;
    network_numbers(&c, &model)?;
    let network = lower_with(&model, file, kinds)?;
    let joints = joints::all(&c, &model.joints, &network, mechanisms)?;
    let (mechanics, muscles) = joints::paper(&c, &joints, inertia_scale)?;
    Ok(Model {
        roles: Roles::resolve(&network, &super::joint::motoneurons(&joints), &joints),
        joints,
        network,
        file: model,
        mechanics,
        muscles,
        coupling,
        label: file.to_string(),
        note: None,
        body: None,
    })
}

/// `coupling`: the decay rate, the AP duration and the spike threshold.
fn coupling(c: &Checker, co: &super::schema::CouplingSpec) -> Result<Coupling, ModelError> {
    let coupling = Coupling {
        b: c.num("coupling.b", &co.b, RATE, Range::NonNegative)?,
        ap_duration: c.num(
            "coupling.ap_duration",
            &co.ap_duration,
            TIME,
            Range::Positive,
        )?,
        spike_threshold: c.num(
            "coupling.spike_threshold",
            &co.spike_threshold,
            "mV",
            Range::Any,
        )?,
        rule: co.rule,
    };
    Ok(coupling)
}

/// The network sections, as far as their numbers go (names are resolved
/// when the network is lowered).
fn network_numbers(c: &Checker, model: &ModelFile) -> Result<(), ModelError> {
    // Neuron parameters are checked against their kind's table when the
    // network is lowered; names are resolved there too.
    for (i, s) in model.connections.iter().enumerate() {
        c.num(
            &format!("connections[{i}].g"),
            &s.g,
            "nS",
            Range::NonNegative,
        )?;
        c.num(
            &format!("connections[{i}].reversal"),
            &s.reversal,
            "mV",
            Range::Any,
        )?;
        c.num(
            &format!("connections[{i}].threshold"),
            &s.threshold,
            "mV",
            Range::Any,
        )?;
        c.num(
            &format!("connections[{i}].slope"),
            &s.slope,
            "mV",
            Range::Positive,
        )?;
        if let Some(g) = &s.gated_by {
            c.num(
                &format!("connections[{i}].gated_by.threshold"),
                &g.threshold,
                "mV",
                Range::Any,
            )?;
            c.num(
                &format!("connections[{i}].gated_by.slope"),
                &g.slope,
                "mV",
                Range::Positive,
            )?;
        }
    }
    for (i, d) in model.drives.iter().enumerate() {
        c.num(&format!("drives[{i}].g"), &d.g, "nS", Range::NonNegative)?;
        c.num(
            &format!("drives[{i}].reversal"),
            &d.reversal,
            "mV",
            Range::Any,
        )?;
    }
    Ok(())
}
