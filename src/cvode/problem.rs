//! What the integrator integrates: a right-hand side, and optionally root
//! functions, a Jacobian and error weights.
//!
//! The problem never sees solver objects (as in SUNDIALS' own examples, where
//! `f` and `g` only read `y` and write their output). Each callback returns a
//! [`CallbackResult`]: `Ok(())`, or [`CallbackError::Recoverable`] to ask the
//! solver for a smaller step (SUNDIALS' positive return), or
//! [`CallbackError::Failed`] to stop it.

pub use nalgebra_sparse::pattern::SparsityPattern;

/// Why a callback could not give its result.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CallbackError {
    /// The solver may retry with a smaller step (for example, `y` left the
    /// function's domain). CVODE gives up after a few tries with
    /// CV_REPTD_RHSFUNC_ERR, or at once with CV_FIRST_RHSFUNC_ERR on the
    /// first call. Root functions and error weights cannot be retried: for
    /// them it ends the solve as [`CallbackError::Failed`] does.
    Recoverable,
    /// End the solve; the message is part of the error the call returns.
    Failed(String),
}

/// What every callback returns.
pub type CallbackResult = Result<(), CallbackError>;

/// ∂f/∂y in the matrix the linear solver factors, zeroed before each call.
pub enum JacobianMatrix<'a> {
    /// An n × n dense matrix, column-major, as SUNDIALS stores it.
    Dense(nalgebra::DMatrixViewMut<'a, f64>),
    /// An n × n band matrix.
    Band(BandMatrix<'a>),
}

/// A band matrix in SUNDIALS' storage: entry (i, j) exists for
/// j − upper ≤ i ≤ j + lower.
pub struct BandMatrix<'a> {
    data: &'a mut [f64],
    n: usize,
    upper: usize,
    lower: usize,
    /// The stored upper bandwidth (upper + lower, for the LU factors).
    stored_upper: usize,
    /// The stored length of each column.
    ldim: usize,
}

impl<'a> BandMatrix<'a> {
    /// Over `data`, the data array of a SUNDIALS band matrix with these
    /// sizes (an index outside the band would read another column's slot).
    pub(super) fn from_raw(
        data: &'a mut [f64],
        n: usize,
        (upper, lower, stored_upper, ldim): (usize, usize, usize, usize),
    ) -> Self {
        BandMatrix {
            data,
            n,
            upper,
            lower,
            stored_upper,
            ldim,
        }
    }

    /// The number of rows and columns.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The upper and lower bandwidths.
    pub fn bandwidths(&self) -> (usize, usize) {
        (self.upper, self.lower)
    }

    fn index(&self, i: usize, j: usize) -> usize {
        assert!(
            i < self.n && j < self.n && i + self.upper >= j && i <= j + self.lower,
            "entry ({i}, {j}) lies outside the {}×{} band (upper {}, lower {})",
            self.n,
            self.n,
            self.upper,
            self.lower
        );
        j * self.ldim + self.stored_upper + i - j
    }

    /// Entry (i, j); panics outside the band.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[self.index(i, j)]
    }

    /// Sets entry (i, j); panics outside the band.
    pub fn set(&mut self, i: usize, j: usize, value: f64) {
        let k = self.index(i, j);
        self.data[k] = value;
    }
}

/// An ODE system y' = f(t, y) with optional root functions g(t, y).
pub trait OdeProblem {
    /// Number of state components.
    fn dim(&self) -> usize;

    /// Writes f(t, y) into `ydot`. Non-finite output is caught by the wrapper.
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult;

    /// Number of root functions; zero disables root finding. The
    /// integrator reads it at setup and at each `root_init`, so it may
    /// change between calls.
    fn n_roots(&self) -> usize {
        0
    }

    /// Writes g_i(t, y) into `g`; the solver locates sign changes of each
    /// component.
    fn roots(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) -> CallbackResult {
        Ok(())
    }

    /// The unit of each state component (e.g. "mV", "rad"), for absolute
    /// tolerances given per unit ([`crate::cvode::AbsTol::ByUnit`]).
    fn component_units(&self) -> Option<&[&'static str]> {
        None
    }

    /// The nonzero structure of ∂f/∂y in compressed sparse columns (major
    /// index = column, minor = row), for [`Self::jacobian`]
    /// ([`crate::cvode::JacobianSource::Analytic`]).
    fn jacobian_pattern(&self) -> Option<&SparsityPattern> {
        None
    }

    /// Writes ∂f/∂y at (t, y), one value per entry of [`Self::jacobian_pattern`]
    /// in its order. Called only when a pattern is given.
    fn jacobian(&mut self, _t: f64, _y: &[f64], _values: &mut [f64]) -> CallbackResult {
        Ok(())
    }

    /// Writes ∂f/∂y at (t, y) into the dense or band matrix of the linear
    /// solver (zeroed), with `fy` = f(t, y); for
    /// [`crate::cvode::JacobianSource::Matrix`].
    fn matrix_jacobian(
        &mut self,
        _t: f64,
        _y: &[f64],
        _fy: &[f64],
        _jac: JacobianMatrix<'_>,
    ) -> CallbackResult {
        Err(CallbackError::Failed(
            "the problem writes no Jacobian matrix (it has no matrix_jacobian)".into(),
        ))
    }

    /// Writes the error weights w_i of the solver's weighted RMS norm at
    /// `y` (every w_i > 0), in place of rtol and atol; for
    /// [`crate::cvode::Options::user_weights`] (CVodeWFtolerances).
    fn error_weights(&mut self, _y: &[f64], _w: &mut [f64]) -> CallbackResult {
        Err(CallbackError::Failed(
            "the problem gives no error weights (it has no error_weights)".into(),
        ))
    }
}

/// An [`OdeProblem`] made of closures that cannot fail, for small systems
/// and tests. A problem whose callbacks can fail implements the trait.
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
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        (self.rhs)(t, y, ydot);
        Ok(())
    }
    fn n_roots(&self) -> usize {
        self.n_roots
    }
    fn roots(&mut self, t: f64, y: &[f64], g: &mut [f64]) -> CallbackResult {
        (self.roots)(t, y, g);
        Ok(())
    }
}
