//! Joint mechanics as descriptors, as neuron kinds are ([`crate::neuron`]):
//! each declares its parameters (name, unit, allowed range) and computes,
//! for a joint driven by one antagonistic muscle pair, the two muscles'
//! lengths, the angular acceleration under their forces (Eq. 1), its partial
//! derivatives and the ratio of moduli that holds the joint still. The leg
//! loops over its joints and asks their mechanics; it knows nothing
//! joint-specific.
//!
//! The paper's two joints have one descriptor each: [`hinge`] for the
//! thoraco-coxal (PR) joint, whose muscles wrap by the cosine theorem
//! (Eqs. 9–11), and [`lever`] for the coxa-trochanteral (LD) joint, whose
//! muscle lengths are linear in the angle (Eqs. 12–17). Units follow the
//! paper: lengths mm, forces mN, moduli mN/mm², inertia g·mm², viscosity
//! mN/(mm/s), angles rad, angular velocities rad/s; Eqs. 11 and 17 are read
//! with time in seconds (Decision D4), and [`derivatives`] converts to the
//! model's milliseconds.
//!
//! This module sits on the ground floor: it knows no leg, no network and no
//! file format.

pub mod hinge;
pub mod lever;
pub mod two_arm;

pub use crate::neuron::{Field, Range};

/// Seconds per millisecond: the factor between d/dt\[s\] and d/dt\[ms\].
pub const S_PER_MS: f64 = 1e-3;

/// One muscle of a joint's pair at an instant: its elasticity modulus
/// [mN/mm²] and its rest length \[mm\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Muscle {
    pub k: f64,
    pub l_min: f64,
}

impl Muscle {
    /// A joint's two muscles with moduli `k` and rest lengths `l_min`, in
    /// the pair's order.
    #[inline]
    pub fn pair([k1, k2]: [f64; 2], [l1, l2]: [f64; 2]) -> [Muscle; 2] {
        [Muscle { k: k1, l_min: l1 }, Muscle { k: k2, l_min: l2 }]
    }
}

/// Eq. 1: the force \[mN\] of a muscle at length `l` \[mm\],
/// F = k (l − l_min)², zero while it is slack (shorter than l_min).
pub fn force(m: Muscle, l: f64) -> f64 {
    let stretch = (l - m.l_min).max(0.0);
    m.k * stretch * stretch
}

/// The mechanics of a joint with one antagonistic muscle pair. The pair's
/// first muscle is the one that pulls the angle down (the protractor, the
/// levator), the second the one that pulls it up.
pub trait Mechanics: Sync {
    /// The name model files and records use.
    fn name(&self) -> &'static str;

    /// The parameters, in the order `p` holds them.
    fn parameters(&self) -> &'static [Field];

    /// The two muscles' lengths \[mm\] at `angle` \[rad\].
    fn lengths(&self, p: &[f64], angle: f64) -> [f64; 2];

    /// The angular acceleration [rad/s²] at `angle` \[rad\] and `velocity`
    /// [rad/s], the moment of inertia scaled by `inertia_scale` (D4).
    fn acceleration(
        &self,
        p: &[f64],
        inertia_scale: f64,
        muscles: [Muscle; 2],
        angle: f64,
        velocity: f64,
    ) -> f64;

    /// ∂acceleration/∂angle [1/s²] and ∂acceleration/∂velocity [1/s], for
    /// the analytic Jacobian.
    fn partials(
        &self,
        p: &[f64],
        inertia_scale: f64,
        muscles: [Muscle; 2],
        angle: f64,
    ) -> (f64, f64);

    /// The ratio k₂/k₁ of the second muscle's modulus to the first's that
    /// makes `angle` a rest point, for rest lengths `l_min`.
    fn stationary_ratio(&self, p: &[f64], l_min: [f64; 2], angle: f64) -> f64;

    /// The muscles' lengths and the acceleration as expression trees, for
    /// the exports (SBML and, through it, NEURON), which write the same
    /// formulas [`Mechanics::lengths`] and [`Mechanics::acceleration`]
    /// compute. `None`: the exports refuse a joint with this mechanics.
    fn expressions(&self) -> Option<Expressions> {
        None
    }
}

