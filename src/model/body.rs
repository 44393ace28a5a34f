//! Bodies (`stickleg-body/1`): several legs in one file, each a leg model
//! file with its own overrides, and the pathways between legs, declared as
//! data with the provenance of every number, as a leg model's are.
//!
//! A *central* pathway is a graded synapse (the network's own kinds, D9)
//! from a neuron of one leg to a neuron of another. A *sensory* pathway is
//! a conductance switched onto named neurons of another leg by a condition
//! on one leg's mechanical state: its joint's trigger (the signal that leg
//! already feeds its own IN4, D10), or its angle above or below a stated
//! value (the anterior and posterior extreme positions). Everything
//! outside is named `leg.neuron` (`front.IN4`).
//!
//! This module reads and checks a body: every error names its JSON path
//! and the rule, as a model file's do. Running a body is the sim layer's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{paths, Model, ModelError, Param, SynapseKind};

/// Most legs a body may have (an insect's six): the whole's moduli are
/// held on the stack ([`crate::system::leg::MAX_MUSCLES`]).
pub const MAX_LEGS: usize = 6;

/// The format tag of a body file.
pub const BODY_FORMAT: &str = "stickleg-body/1";

/// A body file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyFile {
    /// Must be [`BODY_FORMAT`].
    pub format: String,
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub legs: Vec<LegSpec>,
    #[serde(default)]
    pub pathways: Vec<PathwaySpec>,
}

/// One leg: its name, its model file (relative to the body file), and
/// numbers of that file changed by the paths a batch spec uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegSpec {
    pub name: String,
    pub model: String,
    #[serde(default)]
    pub overrides: BTreeMap<String, f64>,
}

/// A pathway between legs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PathwaySpec {
    /// A graded synapse `from → to` between neurons of two legs.
    Central {
        name: String,
        from: String,
        to: String,
        synapse: SynapseKind,
        g: Param,
        reversal: Param,
        threshold: Param,
        slope: Param,
    },
    /// A conductance onto `to` (neurons of other legs) while `when` holds.
    Sensory {
        name: String,
        when: ConditionSpec,
        to: Vec<String>,
        g: Param,
        reversal: Param,
    },
}

impl PathwaySpec {
    /// The pathway's name.
    pub fn name(&self) -> &str {
        match self {
            PathwaySpec::Central { name, .. } | PathwaySpec::Sensory { name, .. } => name,
        }
    }
}

/// A condition on one leg's joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionSpec {
    pub leg: String,
    pub joint: String,
    pub test: TestSpec,
}

/// What the condition tests.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TestSpec {
    /// The joint's sensory trigger is on (its angle below the trigger).
    Trigger,
    /// The joint's angle is above the value \[deg\].
    AngleAbove(Param),
    /// The joint's angle is below the value \[deg\].
    AngleBelow(Param),
}

/// A checked body: each leg's checked model, and the pathways by index.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub file: BodyFile,
    /// How messages name the body file.
    pub label: String,
    pub legs: Vec<BodyLeg>,
    pub pathways: Vec<Pathway>,
}

/// A leg of a body.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyLeg {
    pub name: String,
    pub model: Model,
    pub model_path: PathBuf,
}

/// A neuron of a leg: (leg index, neuron index in that leg's network).
pub type Cell = (usize, usize);

/// A checked pathway, its numbers in the network's units (nS, mV).
#[derive(Debug, Clone, PartialEq)]
pub enum Pathway {
    Central {
        name: String,
        from: Cell,
        to: Cell,
        synapse: SynapseKind,
        g: f64,
        reversal: f64,
        threshold: f64,
        slope: f64,
    },
    Sensory {
        name: String,
        /// (leg, joint index in that leg's joints table).
        joint: (usize, usize),
        test: Test,
        to: Vec<Cell>,
        g: f64,
        reversal: f64,
    },
}

/// A checked condition; angles in rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Test {
    Trigger,
    AngleAbove(f64),
    AngleBelow(f64),
}

