//! The Python module `stickleg._stickleg`: the model's exact right-hand
//! side and Jacobian, the closed-form muscle coupling, and the closed loop,
//! from the same Rust code the `stickleg` command runs. The Python package
//! (`stickleg/__init__.py`) wraps it with scipy and pandas types.
//!
//! Errors are Python exceptions, never a crash: bad input raises ValueError
//! with the command line's message (naming the JSON path, the key or the
//! index), a solver failure RuntimeError with CVODE's flag and the time.

mod export;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use stickleg::model::roles::MOTONEURONS;
use stickleg::model::{self, Scenario};
use stickleg::output::{self, memory::Arrays};
use stickleg::session::compare::{CompareError, CompareRequest};
use stickleg::session::{self, run::RunSettings, run::DEFAULT_T_END_MS};
use stickleg::sim::config::DEFAULT_LEAD_MS;
use stickleg::sim::request::{Field, Naming, SetupError, SolverRequest};
use stickleg::sim::setups::Iteration;
use stickleg::sim::setups::RUN_DEFAULTS;
use stickleg::system::coupling::PairCoupling;
use stickleg::system::jacobian::JacobianLayout;
use stickleg::system::leg::{Leg, Moduli};
use stickleg::system::onsets::{apply_onset, OnsetFilter};

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

pyo3::create_exception!(
    stickleg,
    ModelError,
    PyValueError,
    "A model or scenario file that cannot be used: `file` names it and `path` is the JSON path of the value at fault (None where the error is not about one value)."
);
pyo3::create_exception!(
    stickleg,
    SolverError,
    PyRuntimeError,
    "The integration failed: `flag` is CVODE's return flag (e.g. 'CV_TOO_MUCH_WORK', None for a failure of another kind) and `t_ms` the time reached [ms] (None if unknown)."
);

/// A model error as `ModelError`, with its file and JSON path.
fn model_error(e: &model::ModelError) -> PyErr {
    model_error_saying(e, e.to_string())
}

/// A model's note (a first-format file read into the current format) as a
/// Python UserWarning, as the command line says it on stderr.
fn warn_note(model: &model::Model) -> PyResult<()> {
    let Some(note) = &model.note else {
        return Ok(());
    };
    Python::with_gil(|py| {
        let message = std::ffi::CString::new(note.as_str()).map_err(value_error)?;
        let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
        PyErr::warn(py, &category, &message, 1)
    })
}

/// `model_error` with its own message (the error's, and what caused it).
fn model_error_saying(e: &model::ModelError, message: String) -> PyErr {
    use model::ModelError as E;
    let (file, path) = match e {
        E::Io { path, .. } => (path.display().to_string(), None),
        E::Parse { file, path, .. } | E::Invalid { file, path, .. } => {
            (file.clone(), Some(path.clone()))
        }
        E::Lacks { file, .. } => (file.clone(), None),
    };
    Python::with_gil(|py| {
        let err = ModelError::new_err(message);
        let value = err.value(py);
        let _ = value.setattr("file", file);
        let _ = value.setattr("path", path);
        err
    })
}

/// A failed run as `SolverError`, with CVODE's flag and the time reached.
fn solver_error(e: &stickleg::sim::outcome::RunError) -> PyErr {
    use stickleg::sim::outcome::RunError as R;
    let (flag, t_ms) = match e {
        R::Solver(c) => match c {
            stickleg::cvode::CvodeError::Flag { flag, .. } => (Some(*flag), c.time()),
            c => (None, c.time()),
        },
        R::Stalled { t } | R::Stiff { t, .. } | R::EndedEarly { t, .. } => (None, Some(*t)),
        _ => (None, None),
    };
    Python::with_gil(|py| {
        let err = SolverError::new_err(failure_text(e));
        let value = err.value(py);
        let _ = value.setattr("flag", flag);
        let _ = value.setattr("t_ms", t_ms);
        err
    })
}

/// `Model.rhs_fn(inputs)`: the right-hand side with its inputs read once.
#[pyclass(frozen, module = "stickleg._stickleg")]
struct RhsFn {
    leg: Leg,
    levels: Vec<f64>,
    k: Moduli,
}

#[pymethods]
impl RhsFn {
    /// dy/dt at `y` with the inputs `Model.rhs_fn` was given.
    ///
    /// Parameters
    /// ----------
    /// t_ms : float
    ///     The time [ms]; not used, the system is autonomous between events.
    /// y : array_like, shape (n_states,)
    ///     The state in model order (a float64 array is read without a copy).
    ///
    /// Returns
    /// -------
    /// numpy.ndarray, shape (n_states,)
    ///     dy/dt [per ms], the same numbers `Model.rhs` gives.
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        t_ms: f64,
        y: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let _ = t_ms;
        let n = self.leg.n_states();
        let mut dy = vec![0.0; n];
        let mut eval = |y: &[f64]| -> PyResult<()> {
            if y.len() != n {
                return Err(value_error(format!(
                    "y: must have {n} values (one per state), got {}",
                    y.len()
                )));
            }
            self.leg.rhs(y, &self.levels, &self.k, &mut dy);
            Ok(())
        };
        match y.extract::<PyReadonlyArray1<'_, f64>>() {
            Ok(a) => match a.as_slice() {
                Ok(s) => eval(s)?,
                Err(_) => eval(&a.as_array().to_vec())?,
            },
            Err(_) => eval(&vector(y)?)?,
        }
        Ok(dy.into_pyarray(py))
    }
}

/// The paper's moduli keys, in the order of [`Moduli`] (a model's own are
/// `model::joint::moduli_keys`).
const MODULI: [&str; 4] = ["k_pro", "k_ret", "k_lev", "k_dep"];

/// A model file, loaded and checked.
#[pyclass(subclass, frozen, module = "stickleg._stickleg")]
struct Model {
    model: model::Model,
    leg: Leg,
    layout: JacobianLayout,
    /// The file's text and the label messages name it by: a pickled model
    /// is rebuilt from them, so it needs no file where it is unpickled.
    text: String,
    label: String,
}

impl Model {
    /// Start angles as a scenario file must have them (the command's rule).
    fn start_angles(&self, alpha0_deg: f64, beta0_deg: f64) -> PyResult<()> {
        match model::start_angles_rule(&self.model, alpha0_deg, beta0_deg) {
            Some((field, rule, got)) => Err(value_error(format!("{field}: {rule}, got {got}"))),
            None => Ok(()),
        }
    }

