//! run.json, typed: every field the record holds, with its unit in its
//! name. `output::set::write_record` adds the format tag and the manifest
//! of the other files.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::run::Run;
use crate::cvode::{self, Stats};
use crate::hash::sha256_hex;
use crate::model::{self, CommandSpec, ModelFile, ScenarioFile};
use crate::sim::config::OnsetDetection;
use crate::sim::metrics::Metrics;
use crate::sim::outcome::Timing;
use crate::sim::outcome::{InstanceStats, Outcome};
use crate::sim::setups::SolverRecord;
use crate::sim::switching::SwitchReport;
use crate::sim::target::Target;

/// The scenario block: the file read, or the default a bare model ran with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ScenarioBlock {
    File {
        path: String,
        sha256: String,
        file: ScenarioFile,
    },
    Default {
        default: ScenarioFile,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelBlock {
    pub path: String,
    pub sha256: String,
    /// The sha256 of the numbers alone (see `model::numbers_sha256`).
    pub numbers_sha256: Option<String>,
    /// The model file as run (a record of a first-format file reads it in
    /// the current format).
    #[serde(deserialize_with = "model::deserialize_any_format")]
    pub file: ModelFile,
    /// For a body: its file as run (`file` is then its first leg's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<model::body::BodyFile>,
}

/// How the run started.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StartBlock {
    /// From a state a settling run produced (`stickleg settle`).
    Settled { procedure: String },
    /// From rest at the given angles.
    Rest {
        alpha0_deg: f64,
        beta0_deg: f64,
        rule: String,
    },
}

/// The rule of a rest start, in words.
pub const REST_RULE: &str = "every neuron at its leak reversal with steady gates, the leg at rest; each pair's moduli at the stationary pair of the nearer end position";

/// The moduli [mN/mm²] by key, one per joint muscle (k_pro, k_ret, k_lev,
/// k_dep for the paper's leg), in the muscles' order.
pub type ModuliBlock = crate::model::StartModuli;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TriggerSwitch {
    pub t_ms: f64,
    pub on: bool,
    /// The sensor that switched, for a model with more than one (a body).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<String>,
}

/// Everything run.json records of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub stickleg_version: String,
    pub sundials_version: String,
    pub scenario: ScenarioBlock,
    pub model: ModelBlock,
    /// Numbers changed from the files by path for this run (a batch's or
    /// Python's `overrides`); the scenario and model blocks, and their
    /// sha256, are of the files with them.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub overrides: BTreeMap<String, f64>,
    pub t_end_ms: f64,
    pub start: StartBlock,
    #[serde(rename = "initial_moduli_mN_per_mm2")]
    pub initial_moduli: Option<ModuliBlock>,
    pub commands: Vec<CommandSpec>,
    pub commands_after_t_end_ignored: usize,
    pub trigger_switch_count: usize,
    pub trigger_switches: Vec<TriggerSwitch>,
    pub switches: Vec<SwitchReport>,
    pub output_step_ms: f64,
    pub spike_onsets: OnsetDetection,
    /// Every CVODE instance kind's full setup, with its KiSAO terms.
    pub solver: SolverRecord,
    pub solver_stats: Stats,
    pub solver_stats_per_instance: Vec<InstanceStats>,
    pub solver_warnings: usize,
    pub solver_warnings_first: Vec<String>,
    pub wall_time_s: f64,
    pub timing: Timing,
    /// Onsets per motoneuron, by name.
    pub spike_counts: BTreeMap<String, usize>,
    pub metrics_after_ms: f64,
    pub metrics: Metrics,
    /// Each joint's step metrics (the angle's extremes, each muscle's
    /// onsets per step, share in stance and burst onset phase), in the
    /// joints' order; empty without metrics.
    #[serde(default)]
    pub joint_metrics: Vec<crate::sim::metrics::joints::JointMetrics>,
    /// Empty when no complete step was measured (nothing to judge).
    pub targets: Vec<Target>,
    pub targets_judged: bool,
    /// A body's legs' steps and the phases between them (none for a leg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_steps: Option<crate::sim::metrics::legs::BodySteps>,
}

