//! Neuron kinds as descriptors: each kind declares its states and its
//! parameters (name, unit, allowed range, default) and computes its own
//! currents, gate rates, resting state and local Jacobian. The network code
//! knows nothing kind-specific: it loops over cells and asks their kind.
//!
//! The paper's three types live in one file each ([`nap`] for types A and
//! B, [`motoneuron`] for type C) and are listed once in
//! [`Registry::standard`]. Adding a kind means writing one such file and one
//! registry line; a kind can also be registered at run time
//! ([`Registry::with`]), which is how the tests add a kind of their own.
//!
//! This module sits below `model`: the model file's parameters are checked
//! against these tables when the network is lowered.

pub mod channels;
pub mod motoneuron;
pub mod nap;
mod registry;

pub use registry::Registry;

/// The range a number must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Finite, any sign (reversal potentials, midpoints).
    Any,
    /// ≥ 0 (conductances).
    NonNegative,
    /// > 0 (capacitances, slopes, time constants, rate factors).
    Positive,
}

impl Range {
    /// Whether `v` is finite and lies in the range.
    pub fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Any => true,
                Range::NonNegative => v >= 0.0,
                Range::Positive => v > 0.0,
            }
    }

    /// The rule as error messages state it.
    pub fn rule(self) -> &'static str {
        match self {
            Range::Any => "must be finite",
            Range::NonNegative => "must be >= 0",
            Range::Positive => "must be > 0",
        }
    }
}

/// One named number of a kind: a state variable or a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    pub name: &'static str,
    pub unit: &'static str,
    pub range: Range,
    /// Used when neither the neuron nor its kind's entry in `neuron_types`
    /// gives the parameter. The paper's kinds have none: the model file
    /// states every number, with its provenance.
    pub default: Option<f64>,
}

impl Field {
    /// A field without a default.
    pub const fn new(name: &'static str, unit: &'static str, range: Range) -> Field {
        Field {
            name,
            unit,
            range,
            default: None,
        }
    }
}

/// A neuron kind. Parameters arrive as a slice in the order of
/// [`Kind::parameters`]; states as a slice in the order of [`Kind::states`],
/// the membrane voltage V \[mV\] first. Time is in ms.
pub trait Kind: Sync + 'static {
    /// The name model files use for it (`neurons[i].kind`, `neuron_types`).
    fn name(&self) -> &'static str;

    /// The state variables, V first.
    fn states(&self) -> &'static [Field];

    /// The parameters; the first is the membrane capacitance C \[pF\].
    fn parameters(&self) -> &'static [Field];

    /// Whether the kind fires action potentials. Spiking cells have no
    /// graded synapses onto other cells (Decision D9); their spikes drive
    /// the muscles.
    fn spiking(&self) -> bool;

    /// The cell's own currents and gates: writes −ΣI of its intrinsic
    /// currents \[pA\] into `dy[0]` and the gates' rates [1/ms] after it.
    fn currents(&self, p: &[f64], y: &[f64], dy: &mut [f64]);

    /// ∂(currents)/∂y: calls `add(row, col, value)` for the entries of the
    /// cell's own block, with `dy[0]` already divided by C (so the entries
    /// are those of dV/dt), rows and columns local to the cell. The pattern
    /// allowed: V's row and column in full, and each gate's diagonal.
    fn jacobian(&self, p: &[f64], y: &[f64], add: &mut dyn FnMut(usize, usize, f64));

    /// The resting start: V at the leak reversal, every gate at its steady
    /// state there. Writes the states into `y`.
    fn rest(&self, p: &[f64], y: &mut [f64]);

    /// The kind's equations as expression trees over its own states and
    /// parameters ([`crate::expr::Var::State`], [`crate::expr::Var::Param`]),
    /// for the exporters. `None`: the kind cannot be exported.
    fn expressions(&self) -> Option<Expressions> {
        None
    }

    /// Membrane capacitance \[pF\]: the first parameter.
    fn capacitance(&self, p: &[f64]) -> f64 {
        p[0]
    }
}

/// A kind's equations as [`Kind::currents`] and [`Kind::rest`] compute them.
#[derive(Debug, Clone, PartialEq)]
pub struct Expressions {
    /// −ΣI of the intrinsic currents \[pA\] (`dy[0]` of [`Kind::currents`]).
    pub current: crate::expr::Expr,
    /// The gates' rates [1/ms], in state order after V.
    pub rates: Vec<crate::expr::Expr>,
    /// The resting state, V first ([`Kind::rest`]).
    pub rest: Vec<crate::expr::Expr>,
}

/// A registered kind, compared and printed by name.
#[derive(Clone, Copy)]
pub struct KindRef(pub &'static dyn Kind);

impl std::ops::Deref for KindRef {
    type Target = dyn Kind;
    fn deref(&self) -> &Self::Target {
        self.0
    }
}

impl PartialEq for KindRef {
    fn eq(&self, other: &Self) -> bool {
        self.0.name() == other.0.name()
    }
}

impl std::fmt::Debug for KindRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0.name())
    }
}

/// The index of parameter `name` in `kind`'s table (for setting up, not
/// for the right-hand side).
pub fn parameter_index(kind: &dyn Kind, name: &str) -> Option<usize> {
    kind.parameters().iter().position(|f| f.name == name)
}
