"""pead's exceptions: one small tree, raised by the native core and by the Python layer.

``PeadError`` is the base; ``ConfigError`` (unknown or invalid field, ``num_envs`` or ``threads`` below 1, a seed outside
[0, 2**64); named in the message), ``ActionError`` (NaN/inf, wrong shape or dtype; names the env
index), ``ResetNeeded`` (step before the first reset, or after the episode ended), ``ClosedError`` (env used after ``close()``), ``SimulationError``
(non-finite physics, a bug to report).
"""

from pead._native import (
    ActionError,
    ClosedError,
    ConfigError,
    PeadError,
    ResetNeeded,
    SimulationError,
)

__all__ = [
    "ActionError",
    "ClosedError",
    "ConfigError",
    "PeadError",
    "ResetNeeded",
    "SimulationError",
]