impl Run {
    /// The model's label in records: its path, or "built-in".
    pub fn model_label(&self) -> String {
        self.scenario
            .model_path
            .as_ref()
            .map_or("built-in".into(), |p| p.display().to_string())
    }

    /// The scenario, model and start blocks; `input`: the path the
    /// scenario (or the bare model) was read from.
    fn provenance(&self, input: &Path) -> (ScenarioBlock, ModelBlock, StartBlock) {
        let scenario = &self.scenario;
        let scenario_block = if scenario.model_path.as_deref() != Some(input) {
            ScenarioBlock::File {
                path: input.display().to_string(),
                sha256: sha256_hex(&scenario.scenario_text),
                file: scenario.file.clone(),
            }
        } else {
            ScenarioBlock::Default {
                default: scenario.file.clone(),
            }
        };
        let model_block = ModelBlock {
            path: self.model_label(),
            sha256: sha256_hex(&scenario.model_text),
            numbers_sha256: model::numbers_sha256(&scenario.model_text),
            file: scenario.model.file.clone(),
            body: scenario.model.body.as_ref().map(|b| b.file.clone()),
        };
        let start = match &scenario.file.start {
            Some(s) => StartBlock::Settled {
                procedure: s.procedure.clone(),
            },
            None => StartBlock::Rest {
                alpha0_deg: scenario.file.alpha0_deg,
                beta0_deg: scenario.file.beta0_deg,
                rule: REST_RULE.into(),
            },
        };
        (scenario_block, model_block, start)
    }

    /// Every sensor switch; each names its sensor when there are several.
    fn trigger_switches(&self, outcome: &Outcome) -> Vec<TriggerSwitch> {
        let sensors = (self.scenario.model.closed_loop())
            .map(|c| c.sensors.clone())
            .unwrap_or_default();
        (outcome.sensor_changes.iter())
            .map(|&(t_ms, i, on)| TriggerSwitch {
                t_ms,
                on,
                sensor: (sensors.len() > 1).then(|| sensors[i].name.clone()),
            })
            .collect()
    }

    /// run.json's contents (without the format tag and the file manifest,
    /// which `output::set::write_record` adds); `input` as for provenance.
    pub fn record(&self, input: &Path) -> RunRecord {
        let settings = &self.settings;
        let outcome = &self.recorded.outcome;
        let measured = &self.measured;
        let (scenario, model, start) = self.provenance(input);
        RunRecord {
            stickleg_version: env!("CARGO_PKG_VERSION").into(),
            sundials_version: cvode::sundials_version(),
            scenario,
            model,
            overrides: self.scenario.overrides.iter().cloned().collect(),
            t_end_ms: settings.t_end,
            start,
            initial_moduli: self.k0.map(|k| {
                let keys = crate::model::joint::moduli_keys(&self.scenario.model.joints);
                ModuliBlock::of(&keys, k.as_slice())
            }),
            commands: self.scenario.file.commands.clone(),
            commands_after_t_end_ignored: self.commands_after_t_end_ignored,
            trigger_switch_count: outcome.trigger_switch_count,
            trigger_switches: self.trigger_switches(outcome),
            switches: measured.switches.clone(),
            output_step_ms: settings.dt,
            spike_onsets: settings.onsets,
            solver: SolverRecord::of(&settings.integration, &self.scenario.model.joints),
            solver_stats: outcome.stats,
            solver_stats_per_instance: outcome.instances.clone(),
            solver_warnings: outcome.warning_count,
            solver_warnings_first: outcome.warnings.clone(),
            wall_time_s: self.wall_s,
            timing: outcome.timing,
            spike_counts: crate::model::joint::motoneurons(&self.scenario.model.joints)
                .into_iter()
                .map(String::from)
                .zip(self.spike_counts.iter().copied())
                .collect(),
            metrics_after_ms: crate::sim::metrics::SKIP_MS,
            metrics: measured.metrics.clone(),
            joint_metrics: measured.joint_metrics.clone(),
            targets: if measured.judged {
                measured.targets.clone()
            } else {
                Vec::new()
            },
            targets_judged: measured.judged,
            body_steps: measured.body.clone(),
        }
    }
}
