"""stickleg: the stick-insect middle leg of Toth, Knops & Daun-Gruhn (2012).

The model's exact right-hand side, its analytic Jacobian and the closed-form
muscle coupling k(t), for driving the model with another solver, and the
closed loop on SUNDIALS CVODE as ``stickleg run`` runs it.

    import stickleg
    m = stickleg.Model()                       # the built-in models/leg.json
    y0 = m.initial_state(alpha0_deg=28.0, beta0_deg=30.0)
    c = m.coupling()
    inputs = {"beta_trigger": 1, "forward": 1, "backward": 0, **c.moduli(0.0)}
    dy = m.rhs(0.0, y0, inputs)                # dy/dt [per ms]
    r = stickleg.run("models/forward.json", t_end_ms=2000)
    r.trace["alpha_deg"], r.spikes["MN_ret"], r.targets

Times are in ms, voltages in mV, angles inside the state vector in rad
(``alpha_deg`` and ``beta_deg`` in traces), moduli in mN/mm^2.
"""

from __future__ import annotations

import json
import types
import os
import warnings
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from . import _stickleg
from ._stickleg import Coupling, ModelError, SolverError, sundials_version

__all__ = ["Model", "Coupling", "Scenario", "Result", "run", "scenario", "scenarios", "models_dir", "compare", "view", "export_sbml", "export_neuron", "sundials_version", "ModelError", "SolverError", "RunWarning"]
__version__ = _stickleg.__version__


class Model(_stickleg.Model):
    """A model file, loaded and checked.

    Parameters
    ----------
    path : path-like, optional
        The model file; default the built-in models/leg.json.

    Raises
    ------
    ModelError
        A ValueError naming the file, the JSON path and the rule broken,
        e.g. ``leg.json: `neurons[3].parameters.g_M.value`: must be >= 0``.

    Notes
    -----
    ``rhs``, ``rhs_fn``, ``jacobian`` and ``coupling`` give the model's
    exact right-hand side, Jacobian and muscle coupling, for driving it with
    another solver. A Model pickles as its file's text.
    """

    def __reduce__(self):
        # Pickled as the file's text, so it unpickles where the file is not.
        return (_model_from_source, self._source)

    def jacobian(self, t_ms: float, y, inputs: Dict[str, float]):
        """The analytic Jacobian d(rhs)/dy.

        Parameters
        ----------
        t_ms, y, inputs
            As for ``rhs``.

        Returns
        -------
        scipy.sparse.csc_array, shape (n_states, n_states)
            d(rhs)/dy [per ms] on the model's sparsity pattern (the sparse
            array interface scipy recommends; ``.toarray()`` gives it dense).
        """
        import scipy.sparse

        data, indices, indptr, n = self._jacobian_csc(t_ms, y, inputs)
        return scipy.sparse.csc_array((data, indices, indptr), shape=(n, n))


def _model_from_source(text: str, label: str) -> "Model":
    return Model(None, _text=text, _label=label)


class RunWarning(UserWarning):
    """What the command line prints as "warning:", e.g. a command at or after
    the end of a run, which is not applied, or a file compared without its
    folder's record to check it against."""


