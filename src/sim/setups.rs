//! The solver setups runs start from (closed-loop runs, the reference,
//! the paper's legacy setup) and per-kind absolute tolerances. A
//! `sim::request::SolverRequest` (the CLI's flags, Python's arguments)
//! changes them; tests and library users take them from here.

use std::collections::BTreeMap;

use crate::cvode::{AbsTol, ErkOptions, LinearSolverKind, Method, Options};
use crate::sim::config::{Follower, Integration, PartitionOptions};

/// Absolute tolerances per kind of state, by the unit the state carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KindTolerances {
    /// Membrane voltages \[mV\].
    pub mv: f64,
    /// Gating variables \[1\].
    pub gate: f64,
    /// Joint angles \[rad\].
    pub rad: f64,
    /// Angular velocities [rad/s].
    pub rad_s: f64,
}

impl KindTolerances {
    pub fn by_unit(&self) -> AbsTol {
        AbsTol::ByUnit(BTreeMap::from([
            ("mV".into(), self.mv),
            ("1".into(), self.gate),
            ("rad".into(), self.rad),
            ("rad/s".into(), self.rad_s),
        ]))
    }
}

/// The iteration a setup asks for; Newton's linear solver is chosen beside
/// it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Iteration {
    Newton,
    FixedPoint,
}

/// A command's solver defaults.
#[derive(Debug, Clone, Copy)]
pub struct SolverDefaults {
    pub method: Method,
    /// The nonlinear solver when --nonlinear is not given, by method.
    pub nonlinear: fn(Method) -> Iteration,
    pub linear_solver: LinearSolverKind,
    pub rtol: f64,
    /// Per kind of state, or one value for all (`None` in `per_kind`).
    pub atol: f64,
    pub per_kind: Option<KindTolerances>,
    /// One CVODE instance per cell group instead of one for all.
    pub partitioned: bool,
    /// Partitioned: the motoneurons and the joints on ARKODE's explicit
    /// Runge–Kutta stepper ([`followers_on_erk`]) unless a CVODE method,
    /// iteration or linear solver is asked for, which then applies to every
    /// instance.
    pub explicit_followers: bool,
}

/// The order of the explicit Runge–Kutta followers (Cash–Karp).
pub const FOLLOWER_ERK_ORDER: u32 = 5;
/// The motoneurons' tolerances on ERKStep, as a multiple of the common ones.
/// A spike resets a motoneuron's error, and an order-5 step at 30 times the
/// common tolerances still dates the onsets within 2 µs of the reference on
/// all four scenarios (docs/performance.md), at a quarter of the steps.
pub const MOTONEURON_ERK_FACTOR: f64 = 30.0;
/// The loosest relative tolerance the motoneurons get on ERKStep: at rtol
/// 1e-3 (and atol scaled alike) explicit steps across spikes turn
/// non-finite within 2 s of forward walking and must be taken again (the
/// restarts of sim/partitioned/follow.rs); at 1e-4 they run without
/// (measured at common rtol 1e-4 to 1e-2).
pub const MOTONEURON_ERK_RTOL_MAX: f64 = 1e-4;

/// The run default's followers: each motoneuron on ERKStep of order
/// [`FOLLOWER_ERK_ORDER`] at [`MOTONEURON_ERK_FACTOR`] times `base`'s
/// tolerances, or at rtol [`MOTONEURON_ERK_RTOL_MAX`] if that is tighter
/// (the absolute tolerances scaled by the same factor); each joint on
/// ERKStep at `base`'s.
pub fn followers_on_erk(p: &mut PartitionOptions, base: &Options) {
    let factor = MOTONEURON_ERK_FACTOR.min(MOTONEURON_ERK_RTOL_MAX / base.rtol);
    p.motoneurons = Follower::erk(FOLLOWER_ERK_ORDER, &base.scaled(factor));
    p.joints = Follower::erk(FOLLOWER_ERK_ORDER, base);
}

/// Closed-loop runs (run, replicate, phases, bench): the fastest setup that
/// meets the accuracy bar on all four scenarios (docs/performance.md,
/// "Choosing a solver"): partitioned, the network on CVODE Adams + fixed
/// point at 1/100 of rtol 1e-7 with per-kind atol, the motoneurons and the
/// joints on ERKStep ([`followers_on_erk`]).
pub const RUN_DEFAULTS: SolverDefaults = SolverDefaults {
    method: Method::Adams,
    nonlinear: fixed_point_with_adams,
    linear_solver: LinearSolverKind::Klu,
    rtol: 1e-7,
    atol: 1e-7,
    per_kind: Some(KindTolerances {
        mv: 1e-6,
        gate: 1e-8,
        rad: 1e-7,
        rad_s: 1e-6,
    }),
    partitioned: true,
    explicit_followers: true,
};

/// The best monolithic setup (one CVODE instance): the run default's
/// settings without the partitioning.
pub const MONOLITHIC_RUN: SolverDefaults = SolverDefaults {
    partitioned: false,
    ..RUN_DEFAULTS
};

/// The reference setup: BDF, Newton, dense solver with CVODE's own
/// difference-quotient Jacobian, one tolerance for all states (sweeps; the
/// golden files are this setup at 1e-9 / 1e-10).
pub const REFERENCE_DEFAULTS: SolverDefaults = SolverDefaults {
    method: Method::Bdf,
    nonlinear: always_newton,
    linear_solver: LinearSolverKind::Dense,
    rtol: 1e-10,
    atol: 1e-12,
    per_kind: None,
    partitioned: false,
    explicit_followers: false,
};

/// Adams with fixed-point iteration, BDF with Newton: each method with the
/// iteration that suits the problems it is for.
pub(super) fn fixed_point_with_adams(method: Method) -> Iteration {
    match method {
        Method::Adams => Iteration::FixedPoint,
        Method::Bdf => Iteration::Newton,
    }
}

