//! A batch loaded: its spec, the base scenario and model (or body) files
//! as JSON, every run's paths checked against them, and each run's
//! scenario built and checked.

use std::path::{Path, PathBuf};

use serde_json::Value;

use super::BATCH_DT_MS;
use crate::cli::CliError;
use crate::model::{self, Scenario};
use crate::sim::studies::batch::{self, BatchRun, BatchSpec, PathTarget};

/// A batch, loaded: the spec, the base files' JSON and where they are.
pub(crate) struct Loaded {
    pub spec: BatchSpec,
    pub scenario: Value,
    pub scenario_path: PathBuf,
    /// The model file in the current format (`model::file_value`).
    pub model: Value,
    /// Whether the model file is in the first format (its paths are then
    /// read as `model::current_path` says).
    pub first_format: bool,
    pub model_path: PathBuf,
    /// The body, when the scenario's model is one (its numbers are read
    /// through it: a leg's from the leg's model).
    pub body: Option<model::Body>,
}

/// A spec, scenario or model file: bounded in size, a regular file, and
/// parsed as strictly as `run` parses it (a key given twice is an error).
fn read_json(path: &Path) -> Result<(String, Value), CliError> {
    let label = path.display().to_string();
    let text = crate::files::read_text_bounded(path, model::MAX_INPUT_BYTES)
        .map_err(|e| CliError::input(format!("{label}: cannot read: {e}")))?;
    let v = model::from_json(&text, &label).map_err(|e| CliError::input(e.to_string()))?;
    Ok((text, v))
}

impl Loaded {
    pub(crate) fn read(spec_path: &Path) -> Result<Loaded, CliError> {
        let label = spec_path.display().to_string();
        let (spec_text, _) = read_json(spec_path)?;
        let spec: BatchSpec =
            model::from_json(&spec_text, &label).map_err(|e| CliError::input(e.to_string()))?;
        spec.check(&label)
            .map_err(|e| CliError::input(e.to_string()))?;
        let dir = spec_path.parent().unwrap_or(Path::new("."));
        let scenario_path = dir.join(&spec.scenario);
        let (_, scenario) = read_json(&scenario_path)?;
        let model_rel = scenario
            .get("model")
            .and_then(Value::as_str)
            .ok_or_else(|| {
                CliError::input(format!(
                    "{}: `model`: must name the model file",
                    scenario_path.display()
                ))
            })?;
        let model_path = scenario_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(model_rel);
        let (text, value) = read_json(&model_path)?;
        let shown = model_path.display().to_string();
        let is_body = model::body::is_body_value(&value);
        let (model, first_format, body) = if is_body {
            let dir = model_path.parent().unwrap_or(Path::new("."));
            let body = model::parse_body(&text, &shown, dir)
                .map_err(|e| CliError::input(e.to_string()))?;
            (value, false, Some(body))
        } else {
            let (model, first_format) =
                model::file_value(&text, &shown).map_err(|e| CliError::input(e.to_string()))?;
            (model, first_format, None)
        };
        Ok(Loaded {
            spec,
            scenario,
            scenario_path,
            model,
            first_format,
            model_path,
            body,
        })
    }

    /// The base value at `path` (model or scenario file).
    fn base(&self, path: &str) -> Result<f64, String> {
        match batch::target_of(path) {
            PathTarget::Model => {
                if let Some(body) = &self.body {
                    return body.number(path);
                }
                let at = self.model_path_of(path);
                batch::get(&self.model, &at).map_err(|rule| batch::said_of(rule, path, &at))
            }
            PathTarget::Scenario => batch::get(&self.scenario, path),
        }
    }

    /// A model path as the current format spells it.
    fn model_path_of(&self, path: &str) -> String {
        model::current_path(path, self.first_format)
    }

