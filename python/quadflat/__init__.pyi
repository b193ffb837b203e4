from dataclasses import dataclass
from os import PathLike
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__all__ = ["Column", "Plan", "Reference", "Run", "Scenario", "flat_map", "identify", "plan", "presets", "reference", "run", "sweep"]

def presets() -> List[str]: ...

class Scenario:
    def __init__(self, json_text: str) -> None: ...
    @classmethod
    def preset(cls, name: str) -> Scenario: ...
    @classmethod
    def from_json(cls, text: str) -> Scenario: ...
    @classmethod
    def load(cls, path: Union[str, PathLike[str]]) -> Scenario: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    @property
    def name(self) -> str: ...
    @property
    def model(self) -> str: ...
    def set(self, path: str, value: Any) -> Scenario: ...
    def with_set(self, changes: Mapping[str, Any]) -> Scenario: ...
    def validate(self) -> Scenario: ...

ScenarioLike = Union[Scenario, str]

@dataclass(frozen=True)
class Column:
    name: str
    unit: str
    meaning: str

class _Table:
    schema: List[Column]
    columns: Dict[str, npt.NDArray[np.float64]]
    def __len__(self) -> int: ...
    def to_pandas(self) -> Any: ...

class Run(_Table):
    summary: Dict[str, Any]
    @property
    def status(self) -> str: ...

class Reference(_Table): ...

def run(scenario: ScenarioLike, set: Optional[Mapping[str, Any]] = ...) -> Run: ...
def reference(scenario: ScenarioLike, dt: float = ...) -> Reference: ...
class Plan:
    info: Dict[str, Any]
    def evaluate(self, t: npt.ArrayLike, derivative: int = ...) -> npt.NDArray[np.float64]: ...
    def yaw(self, t: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def __getitem__(self, key: str) -> Any: ...

def plan(scenario: ScenarioLike) -> Plan: ...
def identify(scenario: ScenarioLike, params: Sequence[str] = ..., max_runs: int = ...) -> Dict[str, Any]: ...
def flat_map(
    scenario: ScenarioLike,
    pos: npt.ArrayLike,
    vel: Optional[npt.ArrayLike] = ...,
    acc: Optional[npt.ArrayLike] = ...,
    jerk: Optional[npt.ArrayLike] = ...,
    snap: Optional[npt.ArrayLike] = ...,
    yaw: Optional[npt.ArrayLike] = ...,
    yaw_rate: Optional[npt.ArrayLike] = ...,
    yaw_acc: Optional[npt.ArrayLike] = ...,
    t: Optional[npt.ArrayLike] = ...,
) -> Reference: ...
def sweep(
    scenario: ScenarioLike,
    grid: Optional[Mapping[str, Iterable[Any]]] = ...,
    *,
    variants: Optional[Iterable[Mapping[str, Any]]] = ...,
    jobs: int = ...,
    backend: str = ...,
    address: Optional[str] = ...,
    client: Any = ...,
    batch_size: int = ...,
    progress: bool = ...,
) -> List[Dict[str, Any]]: ...
