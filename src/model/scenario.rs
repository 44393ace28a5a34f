//! Scenario files: what a run does with a model. A scenario names its model
//! file (relative to itself), the start posture, the run's length and the
//! timed walking-direction commands.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Model, ModelError};

mod legs;
mod start;
use start::check_start;
pub use start::{StartModuli, StartState};

/// The version tag every scenario file carries in `format`.
pub const SCENARIO_FORMAT: &str = "stickleg-scenario/1";

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    Forward,
    Backward,
}

impl Direction {
    /// The name of the model's switched input that carries this command.
    pub fn input(self) -> &'static str {
        match self {
            Direction::Forward => "forward",
            Direction::Backward => "backward",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Must be [`SCENARIO_FORMAT`].
    pub format: String,
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// The model file, as a path relative to the scenario file.
    pub model: String,
    /// Length of the run \[ms\].
    pub t_end_ms: f64,
    /// Start posture \[deg\]; the moduli start at the stationary pair of the
    /// nearer end position, so the leg starts at rest.
    pub alpha0_deg: f64,
    pub beta0_deg: f64,
    /// Start angles \[deg\] of the joints after the paper's two, by their
    /// angle's name (`{"gamma": 70}`), each between that joint's postures;
    /// a joint not named starts midway between them. Its moduli start at
    /// the nearer posture's, as α's and β's do.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub further_angles_deg: std::collections::BTreeMap<String, f64>,
    /// A settled start: the whole state and the moduli at t = 0 (instead
    /// of the rest start at `alpha0_deg`/`beta0_deg`, which must then be the
    /// state's angles). `stickleg settle` computes it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<StartState>,
    /// Walking-direction commands; the first must be at t = 0.
    pub commands: Vec<CommandSpec>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandSpec {
    pub t_ms: f64,
    pub direction: Direction,
    /// For a body: the legs it commands (none: every leg). The first
    /// command, the start's, commands every leg.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub legs: Vec<String>,
}

/// A checked scenario with its model loaded.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub file: ScenarioFile,
    /// Where the model came from (for run.json) and its text (for its hash).
    pub model_path: Option<PathBuf>,
    pub model_text: String,
    pub model: Model,
    /// The text of the scenario file (for its hash); the model's text when
    /// a bare model file stands in for the scenario.
    pub scenario_text: String,
    /// Numbers changed from the files by path (a batch's or Python's
    /// `overrides`), in the order given; the texts above hold them.
    pub overrides: Vec<(String, f64)>,
}

impl Scenario {
    /// Each joint's start angle \[rad\], in the joints' order: the
    /// scenario's α and β for the paper's two joints (each leg's, in a
    /// body); a joint after them starts midway between its postures. An
    /// angle `further_angles_deg` names starts there instead.
    pub fn start_angles(&self) -> Vec<f64> {
        let (a0, b0) = (self.file.alpha0_deg, self.file.beta0_deg);
        let mut angles: Vec<f64> = (legs_joints(&self.model).into_iter())
            .flat_map(|joints| super::joint::start_angles(joints, a0, b0))
            .collect();
        let named = named_angles(&self.model);
        for (joint, angle) in named.into_iter().zip(&mut angles) {
            let Some(joint) = joint else { continue };
            if let Some(deg) = self.file.further_angles_deg.get(&joint.angle) {
                *angle = deg.to_radians();
            }
        }
        angles
    }