    /// Every run of the design, each path checked against the base files,
    /// no two paths naming one number, and at most `max_runs` of them.
    pub(crate) fn runs(&self, max_runs: usize) -> Result<Vec<BatchRun>, CliError> {
        let mut pointers: Vec<(String, usize)> = Vec::new();
        for (i, v) in self.spec.vary.iter().enumerate() {
            let at = |rule: String| {
                CliError::input(format!(
                    "batch spec: `vary[{i}].path` \"{}\": {rule}",
                    v.path
                ))
            };
            self.base(&v.path).map_err(at)?;
            let root = match batch::target_of(&v.path) {
                PathTarget::Model => ("model", &self.model, self.model_path_of(&v.path)),
                PathTarget::Scenario => ("scenario", &self.scenario, v.path.clone()),
            };
            let inner = match (&self.body, batch::target_of(&v.path)) {
                (Some(body), PathTarget::Model) => body.pointer(&v.path),
                _ => batch::pointer(root.1, &root.2),
            };
            let pointer = format!("{}:{}", root.0, inner.map_err(at)?);
            if let Some((_, j)) = pointers.iter().find(|(p, _)| *p == pointer) {
                return Err(at(format!(
                    "names the same number as vary[{j}].path \"{}\" (the {} file's {}); vary it once",
                    self.spec.vary[*j].path,
                    root.0,
                    pointer.split_once(':').map_or("", |x| x.1)
                )));
            }
            pointers.push((pointer, i));
        }
        let nonzero = self
            .spec
            .vary
            .iter()
            .filter(|v| self.base(&v.path).is_ok_and(|b| b != 0.0))
            .count();
        match self.spec.run_count(nonzero) {
            Some(n) if n <= max_runs => {}
            n => {
                return Err(CliError::input(format!(
                    "batch spec: `design`: has {} runs, more than --max-runs ({max_runs}); raise that if you mean it",
                    n.map_or("more than 2^64".to_string(), |n| n.to_string())
                )))
            }
        }
        Ok(self.spec.runs(|p| self.base(p).expect("checked")))
    }

    /// The scenario of `run`: the base files with its overrides, checked.
    pub(crate) fn scenario(&self, run: &BatchRun) -> Result<Scenario, CliError> {
        let (mut m, mut s) = (self.model.clone(), self.scenario.clone());
        batch::apply_all(&mut m, self.first_format, &mut s, &run.overrides)
            .map_err(|e| CliError::input(format!("batch run {}: {e}", run.id)))?;
        if let Some(t) = self.spec.t_end_ms {
            s["t_end_ms"] = t.into();
            if let Some(cs) = s["commands"].as_array_mut() {
                cs.retain(|c| c["t_ms"].as_f64().is_some_and(|tc| tc < t || tc == 0.0));
            }
        }
        let label = format!("{} (batch run {})", self.scenario_path.display(), run.id);
        let scenario = model::scenario_from_texts(
            &s.to_string(),
            &label,
            m.to_string(),
            self.model_path.clone(),
        )
        .map_err(|e| {
            let overrides: Vec<String> = run
                .overrides
                .iter()
                .map(|(p, v)| format!("{p} = {v}"))
                .collect();
            match overrides.is_empty() {
                true => CliError::input(e.to_string()),
                false => CliError::input(format!("{e} (with {})", overrides.join(", "))),
            }
        })?;
        use crate::session::run::{check_scenario, PreflightError};
        use crate::sim::limits::{MAX_ROWS, MAX_T_END_MS};
        let t_end = scenario.file.t_end_ms;
        check_scenario(&scenario, (t_end, BATCH_DT_MS), (MAX_T_END_MS, MAX_ROWS)).map_err(|e| {
            let place = match (
                self.spec.t_end_ms,
                run.overrides.iter().any(|(p, _)| p == "t_end_ms"),
            ) {
                (Some(_), _) => "batch spec: `t_end_ms`".to_string(),
                (None, true) => format!("batch run {}: `t_end_ms`", run.id),
                (None, false) => format!("{}: `t_end_ms`", self.scenario_path.display()),
            };
            match e {
                PreflightError::TEnd(e) | PreflightError::Dt(e) => {
                    CliError::input(format!("{place}: {e}"))
                }
                e => CliError::input(e.to_string()),
            }
        })?;
        Ok(scenario)
    }
}