class Scenario:
    """A scenario file: its model, its start state and moduli, its commands.

    Parameters
    ----------
    path : path-like
        The scenario file; its model is found beside it or as it names.

    Attributes
    ----------
    name : str
        The scenario's name.
    model : Model
        Its model.
    t_end_ms : float
        Its end [ms].
    commands : list of dict
        Its commands (time [ms] and what is switched).
    alpha0_deg, beta0_deg : float
        Its start angles [deg].
    y0 : numpy.ndarray, shape (n_states,)
        The state at t = 0 that ``stickleg run`` starts from, in model
        order (``model.state_names``: 48 for the paper's leg, 70 for
        models/extensions/leg_fti.json): the settled start the file
        records, or the rest start at its angles.
    k0 : dict or None
        The moduli at t = 0 the file records [mN/mm^2]; None for a rest
        start (``coupling()`` then takes the rest start's rule).
    shipped : str or None
        The shipped scenario's name, if it is one (``scenario(name)``).

    Raises
    ------
    ModelError
        For a file that breaks a rule, naming the JSON path.
    """

    def __init__(self, path: "str | os.PathLike", *, _shipped: Optional[str] = None):
        # Read and checked by the same code as `stickleg run` reads it:
        # what the command refuses (a negative t_end_ms, an angle out of
        # range, a bad start block) raises ValueError here too.
        if _shipped is None:
            text, model_path = _stickleg._scenario(os.fspath(path))
            self.model = Model(model_path)
        else:
            text = _stickleg._shipped_scenario(_shipped)
            self.model = Model()
        spec = json.loads(text)
        fields = {
            "path": path,
            "name": spec["name"],
            "shipped": _shipped,
            "t_end_ms": float(spec["t_end_ms"]),
            # A tuple of read-only views: `run` reads the file, never these.
            "commands": tuple(types.MappingProxyType(dict(c)) for c in spec["commands"]),
            "alpha0_deg": float(spec["alpha0_deg"]),
            "beta0_deg": float(spec["beta0_deg"]),
        }
        start = spec.get("start")
        if start is None:
            y0 = self.model.initial_state(fields["alpha0_deg"], fields["beta0_deg"])
            k0 = None
        else:
            names = self.model.state_names
            y0 = np.array([float(start["state"][n]) for n in names])
            k0 = types.MappingProxyType({k: float(v) for k, v in start["moduli"].items()})
        y0.setflags(write=False)
        fields.update(y0=y0, k0=k0)
        for key, value in fields.items():
            object.__setattr__(self, key, value)
        object.__setattr__(self, "_frozen", True)

    def __setattr__(self, key, value):
        # `run` reads the scenario's file, so a field set here would be
        # ignored in silence: refuse it and say what does change a run.
        if getattr(self, "_frozen", False):
            raise AttributeError(
                f"Scenario.{key} is read-only: a run reads the scenario's file; pass "
                "t_end_ms= or overrides= (e.g. {'commands[1].t_ms': 6000}) to stickleg.run, "
                "or give run a dict with the scenario's keys"
            )
        object.__setattr__(self, key, value)

    def coupling(self) -> Coupling:
        """The muscle coupling at t = 0 of this scenario."""
        k0 = None if self.k0 is None else dict(self.k0)
        return self.model.coupling(k0, self.alpha0_deg, self.beta0_deg)

    def __repr__(self) -> str:
        where = f"shipped {self.shipped!r}" if self.shipped else repr(os.fspath(self.path))
        return f"<stickleg.Scenario {self.name!r} ({where}): {self.t_end_ms:g} ms, {len(self.commands)} commands>"


def scenarios() -> List[str]:
    """The scenarios shipped inside the package.

    Returns
    -------
    list of str
        Their names, for ``scenario(name)``: forward, backward, switch_fb,
        switch_bf.
    """
    return list(_stickleg._shipped_names())


def models_dir() -> str:
    """The folder inside the installed package that holds the shipped files.

    Returns
    -------
    str
        A folder with ``leg.json`` (the paper's model) and the four scenario
        files, as the repository's ``models/`` has them, and
        ``extensions/`` with the three-joint leg (``leg_fti.json``,
        ``fti_forward.json``): a starting point to copy and edit, or to
        hand to ``stickleg run`` and to other tools. The paper's files are
        the same bytes that ``scenario()`` reads from memory.
    """
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "models")


def scenario(name: str) -> Scenario:
    """A scenario shipped with stickleg, with the built-in model.

    Parameters
    ----------
    name : str
        One of ``scenarios()``.

    Returns
    -------
    Scenario
        Read from memory by the code that reads a file: it runs from any
        folder and no file is read or written.
        ``stickleg.run(stickleg.scenario("switch_fb"))`` runs the paper's
        forward-to-backward switch.

    Raises
    ------
    ValueError
        For a name not shipped, listing the ones that are.
    """
    return Scenario(f"{name}.json", _shipped=name)


