//! What the integrator integrates: a right-hand side and optional root functions.
//!
//! The problem never sees solver objects (as in SUNDIALS' own examples, where
//! `f` and `g` only read `y` and write their output).

pub use nalgebra_sparse::pattern::SparsityPattern;

/// An ODE system y' = f(t, y) with optional root functions g(t, y).
pub trait OdeProblem {
    /// Number of state components.
    fn dim(&self) -> usize;

    /// Writes f(t, y) into `ydot`. Non-finite output is caught by the wrapper.
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]);

    /// Number of root functions; zero disables root finding.
    fn n_roots(&self) -> usize {
        0
    }

    /// Writes g_i(t, y) into `g`; CVODE locates sign changes of each component.
    fn roots(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) {}

    /// The unit of each state component (e.g. "mV", "rad"), for absolute
    /// tolerances given per unit ([`crate::cvode::AbsTol::ByUnit`]).
    fn component_units(&self) -> Option<&[&'static str]> {
        None
    }

    /// The nonzero structure of ∂f/∂y in compressed sparse columns (major
    /// index = column, minor = row), if the problem has an analytic Jacobian.
    /// It must hold the whole diagonal: CVODE forms I − γJ on this pattern.
    fn jacobian_pattern(&self) -> Option<&SparsityPattern> {
        None
    }

    /// Writes ∂f/∂y at (t, y), one value per entry of [`Self::jacobian_pattern`]
    /// in its order. Called only when a pattern is given.
    fn jacobian(&mut self, _t: f64, _y: &[f64], _values: &mut [f64]) {}
}

/// An [`OdeProblem`] made of closures, for small systems and tests.
pub struct FnProblem<F, G> {
    dim: usize,
    rhs: F,
    n_roots: usize,
    roots: G,
}

/// Root functions of a problem that has none.
pub type NoRoots = fn(f64, &[f64], &mut [f64]);

/// The right-hand side `f` as a problem without root functions.
pub fn from_fn<F>(dim: usize, rhs: F) -> FnProblem<F, NoRoots>
where
    F: FnMut(f64, &[f64], &mut [f64]),
{
    FnProblem {
        dim,
        rhs,
        n_roots: 0,
        roots: |_, _, _| {},
    }
}

impl<F, G> FnProblem<F, G>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    G: FnMut(f64, &[f64], &mut [f64]),
{
    /// Adds `n` root functions evaluated by `roots`.
    pub fn with_roots<H>(self, n: usize, roots: H) -> FnProblem<F, H>
    where
        H: FnMut(f64, &[f64], &mut [f64]),
    {
        FnProblem {
            dim: self.dim,
            rhs: self.rhs,
            n_roots: n,
            roots,
        }
    }
}

impl<F, G> OdeProblem for FnProblem<F, G>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    G: FnMut(f64, &[f64], &mut [f64]),
{
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) {
        (self.rhs)(t, y, ydot)
    }
    fn n_roots(&self) -> usize {
        self.n_roots
    }
    fn roots(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        (self.roots)(t, y, g)
    }
}