    /// The state `y` as a slice, checked for length and finiteness.
    fn state<'a>(&self, y: &'a [f64]) -> PyResult<&'a [f64]> {
        let n = self.leg.n_states();
        if y.len() != n {
            return Err(value_error(format!(
                "y: must have {n} values (one per state, see state_names), got {}",
                y.len()
            )));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(value_error(format!(
                "y[{i}] ({}): must be finite, got {}",
                self.leg.state_names()[i].0,
                y[i]
            )));
        }
        Ok(y)
    }

    /// The switched inputs' levels (in the network's order) and the moduli.
    /// The checked arguments of `rhs` and `jacobian`: the state, the
    /// switched inputs' levels and the moduli.
    fn point(
        &self,
        t_ms: f64,
        y: &Bound<'_, PyAny>,
        inputs: &Bound<'_, PyDict>,
    ) -> PyResult<(Vec<f64>, Vec<f64>, Moduli)> {
        finite_time(t_ms)?;
        let y = vector(y)?;
        self.state(&y)?;
        let (levels, k) = self.inputs(inputs)?;
        Ok((y, levels, k))
    }

    fn inputs(&self, inputs: &Bound<'_, PyDict>) -> PyResult<(Vec<f64>, Moduli)> {
        let net = &self.leg.network;
        let mut given: BTreeMap<String, f64> = BTreeMap::new();
        for (k, v) in inputs.iter() {
            let key: String = k
                .extract()
                .map_err(|_| value_error("inputs: keys must be strings"))?;
            let value: f64 = v
                .extract()
                .map_err(|_| value_error(format!("inputs[{key:?}]: must be a number")))?;
            given.insert(key, value);
        }
        let keys = model::joint::moduli_keys(&self.model.joints);
        let known: Vec<&str> = (net.inputs.iter().map(String::as_str))
            .chain(keys.iter().map(String::as_str))
            .collect();
        if let Some(k) = given.keys().find(|k| !known.contains(&k.as_str())) {
            return Err(value_error(format!(
                "inputs: unknown key {k:?} (expected: {})",
                known.join(", ")
            )));
        }
        let get = |k: &str| {
            given.get(k).copied().ok_or_else(|| {
                value_error(format!(
                    "inputs: missing {k:?} (expected: {})",
                    known.join(", ")
                ))
            })
        };
        let mut levels = Vec::with_capacity(net.inputs.len());
        for name in &net.inputs {
            let v = get(name)?;
            if v != 0.0 && v != 1.0 {
                return Err(value_error(format!(
                    "inputs[{name:?}]: must be 0 or 1 (a switched input), got {v}"
                )));
            }
            levels.push(v);
        }
        // A missing modulus is named with the full list of keys.
        for name in &keys {
            get(name)?;
        }
        let k = moduli_of(inputs, "inputs", &keys)?;
        Ok((levels, Moduli::from_slice(&k)))
    }
}

/// The moduli [mN/mm²] from a dict's `keys` (k_pro, k_ret, k_lev, k_dep
/// for the paper's leg), each finite and >= 0; `what` names the dict in
/// errors.
fn moduli_of(d: &Bound<'_, PyDict>, what: &str, keys: &[String]) -> PyResult<Vec<f64>> {
    let mut k = vec![0.0; keys.len()];
    for (slot, name) in k.iter_mut().zip(keys) {
        let v: f64 = d
            .get_item(name)?
            .ok_or_else(|| value_error(format!("{what}: missing {name:?}")))?
            .extract()
            .map_err(|_| value_error(format!("{what}[{name:?}]: must be a number")))?;
        if !(v.is_finite() && v >= 0.0) {
            return Err(value_error(format!(
                "{what}[{name:?}]: must be finite and >= 0 [mN/mm²], got {v}"
            )));
        }
        *slot = v;
    }
    Ok(k)
}

/// A state vector from numpy (float64) or any sequence of numbers.
fn vector(y: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(a) = y.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().to_vec());
    }
    y.extract::<Vec<f64>>()
        .map_err(|_| value_error("y: must be a 1-d array or sequence of numbers"))
}

fn finite_time(t_ms: f64) -> PyResult<f64> {
    if t_ms.is_finite() {
        Ok(t_ms)
    } else {
        Err(value_error(format!("t_ms: must be finite, got {t_ms}")))
    }
}

#[pymethods]
impl Model {
    #[new]
    #[pyo3(signature = (path = None, *, _text = None, _label = None))]
    fn new(path: Option<PathBuf>, _text: Option<String>, _label: Option<String>) -> PyResult<Self> {
        let (text, label) = match (path, _text) {
            (_, Some(text)) => (text, _label.unwrap_or_else(|| "model".into())),
            (Some(p), None) => (
                stickleg::files::read_text_bounded(&p, model::MAX_INPUT_BYTES).map_err(
                    |source| {
                        model_error(&model::ModelError::Io {
                            path: p.clone(),
                            source,
                        })
                    },
                )?,
                p.display().to_string(),
            ),
            (None, None) => (model::BUILTIN_LEG.to_string(), "models/leg.json".into()),
        };
        let model = model::parse(&text, &label).map_err(|e| model_error(&e))?;
        warn_note(&model)?;
        let leg = Leg::new(&model).map_err(|e| model_error(&e))?;
        let layout = leg.jacobian_layout();
        Ok(Model {
            model,
            leg,
            layout,
            text,
            label,
        })
    }

    /// (the file's text, its label): what a pickled model is rebuilt from.
    #[getter]
    fn _source(&self) -> (String, String) {
        (self.text.clone(), self.label.clone())
    }