class Result:
    """A finished closed-loop run, held in memory.

    Attributes
    ----------
    t : numpy.ndarray, shape (n,)
        The output times [ms], as scipy's ``OdeResult.t``.
    y : numpy.ndarray, shape (n_states, n)
        The states in model order, as ``OdeResult.y``: one row per state
        of the model (``len(names)``; 48 for the paper's leg, 70 for the
        three-joint leg of models/extensions).
    names : list of str
        The state names (``y``'s rows), as the model's ``state_names``.
    units : list of str
        Their units.
    trace : dict of str to numpy.ndarray
        The columns of trace.csv: ``t_ms``, each joint's angle in degrees
        (``alpha_deg``, ``beta_deg``, then any further joint's, in the
        joints table's order), the states (views of ``y``'s rows), each
        muscle's modulus ``k_*``, each muscle's force ``F_*``, and
        ``trigger`` (the β signal, 0 or 1).
    column_units : dict of str to str
        Each trace column's unit.
    spikes : dict of str to numpy.ndarray
        Each motoneuron's spike onsets [ms], by name: two per joint of the
        joints table (four for the paper's leg, six for the three-joint).
    metrics : dict
        The step metrics (name -> mean, sd, n), as run.json has them.
    targets : list of dict
        The paper's targets with id, value, requirement and verdict.
    joint_metrics : dict of str to dict
        Each joint's step metrics by joint name (``"pr"``, ``"ld"``, a
        further joint's): the angle's extremes per step [deg] and, per
        muscle, its motoneuron's onsets per step, their share in stance and
        its burst onset phase, as run.json's ``joint_metrics`` has them.
    info : dict
        The whole run.json record (solver, statistics, provenance).
    legs : list of str
        A body's legs by name (``front``, …); empty for a leg's run. A
        body's columns and neurons carry their leg (``front.alpha_deg``,
        ``front.MN_pro``); ``leg(name)`` gives one leg's without it.
    body_steps : dict or None
        A body's steps per leg and the phases between legs, as run.json's
        ``body_steps`` (None for a leg's run, or without metrics).
    """

    def __init__(self, columns, data, spikes, record: str, units):
        columns = list(columns)
        self.units: List[str] = list(units)
        # t_ms, one angle in degrees per joint of the model's joints
        # table, then the states.
        first = 1
        while columns[first].endswith("_deg"):
            first += 1
        self.names: List[str] = columns[first:first + len(self.units)]
        self.y: np.ndarray = np.array(data[first:first + len(self.units)], dtype=float).reshape(len(self.units), -1)
        rows = {name: self.y[i] for i, name in enumerate(self.names)}
        self.trace: Dict[str, np.ndarray] = {
            c: rows[c] if c in rows else np.asarray(v, dtype=float) for c, v in zip(columns, data)
        }
        self.t: np.ndarray = self.trace["t_ms"]
        state_units = dict(zip(self.names, self.units))
        self.column_units: Dict[str, str] = {c: state_units.get(c) or _column_unit(c) for c in columns}
        self.spikes: Dict[str, np.ndarray] = {
            n: np.asarray(v, dtype=float) for n, v in spikes.items()
        }
        # What ran, as it ran: the arrays are read-only and the tables
        # read-only views, so `save` writes the data run.json describes and
        # nothing changed afterwards (copy an array to work on it).
        for array in [self.y, *self.trace.values(), *self.spikes.values()]:
            array.setflags(write=False)
        self.trace = types.MappingProxyType(self.trace)
        self.spikes = types.MappingProxyType(self.spikes)
        self._record = record
        self.info: Dict[str, Any] = json.loads(record)
        self.metrics: Dict[str, Any] = self.info.get("metrics", {})
        self.targets: List[Dict[str, Any]] = self.info.get("targets", [])
        self.joint_metrics: Dict[str, Dict[str, Any]] = {
            j["joint"]: j for j in self.info.get("joint_metrics", [])
        }
        body = self.info.get("model", {}).get("body")
        self.legs: List[str] = [leg["name"] for leg in body["legs"]] if body else []
        self.body_steps: Optional[Dict[str, Any]] = self.info.get("body_steps")

    def leg(self, name: str) -> Dict[str, Any]:
        """One leg of a body's run, its names without the leg's prefix.

        Parameters
        ----------
        name : str
            A leg of the body (``Result.legs``).

        Returns
        -------
        dict
            ``trace``: the leg's trace columns (``alpha_deg``, ``C1.V``,
            ``k_pro``, ``trigger``, …) with ``t_ms``; ``spikes``: its
            motoneurons' onsets [ms] (``MN_pro``, …); ``steps``: its entry
            of ``body_steps["legs"]`` (period, stance, swing [ms], duty
            factor), if the run measured them.
        """
        if name not in self.legs:
            raise ValueError(
                f"name: {name!r} is not a leg of this run (its legs: {', '.join(self.legs) or 'none, it ran one leg'})"
            )
        prefix = name + "."
        trace = {c[len(prefix):]: v for c, v in self.trace.items() if c.startswith(prefix)}
        trace["t_ms"] = self.t
        spikes = {n[len(prefix):]: v for n, v in self.spikes.items() if n.startswith(prefix)}
        steps = next((s for s in (self.body_steps or {}).get("legs", []) if s["leg"] == name), None)
        return {"trace": trace, "spikes": spikes, "steps": steps}

    def save(self, dir: "str | os.PathLike") -> str:
        """Write this run as the folder ``stickleg run --out`` writes.

        Parameters
        ----------
        dir : path-like
            The folder (created if missing; an earlier stickleg set there
            is replaced whole, other files are kept).

        Returns
        -------
        str
            The folder's path. Its trace.csv and spikes.csv are the bytes the
            command writes for the same run, through the same writers, and
            run.json lists their sha256: ``stickleg verify`` checks it.
        """
        _stickleg._save(os.fspath(dir), self._held("run"), self._record)
        return os.fspath(dir)

    def _held(self, label: str):
        """(label, header, columns, onsets): the run as compare takes it."""
        return (
            label,
            list(self.trace),
            [np.ascontiguousarray(v, dtype=float) for v in self.trace.values()],
            {n: v.tolist() for n, v in self.spikes.items()},
        )

    def to_pandas(self):
        """The trace as a table.

        Returns
        -------
        pandas.DataFrame
            One column per trace.csv column, indexed by t_ms [ms] (needs
            pandas).
        """
        import pandas as pd

        return pd.DataFrame(dict(self.trace)).set_index("t_ms")

    def to_xarray(self):
        """The trace as labelled arrays.

        Returns
        -------
        xarray.Dataset
            On the coordinate t_ms [ms], every variable's unit in its
            ``units`` attribute (needs xarray).
        """
        import xarray as xr

        t = ("t_ms", self.t, {"units": "ms"})
        data = {c: ("t_ms", v, {"units": self.column_units[c]}) for c, v in self.trace.items() if c != "t_ms"}
        return xr.Dataset(data, coords={"t_ms": t}, attrs={"scenario": self.info.get("scenario", {}).get("path", "")})

    def targets_frame(self):
        """The paper's targets as a table.

        Returns
        -------
        pandas.DataFrame
            One row per target, indexed by id (needs pandas); empty for a
            run that judges none.
        """
        import pandas as pd

        return pd.DataFrame(self.targets).set_index("id") if self.targets else pd.DataFrame()

    def target(self, id: str) -> Dict[str, Any]:
        """One of the paper's targets.

        Parameters
        ----------
        id : str
            The target's id, as in ``targets`` and REPORT.md.

        Returns
        -------
        dict
            Its id, value, requirement and verdict.

        Raises
        ------
        KeyError
            If this run has no target with that id.
        """
        for t in self.targets:
            if t["id"] == id:
                return t
        raise KeyError(id)

    def _summary(self):
        spikes = sum(len(v) for v in self.spikes.values())
        passed = sum(1 for t in self.targets if t.get("verdict") == "pass")
        return self.t.size, spikes, passed, len(self.targets)

    def __repr__(self) -> str:
        n, spikes, passed, targets = self._summary()
        end = f" to {self.t[-1]:g} ms" if n else ""
        return f"<stickleg.Result: {n} rows{end}, {spikes} spike onsets, {passed} of {targets} targets pass>"

    def _repr_html_(self) -> str:
        import html

        n, spikes, passed, targets = self._summary()
        rows = "".join(
            f"<tr><td>{html.escape(t['id'])}</td><td>{html.escape(str(t.get('shown', t.get('value'))))}</td>"
            f"<td>{html.escape(str(t.get('verdict')))}</td></tr>"
            for t in self.targets
        )
        end = f"{self.t[-1]:g} ms" if n else "0 ms"
        head = f"<p><b>stickleg.Result</b>: {n} rows to {end}, {spikes} spike onsets, {passed} of {targets} targets pass</p>"
        table = f"<table><tr><th>target</th><th>value</th><th>verdict</th></tr>{rows}</table>" if rows else ""
        return head + table


