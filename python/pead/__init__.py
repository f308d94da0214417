"""pead: a Rust/Rapier simulator of the PEAD paper's three-peg assembly task, with gymnasium
environments (``pead/ThreePegAssembly-v0``, ``pead/ThreePegAssemblyHard-v0`` and, for the
record, ``pead/ThreePegAssemblyIsotropic-v0``: the pre-0.2 plant)."""

import gymnasium

from pead import _cpu

_cpu.check()  # before the native extension loads: a CPU without its level would die of SIGILL

from pead.config import PeadConfig  # noqa: E402
from pead.envs import AssemblyEnv, AssemblyVecEnv  # noqa: E402
from pead.errors import ActionError, ClosedError, ConfigError, PeadError, ResetNeeded, SimulationError  # noqa: E402

__version__ = "0.1.0"

for _id, _preset in (("pead/ThreePegAssembly-v0", "paper"), ("pead/ThreePegAssemblyHard-v0", "hard"),
                     ("pead/ThreePegAssemblyIsotropic-v0", "paper-isotropic")):
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point="pead.envs:AssemblyEnv",
            vector_entry_point="pead.envs:AssemblyVecEnv",
            kwargs={"preset": _preset},
        )

__all__ = [
    "ActionError",
    "AssemblyEnv",
    "AssemblyVecEnv",
    "ClosedError",
    "ConfigError",
    "PeadConfig",
    "PeadError",
    "ResetNeeded",
    "SimulationError",
]
