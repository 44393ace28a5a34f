//! What a closed-loop run is asked to do: how the leg is integrated, how
//! onsets are found, what the run keeps.

use crate::cvode::{ErkOptions, Nonlinear, Options};

/// How far the network runs ahead by default [ms] (README: 2–20 ms cost
/// within 6 % of each other).
pub const DEFAULT_LEAD_MS: f64 = 5.0;

/// The solver settings of each kind of instance.
#[derive(Debug, Clone, PartialEq)]
pub struct PartitionOptions {
    /// The 14 non-motoneuron cells (28 states).
    pub network: Options,
    /// Each motoneuron (4 states).
    pub motoneurons: Follower,
    /// Each joint (2 states).
    pub joints: Follower,
    /// How far the network may run ahead of the others before they follow
    /// [ms]: longer leads mean fewer forced stops for the followers, and
    /// more to integrate again when a trigger crossing cuts a lead short.
    pub lead_ms: f64,
    /// Restart the joints at their muscles' onsets (the default); off, they
    /// only stop there (k(t) is continuous, only dk/dt jumps), which
    /// measured far less accurate.
    pub restart_joints_at_onsets: bool,
}

impl PartitionOptions {
    /// Every instance with `base`, except the network at 1/100 of its
    /// tolerances. Its error accumulates into the phase of the rhythm over
    /// many steps; the motoneurons' is reset by every spike. At the base
    /// tolerances the onsets drift by 3 µs per simulated second (42 µs after
    /// 14 s); at 1/100 they stay within 2 µs over 14 s (README).
    pub fn from_base(base: &Options) -> Self {
        // The 4- and 2-state instances have no analytic Jacobian: Newton
        // there uses dense LU on difference quotients.
        let small = Options {
            nonlinear: match base.nonlinear {
                Nonlinear::Newton(_) => Nonlinear::NEWTON_DENSE,
                fixed_point => fixed_point,
            },
            ..base.clone()
        };
        PartitionOptions {
            network: base.scaled(0.01),
            motoneurons: Follower::Cvode(small.clone()),
            joints: Follower::Cvode(small),
            lead_ms: DEFAULT_LEAD_MS,
            restart_joints_at_onsets: true,
        }
    }
}

/// How one kind of follower (each motoneuron, each joint) is integrated:
/// by CVODE, or by ARKODE's explicit Runge–Kutta stepper. The network,
/// which hands its interpolants to the followers, is always CVODE.
#[derive(Debug, Clone, PartialEq)]
pub enum Follower {
    Cvode(Options),
    Erk(ErkOptions),
}

impl Follower {
    /// ERKStep of `order` at the tolerances and step limit of `options`.
    pub fn erk(order: u32, options: &Options) -> Follower {
        Follower::Erk(ErkOptions {
            order,
            rtol: options.rtol,
            atol: options.atol.clone(),
            max_steps: options.max_steps.max(1) as u64,
            root_directions: options.root_directions.clone(),
        })
    }

    /// The setup in words.
    pub fn describe(&self) -> String {
        match self {
            Follower::Cvode(o) => o.describe(),
            Follower::Erk(e) => e.describe(),
        }
    }

    /// `base` with this kind's tolerances and step limit: the tolerances an
    /// `--instance` setup of this kind without `@FACTOR` runs at.
    pub fn tolerances(&self, base: &Options) -> Options {
        match self {
            Follower::Cvode(o) => o.clone(),
            Follower::Erk(e) => Options {
                rtol: e.rtol,
                atol: e.atol.clone(),
                ..base.clone()
            },
        }
    }

    /// The CVODE options, if CVODE integrates this kind.
    pub fn cvode(&self) -> Option<&Options> {
        match self {
            Follower::Cvode(o) => Some(o),
            Follower::Erk(_) => None,
        }
    }

    pub fn cvode_mut(&mut self) -> Option<&mut Options> {
        match self {
            Follower::Cvode(o) => Some(o),
            Follower::Erk(_) => None,
        }
    }
}

/// How the leg is integrated: one CVODE instance for all states, or one per
/// cell group (Decision D12), each with its own options.
// Built once per run and passed by reference: its size does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Integration {
    Monolithic(Options),
    Partitioned(PartitionOptions),
}

impl Integration {
    pub fn is_partitioned(&self) -> bool {
        matches!(self, Integration::Partitioned(_))
    }

    /// The options a setup's tolerances are shown by: the one instance's,
    /// or the partitioned motoneurons' (the common ones; the network runs
    /// at 1/100 of their tolerances); with explicit Runge–Kutta followers,
    /// the first CVODE follower's, else the network's.
    pub fn common_options(&self) -> &Options {
        match self {
            Integration::Monolithic(o) => o,
            Integration::Partitioned(p) => p
                .motoneurons
                .cvode()
                .or(p.joints.cvode())
                .unwrap_or(&p.network),
        }
    }

    /// The common tolerances (rtol, atol) a setup is shown by: those of
    /// [`Self::common_options`], except that with the motoneurons on
    /// ERKStep the joints' are taken whichever integrator they run on.
    pub fn common_tolerances(&self) -> (f64, &crate::cvode::AbsTol) {
        match self {
            Integration::Partitioned(p) if p.motoneurons.cvode().is_none() => match &p.joints {
                Follower::Cvode(o) => (o.rtol, &o.atol),
                Follower::Erk(e) => (e.rtol, &e.atol),
            },
            _ => {
                let o = self.common_options();
                (o.rtol, &o.atol)
            }
        }
    }

    /// How the leg is integrated, in words (run.json and REPORT.md).
    pub fn describe(&self) -> &'static str {
        if self.is_partitioned() {
            "partitioned (one instance for the 14 other cells, one per motoneuron, one per joint)"
        } else {
            "monolithic (one CVODE instance for all states)"
        }
    }
}

/// How spike onsets are found (Decision D2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnsetDetection {
    /// Upward threshold crossings located by CVODE's root finding.
    Roots,
    /// The paper's scheme: an onset is recognised at the first output step
    /// at which V is above threshold and was below it one step before, and
    /// is dated to that output step.
    OutputSteps,
}

/// Run settings besides the scenario.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub t_end: f64,
    /// Output step [ms].
    pub dt: f64,
    pub onsets: OnsetDetection,
    pub integration: Integration,
    /// Keep every spike and trigger switch in the [`Outcome`]. Without it
    /// the spikes are only handed to the sink (in [`Sample::new_spikes`]) and
    /// the trigger switches only counted, so memory stays flat over long runs.
    pub keep_events: bool,
    /// Measure the time spent in the right-hand side and root functions
    /// ([`Outcome::timing`]); off, those two figures stay zero.
    pub profile: bool,
}

impl RunConfig {
    /// A run to `t_end` [ms] integrated as `integration`: output every
    /// 0.5 ms, onsets by root finding, every event kept, no profiling.
    /// Struct update syntax changes the rest.
    pub fn new(t_end: f64, integration: Integration) -> Self {
        RunConfig {
            t_end,
            dt: 0.5,
            onsets: OnsetDetection::Roots,
            integration,
            keep_events: true,
            profile: false,
        }
    }
}