def _column_unit(column: str) -> str:
    """The unit of a trace column that is not a state (a body's carry their
    leg: ``front.k_pro``)."""
    own = column.rsplit(".", 1)[-1]
    if column == "t_ms":
        return "ms"
    if own.endswith("_deg"):
        return "deg"
    if own.startswith("k_"):
        return "mN/mm^2"
    if own.startswith("F_"):
        return "mN"
    return "1"


def run(
    path: "str | os.PathLike | Scenario | Dict[str, Any]",
    t_end_ms: Optional[float] = None,
    rtol: Optional[float] = None,
    atol: Optional[float] = None,
    dt_ms: float = 0.5,
    *,
    solver: Optional[str] = None,
    method: Optional[str] = None,
    nonlinear: Optional[str] = None,
    linear_solver: Optional[str] = None,
    jacobian: Optional[str] = None,
    anderson: int = 0,
    instance: Sequence[str] = (),
    lead_ms: Optional[float] = None,
    joint_restart: bool = True,
    atol_mv: Optional[float] = None,
    atol_gate: Optional[float] = None,
    atol_rad: Optional[float] = None,
    atol_rad_s: Optional[float] = None,
    max_steps: int = 100_000,
    overrides: Optional[Dict[str, float]] = None,
    out: "str | os.PathLike | None" = None,
) -> Result:
    """Runs a scenario as ``stickleg run`` does, held in memory.

    Parameters
    ----------
    path : path-like, Scenario or dict
        A scenario file; a model file (run with the default forward
        scenario); a ``Scenario``, e.g. ``stickleg.scenario("forward")``; or
        a dict with a scenario file's keys, checked as a file is (its
        ``model`` a path from the working folder, or the built-in model if
        it names none).
    t_end_ms : float, optional
        The run's end [ms]; default the scenario's.
    rtol : float, optional
        Relative tolerance; default the setup's (docs/performance.md,
        "Choosing a solver").
    atol : float, optional
        Absolute tolerance of every state; or per kind ``atol_mv`` [mV],
        ``atol_gate`` [1], ``atol_rad`` [rad], ``atol_rad_s`` [rad/s].
    dt_ms : float
        The output step of the trace [ms].
    solver : {"partitioned", "monolithic"}, optional
        Partitioned (the default): the network on CVODE, the motoneurons
        and joints on ARKODE's explicit Runge-Kutta stepper, unless a CVODE
        setup (``method``, ``nonlinear``, ``anderson``, ``linear_solver``,
        ``jacobian``) is named, which then applies to every instance.
    method : {"adams", "bdf"}, optional
    nonlinear : {"fixed-point", "newton"}, optional
    linear_solver : {"dense", "klu"}, optional
    jacobian : {"analytic", "finite-difference"}, optional
    anderson : int
        Anderson acceleration depth of fixed-point iteration.
    instance : list of str
        ``KIND=SETUP`` strings, one instance kind's setup each (partitioned):
        ``"joints=bdf+newton+dense"``, or ``"motoneurons=erk8@30"`` for
        ARKODE's explicit Runge-Kutta of order 8 at 30 times the common
        tolerances (the default is order 5, at 30 times for the
        motoneurons and 1 for the joints).
    lead_ms : float, optional
        The network's lead over the followers [ms, default 5] (partitioned).
    joint_restart : bool
        Restart the joints' integrators at each muscle onset (partitioned).
    max_steps : int
        CVODE's step limit per output interval.
    overrides : dict of str to float, optional
        Numbers of the model or scenario file changed for this run, by the
        paths a batch spec varies (docs/studies.md), e.g.
        ``{"drives.gapp3.g": 0.4, "neurons.IN2.parameters.g_NaP": 5.0,
        "commands[1].t_ms": 6000}``; both files are checked again with the
        changes, and run.json records the changed files and their hashes.
    out : path-like, optional
        If given, the folder gets exactly what ``stickleg run --out``
        writes (trace.csv, spikes.csv and run.json listing their sha256),
        swapped in whole when the run ends; ``stickleg verify``,
        :func:`view` and :func:`compare` take it. Otherwise no file is
        written.

    Every solver choice of the command is a keyword spelt as its flag
    without the dashes (``--linear-solver klu`` is ``linear_solver="klu"``);
    a choice not made takes the command's default.

    Returns
    -------
    Result
        The trace, the spike onsets, the metrics, the targets and the
        run's record.

    Raises
    ------
    ModelError
        A ValueError, for a model or scenario file, with ``.file`` and the
        JSON ``.path``.
    ValueError
        Any other bad argument, naming it, before any work.
    SolverError
        A RuntimeError, when CVODE fails, with its ``.flag`` and the time
        reached, ``.t_ms`` [ms].

    Notes
    -----
    The GIL is released while CVODE integrates, so runs in threads use
    every core. Run warnings (e.g. a command after the end) come through
    ``warnings.warn`` as ``RunWarning``.
    """
    if isinstance(instance, (str, bytes)):
        raise TypeError(
            f"instance: must be a list of KIND=SETUP strings, got the string {instance!r}; "
            f"write [{instance!r}]"
        )
    if isinstance(anderson, bool) or not isinstance(anderson, (int, np.integer)) or anderson < 0:
        raise ValueError(f"anderson: must be a whole number >= 0, got {anderson!r}")
    shipped = path.shipped if isinstance(path, Scenario) else None
    scenario_text = None
    if isinstance(path, Scenario):
        path = path.path
    elif isinstance(path, dict):
        spec = dict(path)
        builtin = "model" not in spec
        if builtin:
            spec["model"] = "leg.json"
        scenario_text = (json.dumps(spec), builtin)
        path = "scenario (dict)"
    out = _stickleg._run(
        os.fspath(path), t_end_ms, dt_ms, solver=solver, method=method, nonlinear=nonlinear,
        linear_solver=linear_solver, jacobian=jacobian, anderson=anderson, instance=list(instance),
        lead_ms=lead_ms, joint_restart=joint_restart, rtol=rtol, atol=atol, atol_mv=atol_mv,
        atol_gate=atol_gate, atol_rad=atol_rad, atol_rad_s=atol_rad_s, max_steps=max_steps,
        shipped=shipped, out=None if out is None else os.fspath(out), scenario_text=scenario_text,
        overrides=_overrides(overrides),
    )
    *result, run_warnings = out
    for message in run_warnings:
        warnings.warn(message, RunWarning, stacklevel=2)
    return Result(*result)


