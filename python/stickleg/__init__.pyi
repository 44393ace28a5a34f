import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt
import scipy.sparse

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float]]

__version__: str

def sundials_version() -> str: ...

class ModelError(ValueError):
    file: str
    path: Optional[str]

class RunWarning(UserWarning): ...

class SolverError(RuntimeError):
    flag: Optional[str]
    t_ms: Optional[float]

class Coupling:
    def onset(self, neuron: str, t_ms: float) -> bool: ...
    def moduli(self, t_ms: float) -> Dict[str, float]: ...
    def next_ap_end(self, t_ms: float) -> Optional[float]: ...
    @property
    def last_onset_ms(self) -> float: ...
    def copy(self) -> "Coupling": ...
    def __copy__(self) -> "Coupling": ...
    def __deepcopy__(self, memo: object) -> "Coupling": ...

class Model:
    def __init__(self, path: Optional[Union[str, os.PathLike[str]]] = ...) -> None: ...
    @property
    def state_names(self) -> List[str]: ...
    @property
    def state_units(self) -> List[str]: ...
    @property
    def input_names(self) -> List[str]: ...
    @property
    def label(self) -> str: ...
    @property
    def spike_threshold_mv(self) -> float: ...
    @property
    def ap_duration_ms(self) -> float: ...
    @property
    def beta_trigger_deg(self) -> float: ...
    @property
    def motoneuron_index(self) -> Dict[str, int]: ...
    @property
    def alpha_index(self) -> int: ...
    def initial_state(self, alpha0_deg: float = ..., beta0_deg: float = ...) -> npt.NDArray[np.float64]: ...
    def rhs(self, t_ms: float, y: ArrayLike, inputs: Dict[str, float]) -> npt.NDArray[np.float64]: ...
    def rhs_fn(self, inputs: Dict[str, float]) -> Callable[[float, ArrayLike], npt.NDArray[np.float64]]: ...
    def jacobian(self, t_ms: float, y: ArrayLike, inputs: Dict[str, float]) -> scipy.sparse.csc_array: ...
    def coupling(
        self, k0: Optional[Dict[str, float]] = ..., alpha0_deg: float = ..., beta0_deg: float = ...
    ) -> Coupling: ...

class Scenario:
    path: Union[str, os.PathLike[str]]
    name: str
    shipped: Optional[str]
    model: Model
    t_end_ms: float
    commands: List[Dict[str, Any]]
    y0: npt.NDArray[np.float64]
    k0: Optional[Dict[str, float]]
    alpha0_deg: float
    beta0_deg: float
    def __init__(self, path: Union[str, os.PathLike[str]]) -> None: ...
    def coupling(self) -> Coupling: ...

class Result:
    t: npt.NDArray[np.float64]
    y: npt.NDArray[np.float64]
    names: List[str]
    units: List[str]
    trace: Dict[str, npt.NDArray[np.float64]]
    column_units: Dict[str, str]
    spikes: Dict[str, npt.NDArray[np.float64]]
    metrics: Dict[str, Any]
    targets: List[Dict[str, Any]]
    info: Dict[str, Any]
    joint_metrics: Dict[str, Dict[str, Any]]
    legs: List[str]
    body_steps: Optional[Dict[str, Any]]
    def leg(self, name: str) -> Dict[str, Any]: ...
    def to_pandas(self) -> Any: ...
    def to_xarray(self) -> Any: ...
    def targets_frame(self) -> Any: ...
    def target(self, id: str) -> Dict[str, Any]: ...
    def save(self, dir: Union[str, os.PathLike[str]]) -> str: ...
    def _repr_html_(self) -> str: ...

def scenarios() -> List[str]: ...
def scenario(name: str) -> Scenario: ...
def models_dir() -> str: ...
def run(
    path: Union[str, os.PathLike[str], Scenario, Dict[str, Any]],
    t_end_ms: Optional[float] = ...,
    rtol: Optional[float] = ...,
    atol: Optional[float] = ...,
    dt_ms: float = ...,
    *,
    solver: Optional[str] = ...,
    method: Optional[str] = ...,
    nonlinear: Optional[str] = ...,
    linear_solver: Optional[str] = ...,
    jacobian: Optional[str] = ...,
    anderson: int = ...,
    instance: Sequence[str] = ...,
    lead_ms: Optional[float] = ...,
    joint_restart: bool = ...,
    atol_mv: Optional[float] = ...,
    atol_gate: Optional[float] = ...,
    atol_rad: Optional[float] = ...,
    atol_rad_s: Optional[float] = ...,
    max_steps: int = ...,
    overrides: Optional[Dict[str, float]] = ...,
    out: Optional[Union[str, os.PathLike[str]]] = ...,
) -> Result: ...
def export_sbml(
    scenario: Union[str, "os.PathLike[str]", Scenario],
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    *,
    omex: Optional[Union[str, "os.PathLike[str]"]] = None,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    dt_ms: float = 0.5,
    t_end_ms: Optional[float] = None,
) -> None: ...
def export_neuron(
    scenario: Union[str, "os.PathLike[str]", Scenario],
    out: Union[str, "os.PathLike[str]"],
    *,
    replace_other_kind: bool = False,
) -> None: ...
def view(
    run_dir: Union[str, os.PathLike[str]],
    out: Optional[Union[str, os.PathLike[str]]] = ...,
    *,
    from_ms: Optional[float] = ...,
    to_ms: Optional[float] = ...,
    step_ms: float = ...,
) -> str: ...
def compare(
    reference: Union[str, os.PathLike[str], Result],
    other: Union[str, os.PathLike[str], Result],
    rtol: float = ...,
    atol: float = ...,
    onset_tol_ms: float = ...,
    allow_partial: bool = ...,
) -> Dict[str, Any]: ...