    /// Every state's name, in state-vector order (as `stickleg describe`).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.leg.state_names().into_iter().map(|(n, _)| n).collect()
    }

    /// Every state's unit (mV, 1, rad, rad/s).
    #[getter]
    fn state_units(&self) -> Vec<&'static str> {
        self.leg.state_names().into_iter().map(|(_, u)| u).collect()
    }

    /// The keys `inputs` must have: the switched inputs (0/1), then the
    /// moduli, one per joint muscle (k_pro, k_ret, k_lev, k_dep for the
    /// paper's leg) [mN/mm²].
    #[getter]
    fn input_names(&self) -> Vec<String> {
        let net = &self.leg.network;
        (net.inputs.iter().cloned())
            .chain(model::joint::moduli_keys(&self.model.joints))
            .collect()
    }

    /// Where the file came from.
    #[getter]
    fn label(&self) -> String {
        self.model.label.clone()
    }

    /// A spike onset is an upward crossing of this voltage [mV].
    #[getter]
    fn spike_threshold_mv(&self) -> f64 {
        self.model.coupling.spike_threshold
    }

    /// An onset within this time of the previous one of the same
    /// motoneuron is not a new onset [ms].
    #[getter]
    fn ap_duration_ms(&self) -> f64 {
        self.model.coupling.ap_duration
    }

    /// The β trigger (on below this angle: stance) [deg].
    #[getter]
    fn beta_trigger_deg(&self) -> f64 {
        self.model.mechanics.ld.beta_trigger.to_degrees()
    }

    /// The index of each motoneuron's V in the state vector.
    #[getter]
    fn motoneuron_index(&self) -> PyResult<BTreeMap<String, usize>> {
        let cells = self.model.closed_loop().map_err(value_error)?;
        let net = &self.leg.network;
        let names = model::joint::motoneurons(&self.model.joints);
        Ok((names.into_iter().map(String::from))
            .zip(cells.motoneurons.iter().map(|&i| net.offsets[i]))
            .collect())
    }

    /// The index of α in the state vector (α̇, β, β̇ follow) [rad].
    #[getter]
    fn alpha_index(&self) -> usize {
        self.leg.alpha_index()
    }

    /// The rest start: every neuron at its leak reversal with steady gates,
    /// the leg at rest at the given angles (a joint after the paper's two
    /// midway between its postures, as a scenario starts it).
    ///
    /// Parameters
    /// ----------
    /// alpha0_deg, beta0_deg : float
    ///     The start angles [deg], inside the joints' ranges.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray, shape (n,)
    ///     The state in model order (angles in rad, velocities in rad/s);
    ///     n is len(state_names): 48 for the paper's leg, 70 for the
    ///     three-joint leg.
    #[pyo3(signature = (alpha0_deg = 28.0, beta0_deg = 30.0))]
    fn initial_state<'py>(
        &self,
        py: Python<'py>,
        alpha0_deg: f64,
        beta0_deg: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.start_angles(alpha0_deg, beta0_deg)?;
        let mut y = self.leg.network.initial_state();
        let angles = model::joint::start_angles(&self.model.joints, alpha0_deg, beta0_deg);
        y.extend(angles.into_iter().flat_map(|a| [a, 0.0]));
        Ok(y.into_pyarray(py))
    }

    /// The model's right-hand side, exactly as stickleg integrates it.
    ///
    /// Parameters
    /// ----------
    /// t_ms : float
    ///     The time [ms]; checked to be finite, not used (the system is
    ///     autonomous between events).
    /// y : array_like, shape (n_states,)
    ///     The state in model order (`state_names`).
    /// inputs : dict
    ///     Every key of `input_names`: the switched inputs (0 or 1) and the
    ///     moduli k_pro, k_ret, k_lev, k_dep [mN/mm²], e.g. from
    ///     `Coupling.moduli`.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray, shape (n_states,)
    ///     dy/dt [per ms].
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     Naming the argument: a wrong length, a missing or unknown key, a
    ///     value that is not finite.
    fn rhs<'py>(
        &self,
        py: Python<'py>,
        t_ms: f64,
        y: &Bound<'py, PyAny>,
        inputs: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (y, levels, k) = self.point(t_ms, y, inputs)?;
        let y = y.as_slice();
        let mut dy = vec![0.0; y.len()];
        self.leg.rhs(y, &levels, &k, &mut dy);
        Ok(dy.into_pyarray(py))
    }

    /// The right-hand side with its inputs fixed, for an inner loop.
    ///
    /// Parameters
    /// ----------
    /// inputs : dict
    ///     As for `rhs`; read and checked once, here.
    ///
    /// Returns
    /// -------
    /// callable
    ///     `f(t_ms, y)` returning dy/dt [per ms], e.g. for scipy's
    ///     `solve_ivp` between two events; it skips the per-call dict
    ///     parsing that `rhs` does.
    fn rhs_fn(&self, inputs: &Bound<'_, PyDict>) -> PyResult<RhsFn> {
        let (levels, k) = self.inputs(inputs)?;
        Ok(RhsFn {
            leg: self.leg.clone(),
            levels,
            k,
        })
    }

    /// The analytic Jacobian as CSC arrays (data, indices, indptr, n).
    fn _jacobian_csc<'py>(
        &self,
        py: Python<'py>,
        t_ms: f64,
        y: &Bound<'py, PyAny>,
        inputs: &Bound<'py, PyDict>,
    ) -> PyResult<JacobianArrays<'py>> {
        let (y, levels, k) = self.point(t_ms, y, inputs)?;
        let y = y.as_slice();
        let mut values = vec![0.0; self.layout.nnz()];
        self.leg.jacobian(&self.layout, y, &levels, &k, &mut values);
        let p = self.layout.pattern();
        let to_i64 = |v: &[usize]| v.iter().map(|&i| i as i64).collect::<Vec<i64>>();
        Ok((
            values.into_pyarray(py),
            to_i64(p.minor_indices()).into_pyarray(py),
            to_i64(p.major_offsets()).into_pyarray(py),
            self.layout.dim(),
        ))
    }

    /// The closed-form muscle coupling k(t) of both muscle pairs.
    ///
    /// Parameters
    /// ----------
    /// k0 : dict, optional
    ///     The moduli at t = 0, keys k_pro, k_ret, k_lev, k_dep [mN/mm²].
    ///     If not given: the stationary pair of the end position nearer the
    ///     start angles (the rest start's rule).
    /// alpha0_deg, beta0_deg : float
    ///     The start angles [deg].
    ///
    /// Returns
    /// -------
    /// Coupling
    ///     Fed spike onsets with `Coupling.onset`, read with
    ///     `Coupling.moduli`.
    #[pyo3(signature = (k0 = None, alpha0_deg = 28.0, beta0_deg = 30.0))]
    fn coupling(
        &self,
        k0: Option<&Bound<'_, PyDict>>,
        alpha0_deg: f64,
        beta0_deg: f64,
    ) -> PyResult<Coupling> {
        self.start_angles(alpha0_deg, beta0_deg)?;
        let keys = model::joint::moduli_keys(&self.model.joints);
        let start = match k0 {
            None => None,
            Some(d) => {
                for key in d.keys() {
                    let name: String = key.str()?.extract()?;
                    if !keys.contains(&name) {
                        return Err(value_error(format!(
                            "k0: unknown key {name:?} (the moduli are {})",
                            keys.join(", ")
                        )));
                    }
                }
                Some(moduli_of(d, "k0", &keys)?)
            }
        };
        let joints = &self.model.joints;
        let angles = model::joint::start_angles(joints, alpha0_deg, beta0_deg);
        let pairs =
            stickleg::system::coupling::couplings(&self.model, joints, &angles, start.as_deref());
        Ok(Coupling {
            pairs,
            filter: OnsetFilter::new(2 * joints.len(), self.model.coupling.ap_duration),
            last: f64::NEG_INFINITY,
            motoneurons: (model::joint::motoneurons(joints)
                .into_iter()
                .map(String::from))
            .collect(),
            moduli: keys,
        })
    }
}

type JacobianArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    usize,
);

/// The muscle moduli k(t) of Eqs. 2-4 in closed form, driven by the
/// motoneurons' spike onsets.
#[pyclass(module = "stickleg._stickleg")]
#[derive(Clone)]
struct Coupling {
    /// Each joint's coupling, in the joints' order.
    pairs: Vec<PairCoupling>,
    filter: OnsetFilter,
    /// The latest onset fed [ms].
    last: f64,
    /// The motoneurons by name, in the order they drive the muscles.
    motoneurons: Vec<String>,
    /// The moduli's keys, in the muscles' order.
    moduli: Vec<String>,
}

#[pymethods]
impl Coupling {
    /// Feeds one motoneuron's spike onset.
    ///
    /// Parameters
    /// ----------
    /// neuron : str
    ///     A motoneuron of the joints table (MN_pro, MN_ret, MN_lev or
    ///     MN_dep for the paper's leg).
    /// t_ms : float
    ///     The onset [ms], not before the last one fed.
    ///
    /// Returns
    /// -------
    /// bool
    ///     False, with nothing changed, for an onset within one AP of that
    ///     neuron's previous onset (stickleg's rule); True otherwise.
    fn onset(&mut self, neuron: &str, t_ms: f64) -> PyResult<bool> {
        let mn = (self.motoneurons.iter())
            .position(|n| n == neuron)
            .ok_or_else(|| {
                value_error(format!(
                    "neuron: must be one of {}, got {neuron:?}",
                    self.motoneurons.join(", ")
                ))
            })?;
        finite_time(t_ms)?;
        if t_ms < self.last {
            return Err(value_error(format!(
                "t_ms: onsets must come in time order ({t_ms} after {})",
                self.last
            )));
        }
        if !apply_onset(&mut self.filter, &mut self.pairs, mn, t_ms) {
            return Ok(false);
        }
        self.last = t_ms;
        Ok(true)
    }

    /// Every muscle's modulus at a time: two per joint of the model's
    /// joints table.
    ///
    /// Parameters
    /// ----------
    /// t_ms : float
    ///     The time [ms], not before `last_onset_ms`: the closed form holds
    ///     from the last onset fed on (an integrator that rejects a step
    ///     rolls back with a `copy()` taken before the onset).
    ///
    /// Returns
    /// -------
    /// dict
    ///     Each muscle's modulus [mN/mm²] by its key (k_pro, k_ret, k_lev,
    ///     k_dep for the paper's leg, then any further joint's), ready for
    ///     `Model.rhs`'s `inputs`.
    fn moduli(&self, t_ms: f64) -> PyResult<BTreeMap<String, f64>> {
        self.after_last_onset(t_ms)?;
        let k = self.pairs.iter().flat_map(|p| p.moduli(t_ms));
        Ok(self.moduli.iter().cloned().zip(k).collect())
    }

    /// The next end of an AP, where k(t) changes its law.
    ///
    /// Parameters
    /// ----------
    /// t_ms : float
    ///     The time [ms], as for `moduli`.
    ///
    /// Returns
    /// -------
    /// float or None
    ///     The first AP end after `t_ms` [ms], or None if none is pending.
    fn next_ap_end(&self, t_ms: f64) -> PyResult<Option<f64>> {
        self.after_last_onset(t_ms)?;
        Ok(self
            .pairs
            .iter()
            .filter_map(|p| p.next_ap_end(t_ms))
            .reduce(f64::min))
    }

    /// The latest onset fed [ms] (−inf before the first).
    #[getter]
    fn last_onset_ms(&self) -> f64 {
        self.last
    }

    /// An independent copy, to roll back to (e.g. before a step that an
    /// integrator may reject).
    fn copy(&self) -> Coupling {
        self.clone()
    }