    /// Forward walking for `t_end_ms` from α = 28°, β = 30°, for a model
    /// given directly instead of through a scenario file.
    pub fn default_for(
        model: Model,
        model_path: Option<PathBuf>,
        model_text: String,
        t_end_ms: f64,
    ) -> Scenario {
        let file = ScenarioFile {
            format: SCENARIO_FORMAT.into(),
            name: "forward (default)".into(),
            description: "forward walking from the protracted, depressed posture".into(),
            model: model_path
                .as_ref()
                .map_or("built-in".into(), |p| p.display().to_string()),
            t_end_ms,
            alpha0_deg: 28.0,
            beta0_deg: 30.0,
            further_angles_deg: Default::default(),
            start: None,
            commands: vec![CommandSpec {
                t_ms: 0.0,
                direction: Direction::Forward,
                legs: Vec::new(),
            }],
        };
        let scenario_text = model_text.clone();
        Scenario {
            file,
            model_path,
            model_text,
            model,
            scenario_text,
            overrides: Vec::new(),
        }
    }
}

fn check(file: &ScenarioFile, label: &str, model: &Model) -> Result<(), ModelError> {
    let bad =
        |path: &str, rule: &str, got: String| Err(ModelError::invalid(label, path, rule, got));
    if file.format != SCENARIO_FORMAT {
        return bad(
            "format",
            &format!("must be \"{SCENARIO_FORMAT}\""),
            format!("\"{}\"", file.format),
        );
    }
    if !(file.t_end_ms.is_finite() && file.t_end_ms > 0.0) {
        return bad(
            "t_end_ms",
            "must be finite and > 0",
            file.t_end_ms.to_string(),
        );
    }
    let legs: Vec<&Model> = match &model.body {
        Some(b) => b.legs.iter().map(|l| &l.model).collect(),
        None => vec![model],
    };
    for leg in legs {
        if let Some((field, rule, got)) = start_angles_rule(leg, file.alpha0_deg, file.beta0_deg) {
            return bad(field, &rule, got.to_string());
        }
    }
    check_further_angles(file, label, model)?;
    if let Some(s) = &file.start {
        check_start(file, s, label, model)?;
    }
    check_commands(file, label)?;
    legs::check_command_legs(file, label, model)
}

/// The rule start angles \[deg\] break, if any: each within the model's
/// range of its joint. (field, rule, value).
pub fn start_angles_rule(
    model: &Model,
    alpha0_deg: f64,
    beta0_deg: f64,
) -> Option<(&'static str, String, f64)> {
    let m = &model.mechanics;
    let (a_lo, a_hi) = (
        m.pr.alpha_protracted.to_degrees(),
        m.pr.alpha_retracted.to_degrees(),
    );
    if !(alpha0_deg >= a_lo && alpha0_deg <= a_hi) {
        return Some((
            "alpha0_deg",
            format!("must lie in the model's alpha range [{a_lo}, {a_hi}] deg"),
            alpha0_deg,
        ));
    }
    let (b_lo, b_hi) = (
        m.ld.beta_depressed.to_degrees(),
        m.ld.beta_levated.to_degrees(),
    );
    if !(beta0_deg >= b_lo && beta0_deg <= b_hi) {
        return Some((
            "beta0_deg",
            format!("must lie in the model's beta range [{b_lo}, {b_hi}] deg"),
            beta0_deg,
        ));
    }
    None
}

/// Each leg's joints: the model's, or a body's legs' in turn.
fn legs_joints(model: &Model) -> Vec<&[super::joint::Joint]> {
    match &model.body {
        Some(b) => b.legs.iter().map(|l| &l.model.joints[..]).collect(),
        None => vec![&model.joints[..]],
    }
}

/// The joints `further_angles_deg` may name, by place in the model's
/// joints (`None` where it may not): a leg's after α and β; every joint
/// of a body (`front.alpha`), whose legs all start at `alpha0_deg` and
/// `beta0_deg` unless named.
fn named_angles(model: &Model) -> Vec<Option<&super::joint::Joint>> {
    let skip = if model.is_body() { 0 } else { 2 };
    (model.joints.iter().enumerate())
        .map(|(i, j)| (i >= skip).then_some(j))
        .collect()
}

/// `further_angles_deg`: each key a further joint's angle, each value
/// between that joint's postures, and none with a settled start (which
/// holds every angle itself).
fn check_further_angles(file: &ScenarioFile, label: &str, model: &Model) -> Result<(), ModelError> {
    let bad =
        |path: String, rule: String, got: String| Err(ModelError::invalid(label, path, rule, got));
    let further: Vec<&super::joint::Joint> = named_angles(model).into_iter().flatten().collect();
    let which = match model.is_body() {
        true => "must name the angle of a joint of a leg",
        false => "must name the angle of a joint after alpha and beta",
    };
    for (name, &deg) in &file.further_angles_deg {
        let path = format!("further_angles_deg.{name}");
        let Some(joint) = further.iter().find(|j| &j.angle == name) else {
            let known: Vec<&str> = further.iter().map(|j| j.angle.as_str()).collect();
            return bad(
                path,
                format!(
                    "{which} ({})",
                    if known.is_empty() {
                        "the model has none".to_string()
                    } else {
                        known.join(", ")
                    }
                ),
                "an unknown name".into(),
            );
        };
        // In degrees as the model file wrote them (to 1e-9 deg).
        let [a, b] =
            (joint.postures.each_ref()).map(|p| (p.angle.to_degrees() * 1e9).round() / 1e9);
        let (lo, hi) = (a.min(b), a.max(b));
        if !(deg >= lo && deg <= hi) {
            return bad(
                path,
                format!("must lie between the joint's postures [{lo}, {hi}] deg"),
                deg.to_string(),
            );
        }
        if file.start.is_some() {
            return bad(
                path,
                "must be left out with a settled start (its state holds every angle)".into(),
                deg.to_string(),
            );
        }
    }
    Ok(())
}

/// The commands: the first at 0 ms, the others later in turn, none after
/// t_end_ms.
fn check_commands(file: &ScenarioFile, label: &str) -> Result<(), ModelError> {
    let bad =
        |path: &str, rule: &str, got: String| Err(ModelError::invalid(label, path, rule, got));
    match file.commands.first() {
        None => {
            return bad(
                "commands",
                "must start with a command at t_ms = 0",
                "[]".into(),
            )
        }
        Some(c) if c.t_ms != 0.0 => {
            return bad(
                "commands[0].t_ms",
                "must be 0 (the starting direction)",
                c.t_ms.to_string(),
            )
        }
        _ => {}
    }
    for (i, w) in file.commands.windows(2).enumerate() {
        let t = w[1].t_ms;
        if !(t.is_finite() && t > w[0].t_ms && t <= file.t_end_ms) {
            return bad(
                &format!("commands[{}].t_ms", i + 1),
                &format!("must be finite, later than the command before ({} ms) and not after t_end_ms ({} ms)", w[0].t_ms, file.t_end_ms),
                t.to_string(),
            );
        }
    }
    Ok(())
}

/// Parses a scenario; `dir` resolves its model path, `label` names it in errors.
pub fn parse_scenario(text: &str, label: &str, dir: &Path) -> Result<Scenario, ModelError> {
    let file: ScenarioFile = super::from_json(text, label)?;
    let model_path = dir.join(&file.model);
    let model_text = super::read_input(&model_path)?;
    assemble(file, text, label, model_text, model_path)
}

/// A scenario and its model from text already in memory (a batch's edited
/// copies); `model_path` is where the model's text came from.
pub fn scenario_from_texts(
    text: &str,
    label: &str,
    model_text: String,
    model_path: PathBuf,
) -> Result<Scenario, ModelError> {
    let file: ScenarioFile = super::from_json(text, label)?;
    assemble(file, text, label, model_text, model_path)
}

/// A scenario with a model already parsed from `model_text` (one that
/// names neuron kinds or mechanics of its own, [`super::parse_extended`]).
pub fn scenario_with_model(
    text: &str,
    label: &str,
    model: super::Model,
    model_text: String,
    model_path: PathBuf,
) -> Result<Scenario, ModelError> {
    let file: ScenarioFile = super::from_json(text, label)?;
    checked(file, text, label, model, model_text, model_path)
}

/// The scenario `file` (parsed from `text`) with its model, both checked.
fn assemble(
    file: ScenarioFile,
    text: &str,
    label: &str,
    model_text: String,
    model_path: PathBuf,
) -> Result<Scenario, ModelError> {
    let dir = model_path.parent().unwrap_or(Path::new("."));
    let model =
        super::body::parse_model_or_body(&model_text, &model_path.display().to_string(), dir)?;
    checked(file, text, label, model, model_text, model_path)
}

fn checked(
    file: ScenarioFile,
    text: &str,
    label: &str,
    model: super::Model,
    model_text: String,
    model_path: PathBuf,
) -> Result<Scenario, ModelError> {
    check(&file, label, &model)?;
    Ok(Scenario {
        file,
        model_path: Some(model_path),
        model_text,
        model,
        scenario_text: text.to_string(),
        overrides: Vec::new(),
    })
}

/// Reads either a scenario or a model file (told apart by `format`). A model
/// file gets the default scenario with `t_end_ms`.
pub fn load_run_input(path: &Path, t_end_ms: f64) -> Result<Scenario, ModelError> {
    let text = super::read_input(path)?;
    let label = path.display().to_string();
    let format = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v.get("format").and_then(|f| f.as_str()).map(str::to_string));
    // A scenario that does not parse, or names another version, is still
    // reported as a scenario (not retried as a model file).
    let scenario_tag = SCENARIO_FORMAT
        .split('/')
        .next()
        .expect("a name before the version");
    let looks_like_scenario = match &format {
        Some(f) => f.starts_with(scenario_tag),
        None => text.contains(&format!("\"{scenario_tag}/")),
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    if looks_like_scenario {
        parse_scenario(&text, &label, dir)
    } else {
        let model = super::body::parse_model_or_body(&text, &label, dir)?;
        Ok(Scenario::default_for(
            model,
            Some(path.to_path_buf()),
            text,
            t_end_ms,
        ))
    }
}
