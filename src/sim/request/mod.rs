//! A solver setup as asked for, in the faces' terms but free of them: every
//! choice a user may make (the CLI's solver flags, the Python arguments),
//! resolved against a command's [`SolverDefaults`] into CVODE options and,
//! for the partitioned solver, one setup per kind of instance. An error
//! names the choice it is about as the face spells it ([`Naming`]): `--rtol`
//! on the command line, `rtol` in Python.

mod instance;

use std::fmt;

use crate::cvode::{AbsTol, JacobianSource, Linear, LinearSolverKind, Method, Nonlinear, Options};
use crate::sim::config::{Integration, PartitionOptions, DEFAULT_LEAD_MS};
use crate::sim::setups::{Iteration, KindTolerances, SolverDefaults};

use instance::parse_instance;

/// One choice of a [`SolverRequest`], named as its field is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    Solver,
    Instance,
    LeadMs,
    Method,
    Nonlinear,
    Anderson,
    LinearSolver,
    Jacobian,
    Rtol,
    Atol,
    AtolMv,
    AtolGate,
    AtolRad,
    AtolRadS,
    MaxSteps,
}

impl Field {
    /// The field's name in snake case, as Python spells the argument.
    pub fn snake(self) -> &'static str {
        match self {
            Field::Solver => "solver",
            Field::Instance => "instance",
            Field::LeadMs => "lead_ms",
            Field::Method => "method",
            Field::Nonlinear => "nonlinear",
            Field::Anderson => "anderson",
            Field::LinearSolver => "linear_solver",
            Field::Jacobian => "jacobian",
            Field::Rtol => "rtol",
            Field::Atol => "atol",
            Field::AtolMv => "atol_mv",
            Field::AtolGate => "atol_gate",
            Field::AtolRad => "atol_rad",
            Field::AtolRadS => "atol_rad_s",
            Field::MaxSteps => "max_steps",
        }
    }
}

/// How a face spells a choice in its messages.
pub trait Naming {
    /// The choice itself: `--atol-mv` or `atol_mv`.
    fn field(&self, f: Field) -> String;
    /// The choice with a value: `--nonlinear newton` or `nonlinear="newton"`.
    fn choice(&self, f: Field, value: &str) -> String;
    /// What a choice is called: "flag" or "argument".
    fn noun(&self) -> &'static str;
}

/// The command line's spelling: `--atol-mv`, `--nonlinear newton`.
pub struct Flags;

impl Naming for Flags {
    fn field(&self, f: Field) -> String {
        format!("--{}", f.snake().replace('_', "-"))
    }
    fn choice(&self, f: Field, value: &str) -> String {
        format!("{} {value}", self.field(f))
    }
    fn noun(&self) -> &'static str {
        "flag"
    }
}

/// A request that cannot be resolved: the choice at fault and the rule it
/// breaks, in the face's words.
#[derive(Debug, Clone, PartialEq)]
pub struct SetupError {
    pub field: Field,
    pub message: String,
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for SetupError {}

/// Every solver choice; `None` (or the default) takes the command's.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverRequest {
    /// `Some(true)`: partitioned; `Some(false)`: monolithic.
    pub partitioned: Option<bool>,
    /// Per kind of instance: `KIND=METHOD+ITERATION[+LINEAR][@FACTOR]`.
    pub instance: Vec<String>,
    /// How far the network runs ahead of the cells that follow it \[ms\].
    pub lead_ms: f64,
    /// Restart the joints at their muscles' onsets (CVodeReInit).
    pub joint_restart: bool,
    pub method: Option<Method>,
    pub nonlinear: Option<Iteration>,
    /// Anderson acceleration depth of the fixed-point iteration.
    pub anderson: usize,
    pub linear_solver: Option<LinearSolverKind>,
    pub jacobian: Option<JacobianSource>,
    pub rtol: Option<f64>,
    /// One absolute tolerance for every state.
    pub atol: Option<f64>,
    /// Per kind of state \[mV\], \[1\], \[rad\], [rad/s].
    pub atol_mv: Option<f64>,
    pub atol_gate: Option<f64>,
    pub atol_rad: Option<f64>,
    pub atol_rad_s: Option<f64>,
    /// Most internal steps between two output times.
    pub max_steps: i64,
}

impl Default for SolverRequest {
    fn default() -> Self {
        SolverRequest {
            partitioned: None,
            instance: Vec::new(),
            lead_ms: DEFAULT_LEAD_MS,
            joint_restart: true,
            method: None,
            nonlinear: None,
            anderson: 0,
            linear_solver: None,
            jacobian: None,
            rtol: None,
            atol: None,
            atol_mv: None,
            atol_gate: None,
            atol_rad: None,
            atol_rad_s: None,
            max_steps: 100_000,
        }
    }
}

/// A finite, positive number, or an error naming its choice.
fn positive(naming: &dyn Naming, f: Field, value: f64) -> Result<f64, SetupError> {
    crate::numbers::positive(&naming.field(f), value)
        .map_err(|message| SetupError { field: f, message })
}

/// An error about `f`: "`f`: `rule`".
fn bad(naming: &dyn Naming, f: Field, rule: impl fmt::Display) -> SetupError {
    SetupError {
        field: f,
        message: format!("{}: {rule}", naming.field(f)),
    }
}

mod resolve;