    fn __copy__(&self) -> Coupling {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Coupling {
        self.clone()
    }

    /// Pickling: the state as exact numbers (no decimal round trip).
    #[allow(clippy::type_complexity)]
    fn __reduce__(
        slf: &Bound<'_, Self>,
    ) -> PyResult<(PyObject, (Vec<f64>, Vec<String>, Vec<String>))> {
        let py = slf.py();
        let c = slf.borrow();
        let mut v: Vec<f64> = c.pairs.iter().flat_map(|p| p.to_numbers()).collect();
        v.extend(c.filter.to_numbers());
        v.push(c.last);
        let restore = py
            .import("stickleg._stickleg")?
            .getattr("_coupling_from_state")?;
        Ok((
            restore.unbind(),
            (v, c.motoneurons.clone(), c.moduli.clone()),
        ))
    }
}

impl Coupling {
    fn after_last_onset(&self, t_ms: f64) -> PyResult<()> {
        finite_time(t_ms)?;
        if t_ms < self.last {
            return Err(value_error(format!(
                "t_ms: {t_ms} ms is before the last onset fed, at {} ms; the closed form holds from there on (roll back with a copy() taken earlier)",
                self.last
            )));
        }
        Ok(())
    }
}

/// A Coupling from the numbers and names its `__reduce__` wrote (without
/// names, a pickle of the paper's leg, as earlier versions wrote it): per
/// joint its pair's numbers, then the onset filter's (two per joint and
/// the AP duration), then the last onset.
#[pyfunction]
#[pyo3(signature = (v, motoneurons = None, moduli = None))]
fn _coupling_from_state(
    v: Vec<f64>,
    motoneurons: Option<Vec<String>>,
    moduli: Option<Vec<String>>,
) -> PyResult<Coupling> {
    let paper = |names: &[&str]| names.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let motoneurons = motoneurons.unwrap_or_else(|| paper(&MOTONEURONS));
    let moduli = moduli.unwrap_or_else(|| paper(&MODULI));
    let n = PairCoupling::NUMBERS;
    let joints = moduli.len() / 2;
    let bad = || value_error("not a pickled stickleg Coupling");
    if moduli.len() != motoneurons.len()
        || !moduli.len().is_multiple_of(2)
        || v.len() != joints * (n + 2) + 2
    {
        return Err(bad());
    }
    let pairs = v[..joints * n]
        .chunks(n)
        .map(|p| PairCoupling::from_numbers(p).ok_or_else(bad))
        .collect::<PyResult<_>>()?;
    let filter = OnsetFilter::from_numbers(&v[joints * n..joints * (n + 2) + 1]).ok_or_else(bad)?;
    Ok(Coupling {
        pairs,
        filter,
        last: v[joints * (n + 2) + 1],
        motoneurons,
        moduli,
    })
}

/// Python's spelling of the solver choices: `rtol`, `nonlinear="newton"`.
struct PythonNames;

impl Naming for PythonNames {
    fn field(&self, f: Field) -> String {
        f.snake().to_string()
    }
    fn choice(&self, f: Field, value: &str) -> String {
        match f {
            Field::Instance => format!("instance {value:?}"),
            _ => format!("{}={value:?}", f.snake()),
        }
    }
    fn noun(&self) -> &'static str {
        "argument"
    }
}

/// A finite, positive number, or a ValueError naming the argument.
fn positive(arg: &str, value: f64) -> PyResult<f64> {
    stickleg::numbers::positive(arg, value).map_err(PyValueError::new_err)
}

/// One of `table`'s names, or a ValueError listing them.
fn pick<T: Copy>(arg: &str, value: Option<&str>, table: &[(&str, T)]) -> PyResult<Option<T>> {
    let Some(v) = value else { return Ok(None) };
    match table.iter().find(|(name, _)| *name == v) {
        Some((_, t)) => Ok(Some(*t)),
        None => {
            let names: Vec<String> = table.iter().map(|(n, _)| format!("{n:?}")).collect();
            Err(value_error(format!(
                "{arg}: must be one of {}, got {v:?}",
                names.join(", ")
            )))
        }
    }
}

/// A failed run in words, with a hint in this package's argument names.
/// A solver hint in Python's argument names.
fn python_hint(h: stickleg::cvode::Hint) -> &'static str {
    use stickleg::cvode::Hint;
    match h {
        Hint::MoreSteps => "raise max_steps, or check for chattering events",
        Hint::LooserTolerances => {
            "loosen rtol/atol; the requested accuracy is below machine precision"
        }
        Hint::UnmarkedDiscontinuity => {
            "loosen rtol/atol, or check the model for discontinuities that are not solver events"
        }
        Hint::OutOfRange => {
            "a state left its range: tolerances too loose to control it (rtol, atol, atol_mv, ...) or a parameter of the model file can drive it there"
        }
    }
}

fn failure_text(error: &stickleg::sim::outcome::RunError) -> String {
    let hint = error.solver().and_then(|e| e.hint());
    match hint.map(python_hint) {
        Some(h) => format!("closed-loop run failed: {error}\nhint: {h}"),
        None => format!("closed-loop run failed: {error}"),
    }
}

/// What a run gives back: trace columns, spike onsets, run.json's text,
/// the states' units and the run's warnings (Python warns them).
/// [`RunOutput`] with its columns as numpy arrays, as `_run` returns it.
type NumpyRunOutput<'py> = (
    Vec<String>,
    Vec<Bound<'py, PyArray1<f64>>>,
    BTreeMap<String, Vec<f64>>,
    String,
    Vec<&'static str>,
    Vec<String>,
);

type RunOutput = (
    Vec<String>,
    Vec<Vec<f64>>,
    BTreeMap<String, Vec<f64>>,
    String,
    Vec<&'static str>,
    Vec<String>,
);

/// The scenarios shipped with stickleg, compiled into the package.
const SHIPPED: [(&str, &str); 4] = [
    ("forward", include_str!("../../models/forward.json")),
    ("backward", include_str!("../../models/backward.json")),
    ("switch_fb", include_str!("../../models/switch_fb.json")),
    ("switch_bf", include_str!("../../models/switch_bf.json")),
];

/// The names of the shipped scenarios.
#[pyfunction]
fn _shipped_names() -> Vec<&'static str> {
    SHIPPED.iter().map(|(n, _)| *n).collect()
}

/// A shipped scenario with the built-in model, read from memory by the
/// same code that reads a file (no file is read or written).
fn shipped(name: &str) -> PyResult<Scenario> {
    let Some((_, text)) = SHIPPED.iter().find(|(n, _)| *n == name) else {
        return Err(value_error(format!(
            "name: no scenario {name:?} ships with stickleg; the shipped ones are {}",
            _shipped_names().join(", ")
        )));
    };
    model::scenario_from_texts(
        text,
        &shipped_label(name),
        model::BUILTIN_LEG.to_string(),
        PathBuf::from("leg.json (shipped with stickleg)"),
    )
    .map_err(|e| model_error(&e))
}

/// How run.json and messages name a shipped scenario.
fn shipped_label(name: &str) -> String {
    format!("{name}.json (shipped with stickleg)")
}

