"""Type stubs of springnet (see the docstrings in __init__.py for the full text)."""

import os
from typing import Any, Dict, Iterable, List, Literal, Optional, Union, overload

import numpy as np
import numpy.typing as npt

_Path = Union[str, "os.PathLike[str]"]
_Method = Literal["implicit-euler", "newmark", "forward-euler", "symplectic-euler", "verlet"]
_Array = npt.NDArray[np.float64]

__version__: str

class InputError(ValueError):
    """Bad input; the message names the file and line (or the setting)."""

class SpringnetWarning(UserWarning):
    """What the CLI prints as `warning: …` (a node with no spring, an unheld part)."""

class SolverError(RuntimeError):
    """A step failed (also halved) or the run diverged."""

    step: int
    time: float
    residual_history: List[float]
    likely_cause: Optional[str]
    kind: Literal["step", "diverged", "interrupted", "output"]
    result: "Result"

class Network:
    dim: int
    spring_count: int
    free_dofs: int
    warnings: List[str]
    def __init__(
        self,
        positions: npt.ArrayLike,
        springs: npt.ArrayLike,
        fixed: Iterable[int] = ...,
        mass: Optional[float] = ...,
        masses: Optional[npt.ArrayLike] = ...,
        gravity: Optional[Iterable[float]] = ...,
        **scenario: Any,
    ) -> None: ...
    @classmethod
    def from_files(
        cls,
        nodes: _Path,
        springs: _Path,
        fixed: Iterable[int] = ...,
        mass: Optional[float] = ...,
        masses: Optional[_Path] = ...,
        gravity: Optional[Iterable[float]] = ...,
        **scenario: Any,
    ) -> "Network": ...
    def scenario(self, **settings: Any) -> Dict[str, Any]: ...
    @property
    def positions(self) -> _Array: ...
    @property
    def masses(self) -> _Array: ...
    @property
    def node_count(self) -> int: ...
    @property
    def fixed(self) -> List[int]: ...

class Result:
    t: _Array
    x: _Array
    v: _Array
    energy: Dict[str, _Array]
    reactions: Dict[str, _Array]
    contacts: Dict[str, _Array]
    broken: Dict[str, npt.NDArray[Any]]
    summary: Dict[str, Any]
    def __len__(self) -> int: ...

class Simulation:
    network: Optional[Network]
    def __init__(
        self,
        net: Network,
        method: _Method = ...,
        dt: Optional[float] = ...,
        *,
        tolerance: float = ...,
        max_iterations: int = ...,
        beta: float = ...,
        gamma: float = ...,
        damping: float = ...,
        max_halvings: int = ...,
        reuse_factorization: Literal["auto", "always", "never"] = ...,
        linear_solver: Literal["cholesky", "cg"] = ...,
        every: int = ...,
        energy: bool = ...,
        **scenario: Any,
    ) -> None: ...
    def step(self, n: int = ...) -> None: ...
    def run(self, t_end: float, every: Optional[int] = ...) -> Result: ...
    @property
    def t(self) -> float: ...
    @t.setter
    def t(self, value: float) -> None: ...
    @property
    def dt(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def x(self) -> _Array: ...
    @x.setter
    def x(self, value: npt.ArrayLike) -> None: ...
    @property
    def v(self) -> _Array: ...
    @v.setter
    def v(self, value: npt.ArrayLike) -> None: ...
    @property
    def warnings(self) -> List[str]: ...

def run(
    nodes: Optional[_Path] = ...,
    springs: Optional[_Path] = ...,
    *,
    network: Optional[Network] = ...,
    fixed: Iterable[int] = ...,
    mass: Optional[float] = ...,
    masses: Optional[_Path] = ...,
    gravity: Optional[Iterable[float]] = ...,
    dt: float,
    t_end: float,
    method: _Method = ...,
    every: int = ...,
    **settings: Any,
) -> Result: ...
def run_scenario(path: _Path, out: Optional[_Path] = ..., force: bool = ...) -> Result: ...
@overload
def equilibrium(net: Network, full: Literal[False] = ..., **settings: Any) -> _Array: ...
@overload
def equilibrium(net: Network, full: Literal[True], **settings: Any) -> Dict[str, Any]: ...
def info(net: Network) -> Dict[str, Any]: ...
def spring_gradient(xi: npt.ArrayLike, xj: npt.ArrayLike, l: float, k: float) -> _Array: ...
def spring_hessian(xi: npt.ArrayLike, xj: npt.ArrayLike, l: float, k: float) -> _Array: ...
