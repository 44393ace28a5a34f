//! Run a scenario and record it: integrate the closed loop, hand every
//! output step to the caller's sinks (trace.csv, spikes.csv, memory), then
//! measure the step metrics, the targets and the switches.

use std::io;
use std::time::Instant;

use crate::model::{ModelError, Scenario};
use crate::output::trace::{Layout, Row, Sink};
use crate::sim::config::{Integration, OnsetDetection, RunConfig};
use crate::sim::metrics;
use crate::sim::outcome::{RunError, Sample};
use crate::sim::switching::{self, Recorded, SwitchReport};
use crate::sim::target::Target;
use crate::system::leg::{Leg, Moduli};

/// Length of a run of a bare model file \[ms\] (the paper's typical 14 s).
pub const DEFAULT_T_END_MS: f64 = 14_000.0;

/// What a run is asked to do, every value already checked.
#[derive(Debug, Clone)]
pub struct RunSettings {
    /// Length of the run \[ms\].
    pub t_end: f64,
    /// Output step \[ms\].
    pub dt: f64,
    pub onsets: OnsetDetection,
    pub integration: Integration,
    /// Compute the step metrics and targets (keeps every sample in memory).
    pub metrics: bool,
    /// Time the right-hand side and the root functions (`bench`).
    pub profile: bool,
}

impl RunSettings {
    /// The closed-loop configuration these settings ask for (events kept
    /// for the metrics when they are computed).
    pub fn config(&self) -> RunConfig {
        RunConfig {
            dt: self.dt,
            onsets: self.onsets,
            keep_events: self.metrics,
            profile: self.profile,
            ..RunConfig::new(self.t_end, self.integration.clone())
        }
    }
}

mod preflight;
pub use preflight::{check_scenario, preflight, PreflightError, RunRequest};

/// What a sink's columns are made of: the trace's layout, the states'
/// units and the motoneurons' names (in the muscles' order, as spikes.csv
/// names them).
pub struct Columns {
    pub layout: Layout,
    pub units: Vec<&'static str>,
    pub motoneurons: Vec<String>,
}

/// The [`Columns`] of `scenario`'s model.
pub fn columns(scenario: &Scenario) -> Result<Columns, ModelError> {
    let leg = Leg::new(&scenario.model)?;
    Ok(Columns {
        layout: layout(&leg, &scenario.model.closed_loop()?.sensors),
        units: leg.state_names().into_iter().map(|(_, u)| u).collect(),
        motoneurons: crate::model::joint::motoneurons(&leg.joints)
            .into_iter()
            .map(String::from)
            .collect(),
    })
}

/// The trace's columns for `leg`: its states, each joint's angle, each
/// muscle's column name and each of the `sensors`.
pub fn layout(leg: &Leg, sensors: &[crate::model::Sensor]) -> Layout {
    let states: Vec<String> = leg.state_names().into_iter().map(|(n, _)| n).collect();
    let alpha = leg.alpha_index();
    Layout {
        states,
        angles: (leg.joints.iter().enumerate())
            .map(|(j, joint)| (joint.angle.clone(), alpha + 2 * j))
            .collect(),
        muscles: (leg.joints.iter())
            .flat_map(|j| j.muscles.iter().map(|m| m.column.clone()))
            .collect(),
        sensors: sensors.iter().map(|s| s.name.clone()).collect(),
    }
}

/// An output step in the plain form the sinks take.
pub fn row<'a>(s: &'a Sample<'_>) -> Row<'a> {
    Row {
        t_ms: s.t,
        y: s.y,
        moduli: s.k.as_slice(),
        forces: s.forces.as_slice(),
        sensors: s.sensors,
        new_spikes: s.new_spikes,
    }
}

/// The step metrics, the targets and the switch reports of a run (empty
/// without metrics), and whether any complete step was measured.
pub struct Measured {
    pub metrics: metrics::Metrics,
    /// Every joint's step metrics, in the joints' order.
    pub joint_metrics: Vec<metrics::joints::JointMetrics>,
    pub targets: Vec<Target>,
    pub switches: Vec<SwitchReport>,
    pub judged: bool,
    /// A body's legs' steps and phases (a leg's model: none); the paper's
    /// metrics and targets are a leg's and stay empty for a body.
    pub body: Option<metrics::legs::BodySteps>,
}