/// The scenario a run reads: a file (or bare model file), or a shipped one.
/// Where a run's scenario comes from.
enum Source<'a> {
    /// A scenario or model file.
    File(&'a Path),
    /// One of the scenarios shipped inside the package.
    Shipped(&'a str),
    /// A scenario given as a dict (its JSON text): its model resolved
    /// from the working folder, or the built-in one when it names none.
    Text { text: &'a str, builtin: bool },
}

/// How run.json and messages name a scenario given as a dict.
const DICT_LABEL: &str = "scenario (dict)";

fn load_input(source: &Source, t_end_ms: f64) -> PyResult<Scenario> {
    let scenario = match source {
        Source::Shipped(name) => return shipped(name),
        Source::File(path) => model::load_run_input(path, t_end_ms),
        Source::Text {
            text,
            builtin: true,
        } => model::scenario_from_texts(
            text,
            DICT_LABEL,
            model::BUILTIN_LEG.to_string(),
            PathBuf::from("leg.json (shipped with stickleg)"),
        ),
        Source::Text {
            text,
            builtin: false,
        } => model::parse_scenario(text, DICT_LABEL, Path::new(".")),
    };
    let scenario = scenario.map_err(|e| model_error(&e))?;
    warn_note(&scenario.model)?;
    Ok(scenario)
}

/// `scenario` with `overrides` (batch-style paths) applied and checked
/// again; errors name the override (`overrides["drives.gapp3.g"]`).
fn with_overrides(
    scenario: Scenario,
    source: &Source,
    overrides: &[(String, f64)],
) -> PyResult<Scenario> {
    use stickleg::sim::studies::batch::{overridden, OverrideError};
    if overrides.is_empty() {
        return Ok(scenario);
    }
    for (path, x) in overrides {
        if !x.is_finite() {
            return Err(value_error(format!(
                "overrides[{path:?}]: must be finite, got {x}"
            )));
        }
    }
    let label = match source {
        Source::File(path) => path.display().to_string(),
        Source::Shipped(name) => shipped_label(name),
        Source::Text { .. } => DICT_LABEL.to_string(),
    };
    let label = format!("{label} (with overrides)");
    overridden(&scenario, overrides, &label).map_err(|e| match e {
        OverrideError::Path { path, rule, .. } => {
            value_error(format!("overrides[{path:?}]: {rule}"))
        }
        OverrideError::Model { error, with } => {
            model_error_saying(&error, format!("{error} (overrides: {with})"))
        }
    })
}

/// The settings `stickleg run` would use, every argument checked (in
/// Python's names) before any work.
fn run_settings(
    source: &Source,
    overrides: &[(String, f64)],
    t_end_ms: Option<f64>,
    dt_ms: f64,
    request: &SolverRequest,
) -> PyResult<(Scenario, RunSettings)> {
    let t_end_arg = t_end_ms.map(|t| positive("t_end_ms", t)).transpose()?;
    let scenario = load_input(source, t_end_arg.unwrap_or(DEFAULT_T_END_MS))?;
    let scenario = with_overrides(scenario, source, overrides)?;
    let dt = positive("dt_ms", dt_ms)?;
    let integration = request
        .integration(&RUN_DEFAULTS, &PythonNames)
        .map_err(|e: SetupError| value_error(e.message))?;
    // The preflight of `stickleg run`, with its default limits.
    let request = session::run::RunRequest::new(t_end_arg, dt, integration);
    let settings = session::run::preflight(&scenario, request).map_err(|e| {
        use session::run::PreflightError as P;
        match e {
            P::TEnd(e) => value_error(format!("t_end_ms: {e}")),
            P::Dt(e) => value_error(format!("dt_ms: {e}")),
            P::Model(e) => model_error(&e),
            P::Setup(e) => value_error(e),
        }
    })?;
    Ok((scenario, settings))
}

/// Runs a scenario through the library's run with an in-memory sink: no
/// file is written unless `out` names a folder, which then gets what
/// `stickleg run --out` writes (atomically; a failed run keeps its partial
/// files there, as the command does).
fn run_arrays(
    interrupt: &mut dyn FnMut(f64) -> std::io::Result<()>,
    path: &Path,
    scenario: Scenario,
    settings: &RunSettings,
    out: Option<output::set::Staging>,
) -> PyResult<RunOutput> {
    let session::run::Columns {
        layout,
        units,
        motoneurons,
    } = session::run::columns(&scenario).map_err(|e| model_error(&e))?;
    let mut arrays = Arrays::new(&layout, &motoneurons);
    let failed = |e: &stickleg::sim::outcome::RunError| match e {
        stickleg::sim::outcome::RunError::Model(e) => model_error(e),
        e => solver_error(e),
    };
    let mut done = match out {
        None => session::run::run(scenario, settings, &mut [&mut arrays], interrupt)
            .map_err(|f| failed(&f.error))?,
        Some(staging) => {
            let shown = staging.target().to_path_buf();
            let written = session::folder::write_run(
                scenario,
                path,
                settings,
                (staging.dir(), &shown),
                Some(&mut arrays),
                interrupt,
                python_hint,
            );
            match written {
                Ok(done) => {
                    staging.commit().map_err(|e| {
                        PyOSError::new_err(format!(
                            "out: {}: cannot put the written folder in place: {e}",
                            shown.display()
                        ))
                    })?;
                    done
                }
                Err(session::folder::FolderError::Run { error, .. }) => {
                    staging.keep_partial();
                    return Err(failed(&error));
                }
                Err(session::folder::FolderError::Model(e)) => return Err(model_error(&e)),
                Err(e) => return Err(PyOSError::new_err(format!("out: {e}"))),
            }
        }
    };
    let warnings = std::mem::take(&mut done.warnings);
    let mut record = serde_json::to_value(done.record(path)).map_err(value_error)?;
    if let Some(obj) = record.as_object_mut() {
        obj.insert(
            "format".into(),
            output::set::record_format("run.json").into(),
        );
    }
    let onsets = arrays.onsets_by_name();
    Ok((
        arrays.header,
        arrays.columns,
        onsets,
        record.to_string(),
        units,
        warnings,
    ))
}

/// The closed loop, as `stickleg run`: (column names, columns, onsets by
/// neuron, run.json). Every solver choice of the command, in Python's
/// names. Releases the GIL while it integrates.
#[pyfunction]
#[pyo3(signature = (
    path, t_end_ms = None, dt_ms = 0.5, *, solver = None, method = None, nonlinear = None,
    linear_solver = None, jacobian = None, anderson = 0, instance = Vec::new(),
    lead_ms = None, joint_restart = true, rtol = None, atol = None, atol_mv = None,
    atol_gate = None, atol_rad = None, atol_rad_s = None, max_steps = 100_000, shipped = None,
    out = None, scenario_text = None, overrides = Vec::new()
))]
#[allow(clippy::too_many_arguments)]
fn _run<'py>(
    py: Python<'py>,
    path: PathBuf,
    t_end_ms: Option<f64>,
    dt_ms: f64,
    solver: Option<String>,
    method: Option<String>,
    nonlinear: Option<String>,
    linear_solver: Option<String>,
    jacobian: Option<String>,
    anderson: usize,
    instance: Vec<String>,
    lead_ms: Option<f64>,
    joint_restart: bool,
    rtol: Option<f64>,
    atol: Option<f64>,
    atol_mv: Option<f64>,
    atol_gate: Option<f64>,
    atol_rad: Option<f64>,
    atol_rad_s: Option<f64>,
    max_steps: i64,
    shipped: Option<String>,
    out: Option<PathBuf>,
    scenario_text: Option<(String, bool)>,
    overrides: Vec<(String, f64)>,
) -> PyResult<NumpyRunOutput<'py>> {
    use stickleg::cvode::{JacobianSource as J, LinearSolverKind as L, Method as M};
    // A misspelt choice is a ValueError naming it.
    let request = SolverRequest {
        partitioned: pick(
            "solver",
            solver.as_deref(),
            &[("partitioned", true), ("monolithic", false)],
        )?,
        method: pick(
            "method",
            method.as_deref(),
            &[("adams", M::Adams), ("bdf", M::Bdf)],
        )?,
        nonlinear: pick(
            "nonlinear",
            nonlinear.as_deref(),
            &[
                ("fixed-point", Iteration::FixedPoint),
                ("newton", Iteration::Newton),
            ],
        )?,
        linear_solver: pick(
            "linear_solver",
            linear_solver.as_deref(),
            &[("dense", L::Dense), ("klu", L::Klu)],
        )?,
        jacobian: pick(
            "jacobian",
            jacobian.as_deref(),
            &[
                ("analytic", J::Analytic),
                ("finite-difference", J::FiniteDifference),
            ],
        )?,
        anderson,
        instance,
        lead_ms: lead_ms.unwrap_or(DEFAULT_LEAD_MS),
        joint_restart,
        rtol,
        atol,
        atol_mv,
        atol_gate,
        atol_rad,
        atol_rad_s,
        max_steps,
    };
    let (path, source) = match (&shipped, &scenario_text) {
        (Some(name), _) => (PathBuf::from(shipped_label(name)), Source::Shipped(name)),
        (None, Some((text, builtin))) => (
            PathBuf::from(DICT_LABEL),
            Source::Text {
                text,
                builtin: *builtin,
            },
        ),
        (None, None) => (path.clone(), Source::File(&path)),
    };
    let (scenario, settings) = run_settings(&source, &overrides, t_end_ms, dt_ms, &request)?;
    // The folder is checked (and its staging made) before any work.
    let staging = match &out {
        None => None,
        Some(dir) => Some(
            output::set::Staging::begin(
                dir,
                output::set::Place {
                    inputs: &[("scenario", path.as_path())],
                    ..output::set::Place::of("run.json")
                },
            )
            .map_err(|e| value_error(format!("out: {}: {e}", dir.display())))?,
        ),
    };
    // Ctrl-C: every few hundred output steps the run takes the GIL back
    // for a moment to let Python's signal handlers run (in the main
    // thread; elsewhere this is a no-op); a KeyboardInterrupt stops it.
    let mut raised: Option<PyErr> = None;
    let mut steps = 0u32;
    let mut interrupt = |_t: f64| {
        steps += 1;
        if !steps.is_multiple_of(256) {
            return Ok(());
        }
        match Python::with_gil(|py| py.check_signals()) {
            Ok(()) => Ok(()),
            Err(e) => {
                raised = Some(e);
                Err(std::io::Error::new(
                    std::io::ErrorKind::Interrupted,
                    "interrupted",
                ))
            }
        }
    };
    let result =
        py.allow_threads(|| run_arrays(&mut interrupt, &path, scenario, &settings, staging));
    let (header, columns, onsets, record, units, warnings) = match (result, raised) {
        (_, Some(e)) => return Err(e),
        (r, None) => r?,
    };
    // Each column handed to numpy as it is (no copy, no Python floats).
    let columns = columns.into_iter().map(|c| c.into_pyarray(py)).collect();
    Ok((header, columns, onsets, record, units, warnings))
}