pub(super) fn always_newton(_: Method) -> Iteration {
    Iteration::Newton
}

/// The setup closed-loop runs had before the solver choice (speed-ups are
/// quoted against it): BDF + Newton + dense, rtol = atol = 1e-7.
pub const LEGACY_RUN: SolverDefaults = SolverDefaults {
    rtol: 1e-7,
    atol: 1e-7,
    ..REFERENCE_DEFAULTS
};

/// How the leg was integrated, as run.json records it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegrationKind {
    /// One CVODE instance for all states.
    Monolithic,
    /// One instance for the 14 other cells, one per motoneuron, one per
    /// joint, coupled exactly at events (Decision D12).
    Partitioned,
}

/// One kind of instance as it ran: its options in full (under `options`
/// for CVODE, `erk` for ARKODE's explicit Runge–Kutta stepper), the
/// method's largest order, and its KiSAO terms.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InstanceRecord {
    /// "leg" (monolithic), or "network", "motoneurons", "joints".
    pub kind: String,
    /// How many instances of this kind ran.
    pub count: usize,
    /// The setup in words ("Adams-Moulton, fixed-point iteration").
    pub setup: String,
    #[serde(flatten)]
    pub solver: InstanceSolver,
    /// The method's largest order (CVODE's default, not lowered; an
    /// explicit Runge–Kutta method's order).
    pub max_order: u32,
    pub kisao: crate::solver_record::Kisao,
}

/// Which integrator an instance kind ran on, with its options.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InstanceSolver {
    /// CVODE.
    #[serde(rename = "options")]
    Cvode(Options),
    /// ARKODE's ERKStep.
    Erk(ErkOptions),
}

/// The solver block of run.json: exactly what ran, derived from the
/// options that ran, and read back by [`SolverRecord::setup`] to run the
/// same setup again.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolverRecord {
    pub integration: IntegrationKind,
    /// Partitioned only: how far the network runs ahead \[ms\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_ms: Option<f64>,
    /// Partitioned only: the joints restart at their muscles' onsets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restart_joints_at_onsets: Option<bool>,
    pub instances: Vec<InstanceRecord>,
}

impl SolverRecord {
    /// The record of a run of a leg with `joints` integrated as
    /// `integration`: a partitioned run has one instance per motoneuron and
    /// one per joint of that leg.
    pub fn of(integration: &Integration, joints: &[crate::model::joint::Joint]) -> SolverRecord {
        let motoneurons = crate::model::joint::motoneurons(joints).len();
        let instance = |kind: &str, count: usize, o: &Options| InstanceRecord {
            kind: kind.into(),
            count,
            setup: o.describe(),
            solver: InstanceSolver::Cvode(o.clone()),
            max_order: o.max_order(),
            kisao: crate::solver_record::Kisao::of(o),
        };
        let follower = |kind: &str, count: usize, f: &Follower| match f {
            Follower::Cvode(o) => instance(kind, count, o),
            Follower::Erk(e) => InstanceRecord {
                kind: kind.into(),
                count,
                setup: e.describe(),
                solver: InstanceSolver::Erk(e.clone()),
                max_order: e.order,
                kisao: crate::solver_record::Kisao::of_erk(e),
            },
        };
        match integration {
            Integration::Monolithic(options) => SolverRecord {
                integration: IntegrationKind::Monolithic,
                lead_ms: None,
                restart_joints_at_onsets: None,
                instances: vec![instance("leg", 1, options)],
            },
            Integration::Partitioned(p) => SolverRecord {
                integration: IntegrationKind::Partitioned,
                lead_ms: Some(p.lead_ms),
                restart_joints_at_onsets: Some(p.restart_joints_at_onsets),
                instances: vec![
                    instance("network", 1, &p.network),
                    follower("motoneurons", motoneurons, &p.motoneurons),
                    follower("joints", joints.len(), &p.joints),
                ],
            },
        }
    }

    /// How the run was integrated, to integrate it so again.
    pub fn setup(&self) -> Result<Integration, String> {
        let find = |kind: &str| {
            self.instances
                .iter()
                .find(|i| i.kind == kind)
                .map(|i| match &i.solver {
                    InstanceSolver::Cvode(o) => Follower::Cvode(o.clone()),
                    InstanceSolver::Erk(e) => Follower::Erk(e.clone()),
                })
                .ok_or_else(|| format!("solver.instances: no instance of kind \"{kind}\""))
        };
        let cvode = |kind: &str| match find(kind)? {
            Follower::Cvode(o) => Ok(o),
            Follower::Erk(_) => Err(format!(
                "solver.instances: the {kind} instance must be CVODE (it has `erk`)"
            )),
        };
        let integration = match self.integration {
            IntegrationKind::Monolithic => Integration::Monolithic(cvode("leg")?),
            IntegrationKind::Partitioned => Integration::Partitioned(PartitionOptions {
                network: cvode("network")?,
                motoneurons: find("motoneurons")?,
                joints: find("joints")?,
                lead_ms: self
                    .lead_ms
                    .ok_or("solver.lead_ms: missing for a partitioned run")?,
                restart_joints_at_onsets: self
                    .restart_joints_at_onsets
                    .ok_or("solver.restart_joints_at_onsets: missing for a partitioned run")?,
            }),
        };
        // The record's numbers pass the same rules as flags do.
        integration
            .check()
            .map_err(|e| match e.what.split_once('.') {
                Some((kind, field)) => {
                    format!(
                        "solver.instances, the {kind} instance's {field}: {}",
                        e.rule
                    )
                }
                None => format!("solver.{}: {}", e.what, e.rule),
            })?;
        Ok(integration)
    }
}
