//! A [`SolverRequest`] resolved against a command's defaults.

use super::instance::InstanceSetup;
use super::{
    bad, parse_instance, positive, AbsTol, Field, Flags, Integration, Iteration, JacobianSource,
    KindTolerances, Linear, LinearSolverKind, Method, Naming, Nonlinear, Options, PartitionOptions,
    SetupError, SolverDefaults, SolverRequest,
};
use crate::sim::config::Follower;
use crate::sim::setups::followers_on_erk;

impl SolverRequest {
    /// The options: each choice made, else `defaults`'.
    pub fn options(
        &self,
        defaults: &SolverDefaults,
        naming: &dyn Naming,
    ) -> Result<Options, SetupError> {
        let rtol = positive(naming, Field::Rtol, self.rtol.unwrap_or(defaults.rtol))?;
        if let Some(rule) = crate::sim::config::rtol_rule(rtol) {
            return Err(bad(naming, Field::Rtol, rule));
        }
        if self.max_steps <= 0 {
            return Err(bad(
                naming,
                Field::MaxSteps,
                format!("must be > 0, got {}", self.max_steps),
            ));
        }
        let atol = self.atol_for(defaults, naming)?;
        let method = self.method.unwrap_or(defaults.method);
        let nonlinear = match self.iteration_for(defaults, method, naming)? {
            Iteration::FixedPoint => Nonlinear::FixedPoint {
                anderson: self.anderson,
            },
            Iteration::Newton => Nonlinear::Newton(self.linear_for(defaults, naming)?),
        };
        Ok(Options {
            method,
            rtol,
            atol,
            max_steps: self.max_steps,
            nonlinear,
            ..Options::default()
        })
    }

    /// Newton iteration's linear solver: the one named, else the
    /// defaults'; with the Jacobian named, else the one it works best with.
    fn linear_for(
        &self,
        defaults: &SolverDefaults,
        naming: &dyn Naming,
    ) -> Result<Linear, SetupError> {
        let kind = self.linear_solver.unwrap_or(defaults.linear_solver);
        let jacobian = self.jacobian.unwrap_or(match kind {
            LinearSolverKind::Klu => JacobianSource::Analytic,
            LinearSolverKind::Dense | LinearSolverKind::Band | LinearSolverKind::Diagonal => {
                JacobianSource::FiniteDifference
            }
        });
        Linear::of(kind, jacobian).ok_or_else(|| {
            bad(
                naming,
                Field::Jacobian,
                format!(
                    "finite-difference needs {} (KLU works on the analytic Jacobian's pattern)",
                    naming.choice(Field::LinearSolver, "dense")
                ),
            )
        })
    }