/// A scenario file read and checked as `stickleg run` reads it: (the
/// checked file as JSON, the model's path). Python's Scenario is built on
/// it, so it refuses what the command refuses.
#[pyfunction]
fn _scenario(path: PathBuf) -> PyResult<(String, String)> {
    let scenario = model::load_run_input(&path, DEFAULT_T_END_MS).map_err(|e| model_error(&e))?;
    warn_note(&scenario.model)?;
    let model_path = match &scenario.model_path {
        Some(m) if m != &path => m.display().to_string(),
        _ => {
            return Err(value_error(format!(
                "{}: is a model file, not a scenario file",
                path.display()
            )))
        }
    };
    let text = serde_json::to_string(&scenario.file).map_err(value_error)?;
    Ok((text, model_path))
}

/// A shipped scenario, checked: its file as JSON (as `_scenario`).
#[pyfunction]
fn _shipped_scenario(name: &str) -> PyResult<String> {
    let scenario = shipped(name)?;
    serde_json::to_string(&scenario.file).map_err(value_error)
}

/// `stickleg compare`: (the report as a dict built here, passed, the
/// warnings Python warns). Errors name the Python argument at fault.
#[pyfunction]
#[pyo3(signature = (reference, other, rtol = 1e-3, atol = 1e-3, onset_tol_ms = 0.1, allow_partial = false))]
fn _compare(
    py: Python<'_>,
    reference: PathBuf,
    other: PathBuf,
    rtol: f64,
    atol: f64,
    onset_tol_ms: f64,
    allow_partial: bool,
) -> PyResult<(PyObject, bool, Vec<String>)> {
    let request = CompareRequest {
        rtol,
        atol,
        onset_tol_ms,
        allow_partial,
        ..CompareRequest::new(reference, other)
    };
    let done = py
        .allow_threads(|| session::compare::compare(&request))
        .map_err(|e| match e {
            CompareError::Set(m) => PyRuntimeError::new_err(m),
            e => PyValueError::new_err(e.to_string()),
        })?;
    let report = to_py(py, &done.comparison)?;
    Ok((report, done.comparison.pass(), done.warnings))
}