def _overrides(overrides: Optional[Dict[str, float]]) -> List[tuple]:
    """``overrides`` as (path, value) pairs, each key a str and each value
    a real number (a bool is not one), or a TypeError naming the entry."""
    if overrides is None:
        return []
    if not isinstance(overrides, dict):
        raise TypeError(f"overrides: must be a dict of path -> number, got {type(overrides).__name__}")
    pairs = []
    for path, value in overrides.items():
        if not isinstance(path, str):
            raise TypeError(f"overrides: a key must be a path (str), got {path!r}")
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise TypeError(f"overrides[{path!r}]: must be a number, got {value!r}")
        pairs.append((path, float(value)))
    return pairs


def _export_source(scenario):
    """(path, shipped name) of a scenario given as a path or a ``Scenario``."""
    if isinstance(scenario, Scenario):
        return os.fspath(scenario.path), scenario.shipped
    return os.fspath(scenario), None


def export_sbml(scenario, out=None, *, omex=None, rtol: float = 1e-10, atol: float = 1e-10,
                dt_ms: float = 0.5, t_end_ms: Optional[float] = None) -> None:
    """``stickleg export sbml``: the scenario's model, start and commands as
    SBML Level 3 Version 1, and optionally a COMBINE archive with its SED-ML.

    Parameters
    ----------
    scenario : path-like or Scenario
        A scenario file, or a ``Scenario`` (``stickleg.scenario("forward")``).
    out : path-like, optional
        The SBML file to write.
    omex : path-like, optional
        The COMBINE archive (SBML and SED-ML) to write; ``out``, ``omex`` or
        both must be given.
    rtol, atol : float
        The SED-ML time course's tolerances.
    dt_ms : float
        Its output step [ms].
    t_end_ms : float, optional
        Its end [ms]; the scenario's by default.

    Raises
    ------
    ValueError
        Naming the argument, before anything is written (the same checks as
        the command: a file that is the scenario, two outputs that are one
        file, a time course beyond the limits of a run).
    OSError
        When writing fails; no file is left half-written.
    """
    path, shipped = _export_source(scenario)
    _stickleg._export_sbml(path, None if out is None else os.fspath(out),
                           None if omex is None else os.fspath(omex), rtol, atol, dt_ms, t_end_ms,
                           shipped=shipped)


