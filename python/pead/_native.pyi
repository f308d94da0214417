"""Type stubs of the native core (checked by ``mypy.stubtest`` in the test suite)."""

from typing import Any, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "ActionError",
    "ClosedError",
    "ConfigError",
    "PeadError",
    "ResetNeeded",
    "SimulationError",
    "VecSim",
    "action_mapping",
    "config_keys",
    "paper_action_mapping",
    "preset_config",
]

class PeadError(Exception): ...
class ConfigError(PeadError): ...
class ActionError(PeadError): ...
class ResetNeeded(PeadError): ...
class ClosedError(PeadError): ...
class SimulationError(PeadError): ...

def preset_config(preset: str = "paper") -> dict[str, Any]: ...
def config_keys() -> list[str]: ...
def action_mapping(f: npt.NDArray[np.float64]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def paper_action_mapping() -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...

@final
class VecSim:
    def __new__(
        cls,
        num_envs: int,
        threads: int = 1,
        preset: str = "paper",
        overrides: dict[str, Any] | None = None,
    ) -> VecSim: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def closed(self) -> bool: ...
    def reset(self, seeds: list[int]) -> npt.NDArray[np.float64]: ...
    def step(
        self, actions: npt.NDArray[np.floating[Any]], autoreset: bool = True
    ) -> tuple[
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, npt.NDArray[Any]],
    ]: ...
    def peg_poses(self) -> npt.NDArray[np.float64]: ...
    def close(self) -> None: ...
