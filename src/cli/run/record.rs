//! run.json, typed: every field the record holds, with its unit in its
//! name. `output::set::write_record` adds the format tag and the manifest
//! of the other files.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::cvode::Stats;
use crate::model::{CommandSpec, ModelFile, ScenarioFile};
use crate::sim::closed_loop::{OnsetDetection, Timing};
use crate::sim::driver::InstanceStats;
use crate::sim::metrics::Metrics;
use crate::sim::setups::SolverRecord;
use crate::sim::switching::SwitchReport;
use crate::sim::target::Target;
use crate::system::leg::Moduli;

/// The scenario block: the file read, or the default a bare model ran with.
#[derive(Serialize)]
#[serde(untagged)]
pub enum ScenarioBlock<'a> {
    File {
        path: String,
        sha256: String,
        file: &'a ScenarioFile,
    },
    Default {
        default: &'a ScenarioFile,
    },
}

#[derive(Serialize)]
pub struct ModelBlock<'a> {
    pub path: String,
    pub sha256: String,
    /// The sha256 of the numbers alone (see `model::numbers_sha256`).
    pub numbers_sha256: Option<String>,
    pub file: &'a ModelFile,
}

/// How the run started.
#[derive(Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StartBlock<'a> {
    /// From a state a settling run produced (`stickleg settle`).
    Settled { procedure: &'a str },
    /// From rest at the given angles.
    Rest {
        alpha0_deg: f64,
        beta0_deg: f64,
        rule: &'static str,
    },
}

/// The rule of a rest start, in words.
pub const REST_RULE: &str = "every neuron at its leak reversal with steady gates, the leg at rest; each pair's moduli at the stationary pair of the nearer end position";

/// The four moduli [mN/mm²].
#[derive(Serialize)]
pub struct ModuliBlock {
    pub k_pro: f64,
    pub k_ret: f64,
    pub k_lev: f64,
    pub k_dep: f64,
}

impl From<Moduli> for ModuliBlock {
    fn from(k: Moduli) -> Self {
        ModuliBlock {
            k_pro: k.k_protractor,
            k_ret: k.k_retractor,
            k_lev: k.k_levator,
            k_dep: k.k_depressor,
        }
    }
}

#[derive(Serialize)]
pub struct TriggerSwitch {
    pub t_ms: f64,
    pub on: bool,
}

/// Everything run.json records of one run.
#[derive(Serialize)]
pub struct RunRecord<'a> {
    pub stickleg_version: &'static str,
    pub sundials_version: String,
    pub scenario: ScenarioBlock<'a>,
    pub model: ModelBlock<'a>,
    pub t_end_ms: f64,
    pub start: StartBlock<'a>,
    #[serde(rename = "initial_moduli_mN_per_mm2")]
    pub initial_moduli: Option<ModuliBlock>,
    pub commands: &'a [CommandSpec],
    pub commands_after_t_end_ignored: usize,
    pub trigger_switch_count: usize,
    pub trigger_switches: Vec<TriggerSwitch>,
    pub switches: &'a [SwitchReport],
    pub output_step_ms: f64,
    pub spike_onsets: OnsetDetection,
    /// Every CVODE instance kind's full setup, with its KiSAO terms.
    pub solver: SolverRecord,
    pub solver_stats: Stats,
    pub solver_stats_per_instance: &'a [InstanceStats],
    pub solver_warnings: usize,
    pub solver_warnings_first: &'a [String],
    pub wall_time_s: f64,
    pub timing: Timing,
    /// Onsets per motoneuron, by name.
    pub spike_counts: BTreeMap<&'static str, usize>,
    pub metrics_after_ms: f64,
    pub metrics: &'a Metrics,
    /// Empty when no complete step was measured (nothing to judge).
    pub targets: &'a [Target],
    pub targets_judged: bool,
}