def export_neuron(scenario, out, *, replace_other_kind: bool = False) -> None:
    """``stickleg export neuron``: the scenario's model as NMODL mechanisms,
    ``model.json`` and ``build.py`` for NEURON, as the folder ``out``
    (written whole, then swapped in; files you keep there stay).

    Parameters
    ----------
    scenario : path-like or Scenario
        A scenario file, or a ``Scenario``.
    out : path-like
        The folder.
    replace_other_kind : bool
        Replace a folder that holds a stickleg set of another kind (a run,
        say); refused by default.

    Raises
    ------
    ValueError
        Naming the argument, before anything is written.
    OSError
        When writing fails.
    """
    path, shipped = _export_source(scenario)
    _stickleg._export_neuron(path, os.fspath(out), replace_other_kind, shipped=shipped)


def view(
    run_dir: "str | os.PathLike",
    out: "str | os.PathLike | None" = None,
    *,
    from_ms: Optional[float] = None,
    to_ms: Optional[float] = None,
    step_ms: float = 1.0,
) -> str:
    """Write the animated HTML page of a run folder, as ``stickleg view``.

    Parameters
    ----------
    run_dir : path-like
        A folder ``stickleg run --out`` or ``stickleg.run(..., out=...)``
        wrote.
    out : path-like, optional
        The page to write (default ``run_dir/view.html``).
    from_ms, to_ms : float, optional
        The time window shown [ms] (default: the whole run).
    step_ms : float
        The page's frame step [ms] (> 0).

    Returns
    -------
    str
        The path of the page written.
    """
    path, _ = _stickleg._view(
        os.fspath(run_dir), None if out is None else os.fspath(out), from_ms, to_ms, step_ms
    )
    return path


