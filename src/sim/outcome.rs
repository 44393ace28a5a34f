//! What a closed-loop run gives: the samples handed to its sink, its
//! events and counters, and how it can fail.

use crate::cvode::{CvodeError, Stats};
use crate::model::ModelError;
use crate::system::leg::{Forces, Moduli};

/// One CVODE instance's counters, by the role it plays.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InstanceStats {
    pub name: String,
    pub stats: Stats,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Solver(#[from] CvodeError),
    /// A solver failure in one instance of a partitioned run.
    #[error("{instance} ({integrator}): {source}")]
    InInstance {
        instance: String,
        integrator: &'static str,
        source: CvodeError,
    },
    #[error("the model lacks {0}, which the closed loop needs")]
    Missing(String),
    #[error("writing output: {0}")]
    Output(#[from] std::io::Error),
    #[error(
        "the event loop made no progress at t = {t} ms (a bug: please report it with the scenario)"
    )]
    Stalled { t: f64 },
    #[error(
        "the run ended at t = {} ms without the output row at {} ms (a bug: please report it with the scenario and the solver flags)", crate::numbers::num(*t), crate::numbers::num(*missing)
    )]
    EndedEarly { t: f64, missing: f64 },
    #[error("the model cannot be integrated partitioned: {0}")]
    Partition(String),
    #[error(
        "the problem is stiff for fixed-point iteration: the {instance} instance had {fails} convergence failures in {steps} steps by t = {t} ms, and would creep on at its stability limit; use {flag}"
    )]
    Stiff {
        instance: String,
        fails: i64,
        steps: i64,
        t: f64,
        flag: String,
    },
}

impl RunError {
    /// Names a solver failure by the instance it happened in (`MN_pro`,
    /// `joint_ld`) and that instance's integrator.
    pub fn in_instance<'a>(
        instance: &'a str,
        integrator: &'static str,
    ) -> impl Fn(CvodeError) -> RunError + Copy + 'a {
        move |source| RunError::InInstance {
            instance: instance.to_string(),
            integrator,
            source,
        }
    }

    /// The solver failure behind this error, if there is one.
    pub fn solver(&self) -> Option<&CvodeError> {
        match self {
            RunError::Solver(e) | RunError::InInstance { source: e, .. } => Some(e),
            _ => None,
        }
    }
}

/// What a run records at each output step.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    pub t: f64,
    pub y: &'a [f64],
    pub k: Moduli,
    /// Muscle forces \[mN\], in the moduli's order.
    pub forces: Forces,
    /// Each sensor's state (the setup's sensors, a leg's trigger first).
    pub sensors: &'a [bool],
    /// Spike onsets since the previous sample: (MN index, time \[ms\]).
    pub new_spikes: &'a [(usize, f64)],
}

/// Events and counters of a run; the samples go to the caller's sink.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// (motoneuron index into [`crate::model::roles::MOTONEURONS`], onset time \[ms\]).
    pub spikes: Vec<(usize, f64)>,
    /// (time \[ms\], sensor, on after it); empty unless events are kept.
    pub sensor_changes: Vec<(f64, usize, bool)>,
    /// Number of sensor switches, kept or not.
    pub trigger_switch_count: usize,
    /// Summed over the CVODE instances.
    pub stats: Stats,
    /// Per instance: one ("leg") for the monolithic solve, seven partitioned.
    pub instances: Vec<InstanceStats>,
    pub timing: Timing,
    /// CVODE's warnings during the run (the first 20) and their number.
    pub warnings: Vec<String>,
    pub warning_count: usize,
}

impl Outcome {
    /// Sensor `sensor`'s changes: (time \[ms\], on after it).
    pub fn changes_of(&self, sensor: usize) -> Vec<(f64, bool)> {
        (self.sensor_changes.iter())
            .filter(|c| c.1 == sensor)
            .map(|&(t, _, on)| (t, on))
            .collect()
    }

    /// The first sensor's changes: a single leg's trigger.
    pub fn trigger_changes(&self) -> Vec<(f64, bool)> {
        self.changes_of(0)
    }
}

/// Where the wall time of a run went \[s\].
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Timing {
    pub total_s: f64,
    /// Inside the right-hand side (including the FD Jacobian's calls).
    pub rhs_s: f64,
    /// Inside the root functions.
    pub roots_s: f64,
    /// Handing samples to the sink (output) and handling events.
    pub output_and_events_s: f64,
}

impl Timing {
    /// The rest: CVODE's own work (linear algebra, error control, interpolation).
    pub fn cvode_s(&self) -> f64 {
        self.total_s - self.rhs_s - self.roots_s - self.output_and_events_s
    }
}