/// A mechanics' equations as trees over its parameters (`Var::Param(i)`,
/// in its table's order) and the joint's inputs (`Var::State(i)`, indices
/// in [`input`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Expressions {
    /// The two muscles' lengths \[mm\], over the parameters and the angle.
    pub lengths: [crate::expr::Expr; 2],
    /// The angular acceleration [rad/s²], over the parameters and every
    /// input.
    pub acceleration: crate::expr::Expr,
}

/// The inputs a joint's [`Expressions`] read, as `Var::State` indices.
pub mod input {
    /// The angle \[rad\].
    pub const ANGLE: usize = 0;
    /// The angular velocity [rad/s].
    pub const VELOCITY: usize = 1;
    /// The two muscles' lengths \[mm\].
    pub const LENGTHS: [usize; 2] = [2, 3];
    /// The two muscles' forces \[mN\] (Eq. 1 at those lengths).
    pub const FORCES: [usize; 2] = [4, 5];
    /// The factor on the moment of inertia (Decision D4).
    pub const INERTIA_SCALE: usize = 6;
}

/// The parameters both of the paper's joints take: the lever arm r and the
/// distance d of the muscles' insertions \[mm\], the moment of inertia
/// [g·mm²] and the viscosity [mN/(mm/s)].
pub const GEOMETRY: [Field; 4] = [
    Field::new("r", "mm", Range::Positive),
    Field::new("d", "mm", Range::Positive),
    Field::new("inertia", "g*mm^2", Range::Positive),
    Field::new("b_v", "mN/(mm/s)", Range::Positive),
];

/// [`GEOMETRY`]'s values by name.
pub struct Geometry {
    pub r: f64,
    pub d: f64,
    pub inertia: f64,
    pub b_v: f64,
}

impl Geometry {
    /// The values of a parameter slice in [`GEOMETRY`]'s order.
    #[inline]
    pub fn of(p: &[f64]) -> Geometry {
        Geometry {
            r: p[0],
            d: p[1],
            inertia: p[2],
            b_v: p[3],
        }
    }
}

/// d(angle)/dt and d(velocity)/dt per millisecond, for a solver running in
/// ms.
pub fn derivatives(
    mechanics: &dyn Mechanics,
    p: &[f64],
    inertia_scale: f64,
    muscles: [Muscle; 2],
    angle: f64,
    velocity: f64,
) -> (f64, f64) {
    let acc = mechanics.acceleration(p, inertia_scale, muscles, angle, velocity);
    (velocity * S_PER_MS, acc * S_PER_MS)
}

/// A registered mechanics, compared and printed by name.
#[derive(Clone, Copy)]
pub struct MechanicsRef(pub &'static dyn Mechanics);

impl std::ops::Deref for MechanicsRef {
    type Target = dyn Mechanics;
    fn deref(&self) -> &Self::Target {
        self.0
    }
}

impl PartialEq for MechanicsRef {
    fn eq(&self, other: &Self) -> bool {
        self.0.name() == other.0.name()
    }
}

impl std::fmt::Debug for MechanicsRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0.name())
    }
}

/// The mechanics a model file's joints may name, as
/// [`crate::neuron::Registry`] holds the neuron kinds.
#[derive(Debug, Clone)]
pub struct Registry {
    mechanics: Vec<MechanicsRef>,
}

impl Registry {
    /// The paper's two, the hinge and the lever, and the two-arm hinge.
    pub fn standard() -> Registry {
        Registry {
            mechanics: vec![
                MechanicsRef(&hinge::HINGE),
                MechanicsRef(&lever::LEVER),
                MechanicsRef(&two_arm::TWO_ARM_HINGE),
            ],
        }
    }

    /// This registry and `mechanics` (which replaces one of the same name).
    pub fn with(mut self, mechanics: &'static dyn Mechanics) -> Registry {
        self.mechanics.retain(|m| m.name() != mechanics.name());
        self.mechanics.push(MechanicsRef(mechanics));
        self
    }

    pub fn find(&self, name: &str) -> Option<MechanicsRef> {
        self.mechanics.iter().copied().find(|m| m.name() == name)
    }

    /// The names, in registration order.
    pub fn names(&self) -> Vec<&'static str> {
        self.mechanics.iter().map(|m| m.name()).collect()
    }
}

impl Default for Registry {
    fn default() -> Registry {
        Registry::standard()
    }
}