    /// How the leg is integrated: monolithic with [`Self::options`], or
    /// partitioned with those options for every kind of instance and
    /// `instance` overriding one kind.
    pub fn integration(
        &self,
        defaults: &SolverDefaults,
        naming: &dyn Naming,
    ) -> Result<Integration, SetupError> {
        if !self.partitioned.unwrap_or(defaults.partitioned) {
            if let Some(i) = self.instance.first() {
                return Err(SetupError {
                    field: Field::Instance,
                    message: format!(
                        "{}: applies to {} only",
                        naming.choice(Field::Instance, i),
                        naming.choice(Field::Solver, "partitioned")
                    ),
                });
            }
            return Ok(Integration::Monolithic(self.options(defaults, naming)?));
        }
        let base = self.options(defaults, naming)?;
        let mut p = PartitionOptions::from_base(&base);
        if defaults.explicit_followers && !self.chooses_cvode_setup() {
            followers_on_erk(&mut p, &base);
        }
        p.lead_ms = self.lead_ms;
        p.restart_joints_at_onsets = self.joint_restart;
        let mut given: Vec<&str> = Vec::new();
        for spec in &self.instance {
            let (kind, setup, factor) = parse_instance(spec, self.anderson, naming)?;
            // A second setup for one kind would take the last in silence.
            if given.contains(&kind) {
                return Err(SetupError {
                    field: Field::Instance,
                    message: format!(
                        "{}: a second setup for the {kind}; give each kind once",
                        naming.choice(Field::Instance, spec)
                    ),
                });
            }
            given.push(kind);
            // A kind's tolerances: the common ones scaled by FACTOR, else
            // the kind's defaults (the network at 1/100 of the common ones,
            // motoneurons on ERKStep at 30 times them).
            let tolerances = match (factor, kind) {
                (Some(f), _) => base.scaled(f),
                (None, "network") => p.network.clone(),
                (None, "motoneurons") => p.motoneurons.tolerances(&base),
                (None, _) => p.joints.tolerances(&base),
            };
            let (method, nonlinear) = match setup {
                InstanceSetup::Cvode { method, nonlinear } => (method, nonlinear),
                InstanceSetup::Erk { order } => {
                    let erk = Follower::erk(order, &tolerances);
                    match kind {
                        "motoneurons" => p.motoneurons = erk,
                        _ => p.joints = erk,
                    }
                    continue;
                }
            };
            let options = Options {
                method,
                nonlinear,
                ..tolerances
            };
            match kind {
                "network" => p.network = options,
                "motoneurons" => p.motoneurons = Follower::Cvode(options),
                _ => p.joints = Follower::Cvode(options),
            }
        }
        let integration = Integration::Partitioned(p);
        integration
            .check()
            .map_err(|e| self.rule_named(e, naming))?;
        Ok(integration)
    }

    /// A setup rule broken, named by the choice that made it: `--lead-ms`,
    /// or the `--instance` spec of that kind (whose `@FACTOR` scaled the
    /// tolerances), or else the tolerance itself.
    fn rule_named(&self, e: crate::sim::config::SetupRuleError, naming: &dyn Naming) -> SetupError {
        if e.what == "lead_ms" {
            return bad(naming, Field::LeadMs, e.rule);
        }
        let kind = e.what.split('.').next().unwrap_or_default();
        match self
            .instance
            .iter()
            .find(|s| s.split('=').next() == Some(kind))
        {
            Some(spec) => SetupError {
                field: Field::Instance,
                message: format!("{}: gives {e}", naming.choice(Field::Instance, spec)),
            },
            // The partitioned network runs at 1/100 of the common
            // tolerances: say so, and that the common one is to be raised.
            None => SetupError {
                field: Field::Rtol,
                message: format!(
                    "{}: the {kind} instance runs at {} with it, and {e}; raise {}",
                    naming.field(Field::Rtol),
                    if kind == "network" {
                        "1/100 of it"
                    } else {
                        "a multiple of it"
                    },
                    naming.field(Field::Rtol)
                ),
            },
        }
    }

    /// Whether a CVODE method, iteration, Anderson depth, linear solver or
    /// Jacobian is named: it then applies to every instance.
    fn chooses_cvode_setup(&self) -> bool {
        self.method.is_some()
            || self.nonlinear.is_some()
            || self.anderson > 0
            || self.linear_solver.is_some()
            || self.jacobian.is_some()
    }