/// A run held in Python for comparison: (label, trace header, trace
/// columns as numpy arrays, spike onsets by motoneuron).
type HeldRun<'py> = (
    String,
    Vec<String>,
    Vec<PyReadonlyArray1<'py, f64>>,
    BTreeMap<String, Vec<f64>>,
);

/// The columns of a held run as Rust vectors: one copy, no Python floats.
fn held_columns(columns: &[PyReadonlyArray1<'_, f64>]) -> Vec<Vec<f64>> {
    columns.iter().map(|c| c.as_array().to_vec()).collect()
}

fn tables(run: HeldRun<'_>) -> (output::table::Table, output::table::SpikeTable) {
    let (label, header, columns, onsets) = run;
    let columns = held_columns(&columns);
    (
        output::table::Table {
            label: label.clone(),
            comments: Vec::new(),
            header,
            columns,
        },
        output::table::SpikeTable {
            label,
            comments: Vec::new(),
            onsets,
        },
    )
}

/// `stickleg.compare` of two runs in memory: (the trace report, the spike
/// report, both passed), each report a dict built here.
#[pyfunction]
#[pyo3(signature = (reference, other, rtol = 1e-3, atol = 1e-3, onset_tol_ms = 0.1, allow_partial = false))]
fn _compare_runs(
    py: Python<'_>,
    reference: HeldRun<'_>,
    other: HeldRun<'_>,
    rtol: f64,
    atol: f64,
    onset_tol_ms: f64,
    allow_partial: bool,
) -> PyResult<(PyObject, PyObject, bool)> {
    let request = CompareRequest {
        rtol,
        atol,
        onset_tol_ms,
        allow_partial,
        ..CompareRequest::new(PathBuf::new(), PathBuf::new())
    };
    let (rt, rs) = tables(reference);
    let (ot, os) = tables(other);
    let held = |trace, spikes| session::compare::InMemory { trace, spikes };
    let (traces, spikes) = py
        .allow_threads(|| session::compare::compare_runs(&request, held(&rt, &rs), held(&ot, &os)))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let pass = traces.pass && spikes.pass;
    Ok((to_py(py, &traces)?, to_py(py, &spikes)?, pass))
}

/// A report as the Python object pythonize builds from it (dicts, lists).
fn to_py<T: serde::Serialize>(py: Python<'_>, x: &T) -> PyResult<PyObject> {
    pythonize::pythonize(py, x)
        .map(|b| b.unbind())
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// `Result.save(dir)`: a run held in Python written as the folder
/// `stickleg run --out` writes, through the same writers (so trace.csv and
/// spikes.csv are its bytes), run.json last with the others' sha256.
/// `run`: the trace's header and columns (t_ms, alpha_deg, beta_deg, the
/// states, the moduli, the forces, the trigger), the onsets by motoneuron,
/// and run.json's text.
#[pyfunction]
fn _save(py: Python<'_>, dir: PathBuf, run: HeldRun<'_>, record: String) -> PyResult<()> {
    let (_, header, columns, onsets) = run;
    let columns = held_columns(&columns);
    let record: serde_json::Value = serde_json::from_str(&record).map_err(value_error)?;
    let staging = output::set::Staging::begin(&dir, output::set::Place::of("run.json"))
        .map_err(|e| value_error(format!("dir: {}: {e}", dir.display())))?;
    let shown = staging.target().to_path_buf();
    let held = session::folder::Held {
        header: &header,
        columns: &columns,
        onsets: &onsets,
    };
    py.allow_threads(|| {
        session::folder::write_held(&held, record, (staging.dir(), &shown))?;
        staging
            .commit()
            .map_err(|error| session::folder::FolderError::Io {
                what: format!("putting {} in place", shown.display()),
                error,
            })
    })
    .map_err(|e| match e {
        e @ session::folder::FolderError::NotARun(_) => value_error(e.to_string()),
        e => PyOSError::new_err(format!("dir: {}: {e}", shown.display())),
    })
}

/// `stickleg view`: the run folder `run_dir` as one animated HTML page at
/// `out` (default `run_dir/view.html`); returns (the page's path, bytes).
#[pyfunction]
#[pyo3(signature = (run_dir, out = None, from_ms = None, to_ms = None, step_ms = 1.0))]
fn _view(
    py: Python<'_>,
    run_dir: PathBuf,
    out: Option<PathBuf>,
    from_ms: Option<f64>,
    to_ms: Option<f64>,
    step_ms: f64,
) -> PyResult<(String, usize)> {
    let window =
        output::view::Window::new(from_ms, to_ms, step_ms, ["from_ms", "to_ms", "step_ms"])
            .map_err(value_error)?;
    let out = out.unwrap_or_else(|| run_dir.join("view.html"));
    output::set::check_file_target(&out, &[])
        .map_err(|e| value_error(format!("out: {}: {e}", out.display())))?;
    py.allow_threads(|| {
        let data = stickleg::session::view::read(&run_dir, window)
            .map_err(|e| value_error(e.to_string()))?;
        let page = output::view::render(&data);
        output::write_file(&out, page.as_bytes()).map_err(|e| {
            PyOSError::new_err(format!(
                "out: {}: cannot write the page: {e}",
                out.display()
            ))
        })?;
        Ok((out.display().to_string(), page.len()))
    })
}

/// The linked SUNDIALS version.
#[pyfunction]
fn sundials_version() -> String {
    stickleg::cvode::sundials_version()
}

#[pymodule]
fn _stickleg(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_class::<Coupling>()?;
    m.add_class::<RhsFn>()?;
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add("SolverError", m.py().get_type::<SolverError>())?;
    m.add_function(wrap_pyfunction!(_run, m)?)?;
    m.add_function(wrap_pyfunction!(export::_export_sbml, m)?)?;
    m.add_function(wrap_pyfunction!(export::_export_neuron, m)?)?;
    m.add_function(wrap_pyfunction!(_compare, m)?)?;
    m.add_function(wrap_pyfunction!(_view, m)?)?;
    m.add_function(wrap_pyfunction!(_save, m)?)?;
    m.add_function(wrap_pyfunction!(_compare_runs, m)?)?;
    m.add_function(wrap_pyfunction!(_coupling_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(_shipped_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(_shipped_names, m)?)?;
    m.add_function(wrap_pyfunction!(sundials_version, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
