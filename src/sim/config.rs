//! What a closed-loop run is asked to do: how the leg is integrated, how
//! onsets are found, what the run keeps.

use crate::cvode::{AbsTol, ErkOptions, Nonlinear, Options};

/// How far the network runs ahead by default \[ms\] (README: 2–20 ms cost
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
    /// \[ms\]: longer leads mean fewer forced stops for the followers, and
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
    /// Output step \[ms\].
    pub dt: f64,
    pub onsets: OnsetDetection,
    pub integration: Integration,
    /// Keep every spike and trigger switch in the [`crate::sim::outcome::Outcome`]. Without it
    /// the spikes are only handed to the sink (in [`crate::sim::outcome::Sample::new_spikes`]) and
    /// the trigger switches only counted, so memory stays flat over long runs.
    pub keep_events: bool,
    /// Measure the time spent in the right-hand side and root functions
    /// ([`crate::sim::outcome::Outcome::timing`]); off, those two figures stay zero.
    pub profile: bool,
}

impl RunConfig {
    /// A run to `t_end` \[ms\] integrated as `integration`: output every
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

/// The shortest lead accepted \[ms\]. The event loop takes two times within
/// 1e-9 of the larger as equal; at the longest run (1e7 ms) that is 0.01
/// ms, so a lead must be well above it to move time on.
pub const MIN_LEAD_MS: f64 = 0.1;
/// The longest lead accepted \[ms\]: a lead past the next event is cut there
/// anyway, and a longer one only keeps more of the network's steps.
pub const MAX_LEAD_MS: f64 = 1000.0;
/// The smallest relative tolerance a run takes: below it CVODE's error test
/// compares rounding (f64's unit roundoff is 1.1e-16) and fails late.
pub const MIN_RTOL: f64 = 1e-15;

/// Why a setup cannot run: `what` names the part (`lead_ms`,
/// `network.rtol`), `rule` the rule broken with the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what}: {rule}")]
pub struct SetupRuleError {
    pub what: String,
    pub rule: String,
}

/// The units whose absolute tolerances each kind of instance needs.
fn units_of(kind: &str) -> &'static [&'static str] {
    match kind {
        "network" | "motoneurons" => &["mV", "1"],
        "joints" => &["rad", "rad/s"],
        _ => &["mV", "1", "rad", "rad/s"],
    }
}

/// The rule a run's relative tolerance breaks, if any: it must lie in
/// [MIN_RTOL, 1) (below, CVODE's error test compares rounding; at 1, a
/// relative error of 100 % controls nothing).
pub fn rtol_rule(rtol: f64) -> Option<String> {
    let num = crate::numbers::num;
    (!(rtol.is_finite() && (MIN_RTOL..1.0).contains(&rtol)))
        .then(|| format!("must lie in [{}, 1), got {}", num(MIN_RTOL), num(rtol)))
}

/// A tolerance pair against the rules of a run: `rtol` in [MIN_RTOL, 1),
/// every absolute tolerance finite and > 0 (a gating one < 1) and one for
/// every unit `kind` has.
fn check_tolerances(kind: &str, rtol: f64, atol: &AbsTol) -> Result<(), SetupRuleError> {
    let num = crate::numbers::num;
    let bad = |field: &str, rule: String| SetupRuleError {
        what: if kind.is_empty() {
            field.to_string()
        } else {
            format!("{kind}.{field}")
        },
        rule,
    };
    if let Some(rule) = rtol_rule(rtol) {
        return Err(bad("rtol", rule));
    }
    let ok = |a: f64| a.is_finite() && a > 0.0;
    match atol {
        AbsTol::Scalar(a) if !ok(*a) || *a >= 1.0 => Err(bad(
            "atol",
            format!("must be finite, > 0 and < 1, got {}", num(*a)),
        )),
        AbsTol::PerComponent(v) => match v.iter().position(|&a| !ok(a)) {
            Some(i) => Err(bad(
                &format!("atol[{i}]"),
                format!("must be finite and > 0, got {}", num(v[i])),
            )),
            None => Ok(()),
        },
        AbsTol::ByUnit(map) => {
            for unit in units_of(kind) {
                match map.get(*unit) {
                    None => {
                        return Err(bad("atol", format!("has no value for the unit \"{unit}\"")))
                    }
                    Some(&a) if !ok(a) || (*unit == "1" && a >= 1.0) => {
                        return Err(bad(
                            &format!("atol.{unit}"),
                            format!(
                                "must be finite and > 0{}, got {}",
                                if *unit == "1" { " and < 1" } else { "" },
                                num(a)
                            ),
                        ))
                    }
                    Some(_) => {}
                }
            }
            Ok(())
        }
        AbsTol::Scalar(_) => Ok(()),
    }
}

/// One relative and one absolute tolerance for every state, against the
/// rules of a run (as a SED-ML time course asks for them): the same rules
/// as `--rtol` and `--atol` meet.
pub fn check_scalar_tolerances(rtol: f64, atol: f64) -> Result<(), SetupRuleError> {
    check_tolerances("", rtol, &AbsTol::Scalar(atol))
}

fn check_options(kind: &str, o: &Options) -> Result<(), SetupRuleError> {
    check_tolerances(kind, o.rtol, &o.atol)?;
    if o.max_steps <= 0 {
        return Err(SetupRuleError {
            what: format!("{kind}.max_steps"),
            rule: format!("must be > 0, got {}", o.max_steps),
        });
    }
    Ok(())
}

fn check_follower(kind: &str, f: &Follower) -> Result<(), SetupRuleError> {
    match f {
        Follower::Cvode(o) => check_options(kind, o),
        Follower::Erk(e) => {
            check_tolerances(kind, e.rtol, &e.atol)?;
            if !crate::cvode::ERK_ORDERS.contains(&e.order) {
                return Err(SetupRuleError {
                    what: format!("{kind}.order"),
                    rule: format!("must be 2, 3, 4, 5, 6 or 8, got {}", e.order),
                });
            }
            if e.max_steps == 0 || e.max_steps > i64::MAX as u64 {
                return Err(SetupRuleError {
                    what: format!("{kind}.max_steps"),
                    rule: format!("must be at least 1, got {}", e.max_steps),
                });
            }
            Ok(())
        }
    }
}

impl Integration {
    /// Every instance's setup against the rules of a run, before any work:
    /// the one check a setup passes whether it came from flags, from
    /// `--instance`, from a run.json's `solver` block or from Python.
    pub fn check(&self) -> Result<(), SetupRuleError> {
        match self {
            Integration::Monolithic(o) => check_options("leg", o),
            Integration::Partitioned(p) => {
                if !(p.lead_ms.is_finite() && (MIN_LEAD_MS..=MAX_LEAD_MS).contains(&p.lead_ms)) {
                    return Err(SetupRuleError {
                        what: "lead_ms".into(),
                        rule: format!(
                            "must lie in [{}, {}] ms, got {}",
                            crate::numbers::num(MIN_LEAD_MS),
                            crate::numbers::num(MAX_LEAD_MS),
                            crate::numbers::num(p.lead_ms)
                        ),
                    });
                }
                check_options("network", &p.network)?;
                check_follower("motoneurons", &p.motoneurons)?;
                check_follower("joints", &p.joints)
            }
        }
    }
}