/// Measures a recorded run as `settings` ask (nothing without metrics).
pub fn measure(scenario: &Scenario, rec: &Recorded, settings: &RunSettings) -> Measured {
    if scenario.model.is_body() {
        return Measured {
            metrics: Default::default(),
            joint_metrics: Vec::new(),
            targets: Vec::new(),
            switches: Vec::new(),
            judged: false,
            body: settings
                .metrics
                .then(|| metrics::legs::of_run(&scenario.model, &rec.outcome, metrics::SKIP_MS))
                .flatten(),
        };
    }
    let dt = settings.dt;
    let (metrics, (targets, switches)) = if settings.metrics {
        (
            metrics::compute(&rec.record, dt),
            switching::scenario_targets(scenario, rec, dt),
        )
    } else {
        (Default::default(), (Vec::new(), Vec::new()))
    };
    // Without a complete cycle there is nothing to judge (no NaN rows).
    let judged = settings.metrics && metrics.cycles() > 0;
    let joint_metrics = match judged {
        true => metrics::joints::compute(&rec.record, &scenario.model.joints),
        false => Vec::new(),
    };
    Measured {
        metrics,
        joint_metrics,
        targets,
        switches,
        judged,
        body: None,
    }
}

/// A finished run: the scenario as run (late commands dropped), the
/// settings, the recording, its measurements and what the faces report.
pub struct Run {
    pub scenario: Scenario,
    pub settings: RunSettings,
    pub recorded: Recorded,
    pub measured: Measured,
    /// Wall time of the integration \[s\] (a measurement, never a verdict).
    pub wall_s: f64,
    /// Onsets per motoneuron, in the joints' muscles' order.
    pub spike_counts: Vec<usize>,
    /// The moduli at the first output step.
    pub k0: Option<Moduli>,
    /// Commands at or after t_end, not applied.
    pub commands_after_t_end_ignored: usize,
    /// What the faces should pass on to the user (printed or warned).
    pub warnings: Vec<String>,
}

/// A run that failed: why, and after how much wall time \[s\].
#[derive(Debug)]
pub struct RunFailure {
    pub error: RunError,
    pub wall_s: f64,
}

/// Drops the commands at or after `t_end` and returns how many were
/// dropped with a warning for each; a command at 0 ms is the start's and
/// always kept.
fn drop_late_commands(scenario: &mut Scenario, t_end: f64) -> (usize, Vec<String>) {
    let commands = &mut scenario.file.commands;
    let ignored = commands.iter().filter(|c| c.t_ms >= t_end).count();
    let warnings = commands
        .iter()
        .filter(|c| c.t_ms >= t_end && c.t_ms > 0.0)
        .map(|c| {
            format!(
                "the command {:?} at {} ms falls at or after the end of this {t_end} ms run and is not applied (run.json: \"commands_after_t_end_ignored\")",
                c.direction, c.t_ms
            )
        })
        .collect();
    commands.retain(|c| c.t_ms < t_end || c.t_ms == 0.0);
    (ignored, warnings)
}

/// Runs `scenario` for `settings.t_end` ms, handing every output step to
/// each of `sinks`; `progress` sees the simulated time of every output step
/// and stops the run by returning an error (a caller's interrupt). The
/// scenario must pass the closed loop's checks (`Model::closed_loop`).
pub fn run(
    mut scenario: Scenario,
    settings: &RunSettings,
    sinks: &mut [&mut dyn Sink],
    progress: &mut dyn FnMut(f64) -> io::Result<()>,
) -> Result<Run, RunFailure> {
    let t_end = settings.t_end;
    scenario.file.t_end_ms = t_end;
    let (ignored, mut warnings) = drop_late_commands(&mut scenario, t_end);
    let config = settings.config();
    let started = Instant::now();
    let mut k0 = None;
    let mut spike_counts = vec![0; scenario.model.joints.len() * 2];
    let recorded = switching::record_run_with(&scenario, &config, settings.metrics, |s| {
        progress(s.t)?;
        k0.get_or_insert(s.k);
        for &(i, _) in s.new_spikes {
            spike_counts[i] += 1;
        }
        let row = row(s);
        sinks.iter_mut().try_for_each(|sink| sink.step(&row))
    });
    let wall_s = started.elapsed().as_secs_f64();
    let recorded = recorded.map_err(|error| RunFailure { error, wall_s })?;
    let measured = measure(&scenario, &recorded, settings);
    if settings.metrics && !measured.judged && !scenario.model.is_body() {
        warnings.push(format!(
            "no complete step cycle after {} ms in this {} ms run: the step metrics and targets are not judged (run.json: \"targets_judged\": false)",
            metrics::SKIP_MS,
            crate::numbers::num(t_end)
        ));
    }
    Ok(Run {
        scenario,
        settings: settings.clone(),
        recorded,
        measured,
        wall_s,
        spike_counts,
        k0,
        commands_after_t_end_ignored: ignored,
        warnings,
    })
}
