"""RL agents, one readable file per algorithm, and ``ALGOS``, the one registry of learners
(rl-baselines3-zoo's pattern): the CLI, evaluation and sweeps look a learner up here and never
compare its name. A new learner is one file that defines ``ALGO`` and one line below."""

from pead.agents import ars, ddpg, ppo, sac, td3
from pead.agents.registry import Algo
from pead.errors import ConfigError

ALGOS: dict[str, Algo] = {a.name: a for a in (
    ddpg.ALGO,
    ppo.ALGO,
    td3.ALGO,
    sac.ALGO,
    ars.ALGO,
)}


def get(name: str) -> Algo:
    """The registry entry of ``name``; an unknown one is a ``ConfigError`` listing the known."""
    try:
        return ALGOS[name]
    except KeyError:
        raise ConfigError(f"invalid config: algo `{name}` (use one of {', '.join(sorted(ALGOS))})") from None


__all__ = ["ALGOS", "Algo", "get"]