impl Body {
    /// The name `leg.neuron` of a cell, as every output writes it.
    pub fn cell_name(&self, (leg, neuron): Cell) -> String {
        let l = &self.legs[leg];
        format!("{}.{}", l.name, l.model.network.names[neuron])
    }
}

/// Whether a file's `format` tag is a body file's (any version).
pub fn is_body_format(format: &str) -> bool {
    let tag = BODY_FORMAT
        .split('/')
        .next()
        .expect("a name before the version");
    format.starts_with(&format!("{tag}/"))
}

/// Whether a JSON document is a body file, by its `format` tag.
pub fn is_body_value(v: &serde_json::Value) -> bool {
    (v.get("format").and_then(serde_json::Value::as_str)).is_some_and(is_body_format)
}

/// Whether a file's text is a body file's, by its `format` tag (text that
/// is not JSON is not).
pub fn is_body_text(text: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(text).is_ok_and(|v| is_body_value(&v))
}

/// A model file, or a body file, as its format tag says.
#[derive(Debug, Clone)]
pub enum ModelOrBody {
    Model(Box<Model>),
    Body(Box<Body>),
}

/// Reads the file at `path` once and checks it as a body file if its
/// `format` says so, else as a model file.
pub fn load_model_or_body(path: &Path) -> Result<ModelOrBody, ModelError> {
    let text = super::read_input(path)?;
    let label = path.display().to_string();
    if is_body_text(&text) {
        let dir = path.parent().unwrap_or(Path::new("."));
        return parse_body(&text, &label, dir).map(|b| ModelOrBody::Body(Box::new(b)));
    }
    super::parse(&text, &label).map(|m| ModelOrBody::Model(Box::new(m)))
}

/// A model's text, or a body's (told apart by `format`) as its whole
/// ([`Body::whole`]); a body's legs' files are read from `dir`.
pub fn parse_model_or_body(text: &str, label: &str, dir: &Path) -> Result<Model, ModelError> {
    if is_body_text(text) {
        return parse_body(text, label, dir)?.whole();
    }
    super::parse(text, label)
}