    /// The absolute tolerance: `atol` for every state, or per kind of state
    /// (`atol_mv` and the like), else the defaults'.
    fn atol_for(
        &self,
        defaults: &SolverDefaults,
        naming: &dyn Naming,
    ) -> Result<AbsTol, SetupError> {
        let kinds = [
            (Field::AtolMv, self.atol_mv),
            (Field::AtolGate, self.atol_gate),
            (Field::AtolRad, self.atol_rad),
            (Field::AtolRadS, self.atol_rad_s),
        ];
        let any_kind = kinds.iter().find(|(_, v)| v.is_some()).map(|(f, _)| *f);
        Ok(match (self.atol, defaults.per_kind) {
            (Some(a), _) => {
                if let Some(f) = any_kind {
                    return Err(bad(
                        naming,
                        Field::Atol,
                        format!(
                            "sets every state's tolerance and cannot be combined with {}",
                            naming.field(f)
                        ),
                    ));
                }
                let a = positive(naming, Field::Atol, a)?;
                if a >= 1.0 {
                    return Err(bad(naming, Field::Atol, format!(
                        "must be < 1 (it applies to the gating variables too, which lie in [0, 1]: a tolerance of 1 controls nothing there), got {}; loosen the voltages alone with {}",
                        crate::numbers::num(a),
                        naming.field(Field::AtolMv)
                    )));
                }
                AbsTol::Scalar(a)
            }
            (None, per_kind) if per_kind.is_some() || any_kind.is_some() => {
                let base = per_kind.unwrap_or(KindTolerances {
                    mv: defaults.atol,
                    gate: defaults.atol,
                    rad: defaults.atol,
                    rad_s: defaults.atol,
                });
                let mv = positive(naming, Field::AtolMv, self.atol_mv.unwrap_or(base.mv))?;
                let gate = positive(naming, Field::AtolGate, self.atol_gate.unwrap_or(base.gate))?;
                if gate >= 1.0 {
                    return Err(bad(
                        naming,
                        Field::AtolGate,
                        format!(
                            "must be < 1 (the gating variables lie in [0, 1]), got {}",
                            crate::numbers::num(gate)
                        ),
                    ));
                }
                KindTolerances {
                    mv,
                    gate,
                    rad: positive(naming, Field::AtolRad, self.atol_rad.unwrap_or(base.rad))?,
                    rad_s: positive(
                        naming,
                        Field::AtolRadS,
                        self.atol_rad_s.unwrap_or(base.rad_s),
                    )?,
                }
                .by_unit()
            }
            (None, _) => AbsTol::Scalar(positive(naming, Field::Atol, defaults.atol)?),
        })
    }

    /// The nonlinear iteration: `nonlinear`, else Newton when a linear
    /// solver or Jacobian is named, else the defaults' for `method`;
    /// `anderson` and the linear-solver choices checked against it.
    fn iteration_for(
        &self,
        defaults: &SolverDefaults,
        method: Method,
        naming: &dyn Naming,
    ) -> Result<Iteration, SetupError> {
        let nonlinear = match self.nonlinear {
            Some(i) => i,
            // A linear solver named on its own asks for Newton iteration.
            None if self.linear_solver.is_some() || self.jacobian.is_some() => Iteration::Newton,
            None => (defaults.nonlinear)(method),
        };
        if nonlinear == Iteration::Newton && self.anderson > 0 {
            return Err(bad(
                naming,
                Field::Anderson,
                format!(
                    "applies to {} only, got {} with Newton iteration",
                    naming.choice(Field::Nonlinear, "fixed-point"),
                    self.anderson
                ),
            ));
        }
        if nonlinear == Iteration::FixedPoint
            && (self.linear_solver.is_some() || self.jacobian.is_some())
        {
            let f = if self.linear_solver.is_some() {
                Field::LinearSolver
            } else {
                Field::Jacobian
            };
            return Err(bad(
                naming,
                f,
                format!(
                "fixed-point iteration uses no linear solver or Jacobian; drop the {} or use {}",
                naming.noun(),
                naming.choice(Field::Nonlinear, "newton")
            ),
            ));
        }
        Ok(nonlinear)
    }
}

/// The setups of `sim::setups`, resolved as a request with no choice made
/// (so a setup means the same from a test as from the CLI).
impl SolverDefaults {
    /// These defaults as options.
    pub fn options(&self) -> Options {
        SolverRequest::default()
            .options(self, &Flags)
            .expect("the built-in defaults are valid")
    }

    /// How these defaults integrate the leg.
    pub fn integration(&self) -> Integration {
        SolverRequest::default()
            .integration(self, &Flags)
            .expect("the built-in defaults are valid")
    }
}
