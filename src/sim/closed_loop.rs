//! The closed loop: network → motoneuron spikes → muscle moduli k(t) →
//! joint mechanics, with the β trigger feeding back into IN4.
//!
//! Everything that changes the right-hand side is a solver event
//! (Decision D10): each spike onset and each β = 38° crossing is located by
//! root finding, the end of each AP and each command are stop times, and
//! the method restarts (CVodeReInit) wherever the right-hand side jumps: at
//! onsets, trigger switches and commands. At an AP's end only dk/dt jumps,
//! so the run stops there without restarting.

use crate::cvode::{CvodeError, Options, Stats};
use crate::model::{Model, ModelError, Scenario};
use crate::system::coupling::PairCoupling;
use crate::system::leg::{Leg, Moduli};
use crate::system::mechanics;

use super::driver::{self, InstanceStats, Integration, Setup};
use super::monolithic::Monolithic;
pub use super::partitioned::PartitionOptions;
use super::partitioned::Partitioned;

/// The four motoneurons in the order of every per-MN table here and in
/// the outputs.
pub use crate::model::roles::MOTONEURONS;

/// How spike onsets are found (Decision D2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OnsetDetection {
    /// Upward threshold crossings located by CVODE's root finding.
    Roots,
    /// The paper's scheme: an onset is recognised at the first output step
    /// at which V is above threshold and was below it one step before, and
    /// is dated to that output step.
    OutputSteps,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Solver(#[from] CvodeError),
    #[error("the model lacks {0}, which the closed loop needs")]
    Missing(String),
    #[error("writing output: {0}")]
    Output(#[from] std::io::Error),
    #[error(
        "the event loop made no progress at t = {t} ms (a bug: please report it with the scenario)"
    )]
    Stalled { t: f64 },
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

/// What a run records at each output step.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    pub t: f64,
    pub y: &'a [f64],
    pub k: Moduli,
    /// Muscle forces [mN]: protractor, retractor, levator, depressor.
    pub forces: [f64; 4],
    pub trigger: bool,
    /// Spike onsets since the previous sample: (MN index, time [ms]).
    pub new_spikes: &'a [(usize, f64)],
}

/// Events and counters of a run; the samples go to the caller's sink.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// (motoneuron index into [`MOTONEURONS`], onset time [ms]).
    pub spikes: Vec<(usize, f64)>,
    /// (time [ms], trigger on after it); empty unless events are kept.
    pub trigger_changes: Vec<(f64, bool)>,
    /// Number of trigger switches, kept or not.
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

/// Where the wall time of a run went [s].
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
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

/// Muscle forces at the posture in `y` [mN].
pub(crate) fn forces(leg: &Leg, y: &[f64], k: &Moduli) -> [f64; 4] {
    let m = &leg.mechanics;
    let n = leg.alpha_index();
    let (l_p, l_r) = mechanics::pr_lengths(&m.pr, y[n]);
    let (l_l, l_d) = mechanics::ld_lengths(&m.ld, y[n + 2]);
    [
        mechanics::muscle_force(k.k_protractor, l_p, m.pr.l_min_protractor),
        mechanics::muscle_force(k.k_retractor, l_r, m.pr.l_min_retractor),
        mechanics::muscle_force(k.k_levator, l_l, m.ld.l_min_levator),
        mechanics::muscle_force(k.k_depressor, l_d, m.ld.l_min_depressor),
    ]
}

/// The coupling of both pairs, at rest in the stationary pair of the end
/// position nearer to the start angle.
/// `start`: the moduli (protractor, retractor, levator, depressor) of a
/// settled start; without it each pair starts at the stationary moduli of
/// the end position nearer the start posture (the leg at rest there).
pub fn couplings(
    model: &Model,
    alpha0: f64,
    beta0: f64,
    start: Option<[f64; 4]>,
) -> (PairCoupling, PairCoupling) {
    let (c, mu, m) = (&model.coupling, &model.muscles, &model.mechanics);
    let near = |x: f64, lo: f64, hi: f64, at_lo: [f64; 2], at_hi: [f64; 2]| {
        if (x - lo).abs() <= (hi - x).abs() {
            at_lo
        } else {
            at_hi
        }
    };
    let pr_k = near(
        alpha0,
        m.pr.alpha_protracted,
        m.pr.alpha_retracted,
        [mu.pr_protracted.k_first, mu.pr_protracted.k_second],
        [mu.pr_retracted.k_first, mu.pr_retracted.k_second],
    );
    let ld_k = near(
        beta0,
        m.ld.beta_depressed,
        m.ld.beta_levated,
        [mu.ld_depressed.k_first, mu.ld_depressed.k_second],
        [mu.ld_levated.k_first, mu.ld_levated.k_second],
    );
    let (pr_k, ld_k) = match start {
        Some(k) => ([k[0], k[1]], [k[2], k[3]]),
        None => (pr_k, ld_k),
    };
    (
        PairCoupling::new(
            [mu.pr_protracted, mu.pr_retracted],
            [c.a0_protractor, c.a0_retractor],
            c.b,
            c.ap_duration,
            c.rule,
            pr_k,
        ),
        PairCoupling::new(
            [mu.ld_levated, mu.ld_depressed],
            [c.a0_levator, c.a0_depressor],
            c.b,
            c.ap_duration,
            c.rule,
            ld_k,
        ),
    )
}

/// Run settings besides the scenario.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub t_end: f64,
    /// Output step [ms].
    pub dt: f64,
    pub onsets: OnsetDetection,
    pub options: Options,
    /// Keep every spike and trigger switch in the [`Outcome`]. Without it
    /// the spikes are only handed to the sink (in [`Sample::new_spikes`]) and
    /// the trigger switches only counted, so memory stays flat over long runs.
    pub keep_events: bool,
    /// Measure the time spent in the right-hand side and root functions
    /// ([`Outcome::timing`]); off, those two figures stay zero.
    pub profile: bool,
    /// Integrate partitioned, one CVODE instance per cell group with these
    /// settings (Decision D12); `None`: one instance for all states, with
    /// `options`.
    pub partition: Option<PartitionOptions>,
}

impl RunConfig {
    /// A run to `t_end` [ms] with `options` (partitioned when `partition`
    /// is given): output every 0.5 ms, onsets by root finding, every event
    /// kept, no profiling. Struct update syntax changes the rest.
    pub fn new(t_end: f64, options: Options, partition: Option<PartitionOptions>) -> Self {
        RunConfig {
            t_end,
            dt: 0.5,
            onsets: OnsetDetection::Roots,
            options,
            keep_events: true,
            profile: false,
            partition,
        }
    }
}

/// Runs the scenario and hands every output step, from t = 0 to t_end, to `sink`.
pub fn run(
    scenario: &Scenario,
    config: &RunConfig,
    mut sink: impl FnMut(&Sample<'_>) -> std::io::Result<()>,
) -> Result<Outcome, RunError> {
    let mut setup = Setup::new(scenario)?;
    let mut integration: Box<dyn Integration> = match &config.partition {
        None => Box::new(Monolithic::new(
            &setup,
            &config.options,
            config.onsets,
            config.profile,
        )?),
        Some(p) => Box::new(Partitioned::new(&setup, p, config.onsets)?),
    };
    driver::drive(&mut setup, integration.as_mut(), config, &mut sink)
}
