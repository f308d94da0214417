"""pead's exceptions: one small tree, raised by the native core and by the Python layer.

``PeadError`` is the base; ``ConfigError`` (unknown or invalid field, named in the message),
``ActionError`` (NaN/inf, wrong shape or dtype; names the env index), ``ResetNeeded`` (step
after the episode ended), ``ClosedError`` (env used after ``close()``), ``SimulationError``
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
