"""Type stubs of the boundwatch package (the classes are implemented in Rust)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float], Sequence[Sequence[float]]]
PathLike = Union[str, "os.PathLike[str]"]
BytesLike = Union[bytes, bytearray, memoryview, Any]
F64 = npt.NDArray[np.float64]
Flags = npt.NDArray[np.bool_]

class InputError(ValueError):
    """An invalid input; the message starts with the file and key path or the argument."""

    at: str
    problem: str

class DesignError(ValueError):
    """The observer gain could not be designed or verified."""

    condition: str

class Network:
    """A dense feed-forward network with monotone activations."""

    @property
    def inputs(self) -> int: ...
    @property
    def outputs(self) -> int: ...
    @property
    def layers(self) -> List[Tuple[int, int, str]]: ...
    def eval(self, z: ArrayLike) -> F64: ...
    def bounds(
        self, lower: ArrayLike, upper: ArrayLike, method: str = "ibp", precision: str = "f64"
    ) -> Tuple[F64, F64]: ...
    def to_json(self) -> str: ...

def load_network(source: Union[PathLike, BytesLike], format: Optional[str] = None) -> Network:
    """A network from a path (.json, .onnx, .nnet) or from bytes / a BytesIO (ONNX by default)."""

def bounds(
    network: Network, lower: ArrayLike, upper: ArrayLike, method: str = "ibp", precision: str = "f64"
) -> Tuple[F64, F64]:
    """Sound output bounds over the box [lower, upper] (k, or B x k for a batch of boxes).

    precision="f64": the real-valued network with its file's weights; "f32": every float32
    evaluation of it (any summation order, with or without FMA, float32 tanh/sigmoid).
    """

class Gain:
    """A verified observer gain L with its certificate."""

    @staticmethod
    def verify(system: "System", matrix: ArrayLike) -> "Gain": ...
    @property
    def matrix(self) -> F64: ...
    @property
    def ao(self) -> F64: ...
    @property
    def rho(self) -> Optional[float]: ...
    @property
    def spectral_radius(self) -> float: ...
    @property
    def certificate(self) -> Dict[str, Any]: ...

class Simulation:
    """The outcome of System.simulate: time series (T rows) and containment counts."""

    time: F64
    truth: F64
    measured: F64
    lower: F64
    upper: F64
    open_lower: F64
    open_upper: F64
    violations: int
    open_violations: int
    mean_width: float
    mean_width_ratio: float

class System:
    """A validated system file: plant, network, bounds, design method, safety constraints."""

    @staticmethod
    def load(path: PathLike, network: Union[None, PathLike, Network, BytesLike] = None) -> "System": ...
    @staticmethod
    def from_toml(
        text: str, base_dir: PathLike = ".", network: Union[None, PathLike, Network, BytesLike] = None
    ) -> "System": ...
    @property
    def name(self) -> str: ...
    @property
    def n(self) -> int: ...
    @property
    def p(self) -> int: ...
    @property
    def m(self) -> int: ...
    @property
    def ts(self) -> float: ...
    @property
    def state_names(self) -> List[str]: ...
    @property
    def output_names(self) -> List[str]: ...
    @property
    def constraint_names(self) -> List[str]: ...
    @property
    def A(self) -> F64: ...
    @property
    def B(self) -> F64: ...
    @property
    def C(self) -> F64: ...
    @property
    def E(self) -> F64: ...
    @property
    def bounds(self) -> Dict[str, Tuple[F64, F64]]: ...
    @property
    def network(self) -> Network: ...
    def design(self) -> Gain: ...
    def next_state(
        self,
        x: ArrayLike,
        y: ArrayLike,
        u: Optional[ArrayLike] = None,
        d: Optional[ArrayLike] = None,
        w: Optional[ArrayLike] = None,
    ) -> F64: ...
    def simulate(self, steps: Optional[int] = None, gain: Optional[Gain] = None) -> Simulation: ...

class Step:
    """One observer step: state, predicted state and output intervals, fault flags."""

    _fields: Tuple[str, ...]
    @property
    def x_lower(self) -> F64: ...
    @property
    def x_upper(self) -> F64: ...
    @property
    def x_pred_lower(self) -> F64: ...
    @property
    def x_pred_upper(self) -> F64: ...
    @property
    def y_pred_lower(self) -> F64: ...
    @property
    def y_pred_upper(self) -> F64: ...
    @property
    def y_lower(self) -> F64: ...
    @property
    def y_upper(self) -> F64: ...
    @property
    def faults(self) -> Flags: ...
    def _asdict(self) -> Dict[str, npt.NDArray[Any]]: ...

class Run:
    """Observer.run's result: the Step fields over T steps (T x n or T x p arrays)."""

    _fields: Tuple[str, ...]
    x_lower: F64
    x_upper: F64
    x_pred_lower: F64
    x_pred_upper: F64
    y_pred_lower: F64
    y_pred_upper: F64
    y_lower: F64
    y_upper: F64
    faults: Flags
    def __len__(self) -> int: ...
    def _asdict(self) -> Dict[str, npt.NDArray[Any]]: ...

class Observer:
    """The interval observer of a system with a verified gain."""

    def __init__(self, system: System, gain: Gain, refine: Optional[bool] = None) -> None: ...
    def step(self, y: ArrayLike, u_lower: Optional[ArrayLike] = None, u_upper: Optional[ArrayLike] = None) -> Step: ...
    def step_without_measurement(
        self, u_lower: Optional[ArrayLike] = None, u_upper: Optional[ArrayLike] = None
    ) -> Step: ...
    def run(self, Y: ArrayLike, U_lower: Optional[ArrayLike] = None, U_upper: Optional[ArrayLike] = None) -> Run: ...
    def reset(self) -> None: ...
    @property
    def steps(self) -> int: ...
    @property
    def state(self) -> Tuple[F64, F64]: ...

class Monitor:
    """Verdicts, alerts and fault flags of a system's safety constraints."""

    def __init__(self, system: System) -> None: ...
    @property
    def constraint_names(self) -> List[str]: ...
    def evaluate(self, step: Step) -> Dict[str, Any]: ...

class Runtime:
    """The per-sample run-time monitor: update(t, y, u) -> record dict."""

    def __init__(self, system: System, gain: Gain, refine: Optional[bool] = None) -> None: ...
    def update(self, t: float, y: ArrayLike, u: Optional[ArrayLike] = None) -> Dict[str, Any]: ...