def compare(
    reference: "os.PathLike[str] | str | Result",
    other: "os.PathLike[str] | str | Result",
    rtol: float = 1e-3,
    atol: float = 1e-3,
    onset_tol_ms: float = 0.1,
    allow_partial: bool = False,
) -> Dict[str, Any]:
    """Compare two traces or two spike files, as ``stickleg compare`` does,
    or two runs held in memory.

    Parameters
    ----------
    reference, other : path-like or Result
        Two ``trace.csv`` files (first column ``t_ms``) or two ``spikes.csv``
        files (``neuron,t_ms``); ``other`` is interpolated at the
        reference's times. Or two :class:`Result` objects of
        :func:`run`: their traces and their spike onsets are compared, no
        file is written.
    rtol : float
        Relative tolerance of trace values (>= 0).
    atol : float
        Absolute tolerance of trace values, in each column's unit (> 0).
    onset_tol_ms : float
        Largest allowed difference of matching spike onsets [ms] (>= 0).
    allow_partial : bool
        Accept an ``other`` trace that covers only part of the reference's
        time range.

    Returns
    -------
    dict
        For files, the report ``stickleg compare --json`` prints (per
        column or per neuron); for two Results, ``{"trace": ..., "spikes":
        ..., "pass": ...}`` with both reports. Built in Rust; ``pass`` says
        whether everything is within tolerance.

    Raises
    ------
    ValueError
        A tolerance out of range (named as the argument, e.g. ``atol``), an
        unreadable file, or files of two kinds.
    TypeError
        A Result compared with a path.
    RuntimeError
        A file of an output folder whose folder is not one run's set.
    """
    held = [isinstance(x, Result) for x in (reference, other)]
    if any(held):
        if not all(held):
            raise TypeError("reference, other: compare two Results or two paths, not one of each")
        traces, spikes, passed = _stickleg._compare_runs(
            reference._held("reference"), other._held("other"), rtol, atol, onset_tol_ms, allow_partial
        )
        return {"trace": traces, "spikes": spikes, "pass": passed}
    report, passed, notes = _stickleg._compare(
        os.fspath(reference), os.fspath(other), rtol, atol, onset_tol_ms, allow_partial
    )
    for message in notes:
        warnings.warn(message, RunWarning, stacklevel=2)
    report["pass"] = passed
    return report