/// Reads and checks the body file at `path`.
pub fn load_body(path: &Path) -> Result<Body, ModelError> {
    let text = super::read_input(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    parse_body(&text, &path.display().to_string(), dir)
}

/// Checks a body's text; its legs' model files are read from `dir`.
pub fn parse_body(text: &str, label: &str, dir: &Path) -> Result<Body, ModelError> {
    let file: BodyFile = super::from_json(text, label)?;
    let bad = |path: &str, rule: &str, got: String| ModelError::Invalid {
        file: label.to_string(),
        path: path.to_string(),
        rule: rule.to_string(),
        got,
    };
    if file.format != BODY_FORMAT {
        return Err(bad(
            "format",
            &format!("must be \"{BODY_FORMAT}\""),
            format!("\"{}\"", file.format),
        ));
    }
    if file.legs.is_empty() || file.legs.len() > MAX_LEGS {
        return Err(bad(
            "legs",
            &format!("must name 1 to {MAX_LEGS} legs"),
            format!("{} legs", file.legs.len()),
        ));
    }
    let mut legs: Vec<BodyLeg> = Vec::new();
    for (i, spec) in file.legs.iter().enumerate() {
        let at = format!("legs[{i}].name");
        if !is_identifier(&spec.name) {
            return Err(bad(
                &at,
                "must be a letter followed by letters, digits or underscores",
                format!("\"{}\"", spec.name),
            ));
        }
        if legs.iter().any(|l| l.name == spec.name) {
            return Err(bad(
                &at,
                "must differ from every other leg's name",
                format!("\"{}\"", spec.name),
            ));
        }
        legs.push(leg(spec, i, dir, label)?);
    }
    let pathways = file
        .pathways
        .iter()
        .enumerate()
        .map(|(i, p)| super::body_pathways::check(p, i, &file.pathways[..i], &legs, &bad))
        .collect::<Result<_, _>>()?;
    Ok(Body {
        file,
        label: label.to_string(),
        legs,
        pathways,
    })
}

/// Leg `i`: its model file with its overrides applied, checked as a model.
fn leg(spec: &LegSpec, i: usize, dir: &Path, label: &str) -> Result<BodyLeg, ModelError> {
    let model_path = dir.join(&spec.model);
    let text = super::read_input(&model_path)?;
    let model_label = model_path.display().to_string();
    let text = if spec.overrides.is_empty() {
        text
    } else {
        let (mut value, first_format) = super::file_value(&text, &model_label)?;
        for (path, &x) in &spec.overrides {
            let bad = |rule: String| ModelError::Invalid {
                file: label.to_string(),
                path: format!("legs[{i}].overrides[\"{path}\"]"),
                rule,
                got: x.to_string(),
            };
            if paths::target_of(path) == paths::Target::Scenario {
                return Err(bad(
                    "addresses a scenario file; a leg's overrides change its model".into(),
                ));
            }
            if !x.is_finite() {
                return Err(bad("must be finite".into()));
            }
            paths::apply(&mut value, &super::current_path(path, first_format), x).map_err(bad)?;
        }
        value.to_string()
    };
    let model = super::parse(&text, &model_label)?;
    Ok(BodyLeg {
        name: spec.name.clone(),
        model,
        model_path,
    })
}

/// A letter, then letters, digits or underscores: a name that is an SBML
/// id, an NMODL name and part of a CSV column (a joint's, a leg's).
pub(crate) fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|f| f.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl Body {
    /// The legs' networks as one, the pathways in it: neurons and inputs
    /// named `leg.name` (`front.C1`, `front.forward`), the legs in their
    /// order (each leg's states in its own order), the legs' synapses and
    /// drives, each central pathway one synapse more, and each sensory
    /// pathway one switched input (named as the pathway) with a drive onto
    /// each of its targets. With every sensory input off, its right-hand
    /// side is each leg's and the central pathways' and nothing else.
    pub fn network(&self) -> super::Network {
        let mut net = super::Network::empty(Vec::new());
        // Where each leg's neurons and states start in the merged network.
        let mut first_neuron = Vec::new();
        for leg in &self.legs {
            let (n0, s0, i0) = (net.names.len(), net.n_states, net.inputs.len());
            first_neuron.push(n0);
            let own = &leg.model.network;
            net.names
                .extend(own.names.iter().map(|n| format!("{}.{n}", leg.name)));
            net.kinds.extend(own.kinds.iter().copied());
            net.params.extend(own.params.iter().cloned());
            net.offsets.extend(own.offsets.iter().map(|o| o + s0));
            net.inputs
                .extend(own.inputs.iter().map(|n| format!("{}.{n}", leg.name)));
            net.synapses
                .extend(own.synapses.iter().map(|s| super::network::Synapse {
                    pre: s.pre + n0,
                    post: s.post + n0,
                    gate: s.gate.map(|g| super::network::Gate {
                        neuron: g.neuron + n0,
                        ..g
                    }),
                    ..*s
                }));
            net.drives
                .extend(own.drives.iter().map(|d| super::network::Drive {
                    name: format!("{}.{}", leg.name, d.name),
                    post: d.post + n0,
                    input: d.input.map(|i| i + i0),
                    ..d.clone()
                }));
            net.n_states += own.n_states;
        }
        let global = |(leg, neuron): Cell| first_neuron[leg] + neuron;
        for p in &self.pathways {
            match p {
                Pathway::Central {
                    from,
                    to,
                    synapse,
                    g,
                    reversal,
                    threshold,
                    slope,
                    ..
                } => net.synapses.push(super::network::Synapse {
                    pre: global(*from),
                    post: global(*to),
                    kind: *synapse,
                    g: *g,
                    e_rev: *reversal,
                    theta: *threshold,
                    sigma: *slope,
                    gate: None,
                }),
                Pathway::Sensory {
                    name,
                    to,
                    g,
                    reversal,
                    ..
                } => {
                    let input = net.inputs.len();
                    net.inputs.push(name.clone());
                    for &cell in to {
                        net.drives.push(super::network::Drive {
                            name: name.clone(),
                            post: global(cell),
                            g: *g,
                            e_rev: *reversal,
                            input: Some(input),
                        });
                    }
                }
            }
        }
        net
    }
}
