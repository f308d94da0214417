"""``Algo``, one registry entry: what the CLI, evaluation and sweeps need of a learner, and the
one reader and writer of its hyperparameter profiles.

Profiles (``pead.learn.settings.PROFILES``): ``paper`` is the config dataclass's defaults, the
paper's values; ``tuned`` is the ``[ALGO]`` table of ``profiles.toml`` beside this file (package
data), written by ``pead tune --write-profile`` with the search's provenance in
``[ALGO.search]``. An algorithm without a table has no tuned profile: asking for it is a
``ConfigError``, and the default profile is then ``paper``."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Callable, Mapping, NamedTuple

import numpy as np

from pead import _toml as tomllib
from pead.errors import ConfigError
from pead.learn import offpolicy
from pead.learn.rundir import RunSettings
from pead.learn.settings import PROFILES, TrainConfig

#: The tuned profiles (package data). Read at each look-up, so an updated file takes effect.
PROFILES_FILE = Path(__file__).with_name("profiles.toml")
_HEADER = """\
# Tuned hyperparameter profiles, one table per learner of pead.agents.ALGOS: the values that
# differ from the paper's (the config dataclass defaults), and in [ALGO.search] the search
# that chose them. Written by `pead tune --algo ALGO ... --write-profile`; read only by
# pead.agents.registry (`--profile tuned`, the default where a table exists). A learner
# without a table has no tuned profile yet. See docs/pead.md, "Profiles and tuning".
"""


class Profile(NamedTuple):
    """A learner's named hyperparameter profile."""

    name: str
    """"paper" or "tuned"."""
    values: dict[str, Any]
    """Hyperparameters set over the config dataclass's defaults (none for ``paper``)."""
    search: dict[str, Any]
    """Where tuned values came from: study, budget, trials, best value, date, command."""


def read_profiles(path: str | Path | None = None) -> dict[str, dict[str, Any]]:
    """The tuned profiles file as {algo: table}; a corrupt file is a ``ConfigError`` naming it."""
    path = Path(path or PROFILES_FILE)
    if not path.is_file():
        return {}
    try:
        return tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"profiles file {path}: {e}") from None


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and not math.isfinite(v):
        return ("-" if v < 0 else "") + ("inf" if math.isinf(v) else "nan")
    if isinstance(v, (int, float)):
        return repr(v)  # repr round-trips every float exactly, and is valid TOML
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a JSON string is a TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def write_profile(algo: str, values: Mapping[str, Any], search: Mapping[str, Any],
                  path: str | Path | None = None) -> Path:
    """Sets ``algo``'s tuned profile (its ``[algo]`` table, ``search`` as ``[algo.search]``) in
    the profiles file, keeping the other learners' tables; writes atomically. Returns the path."""
    path = Path(path or PROFILES_FILE)
    tables = read_profiles(path)
    tables[algo] = {**dict(values), "search": dict(search)}
    text = _HEADER
    for name in sorted(tables):
        table = dict(tables[name])
        text += f"\n[{name}]\n" + "".join(f"{k} = {_toml_value(v)}\n" for k, v in table.items() if k != "search")
        if table.get("search"):
            text += f"\n[{name}.search]\n" + "".join(f"{k} = {_toml_value(v)}\n" for k, v in table["search"].items())
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path

#: obs (n, 12) → the current stage's reduced actions (n, l).
StagePolicy = Callable[[np.ndarray], np.ndarray]


def deterministic_policy(make_agent: Callable[[Any], Any], algo: "Algo", settings: RunSettings,
                         state: "dict[str, Any] | None") -> StagePolicy:
    """An off-policy learner's deterministic policy from a run: ``make_agent(config)`` with the
    run's hyperparameters and a one-transition replay buffer (nothing to fill), its networks
    restored from ``state`` (None: the run's untrained networks, from its seed)."""
    agent = make_agent(replace(algo.config(settings.algo_config), buffer_size=1))
    if state:
        agent.load_state_dict(state)
    return lambda obs: agent.act(obs, explore=False)


@dataclass(frozen=True)
class Algo:
    """A learner as the rest of pead sees it. Its file defines one (``ALGO``) and
    ``pead.agents.ALGOS`` lists it: that is all a new learner needs."""

    name: str
    """Registry key, e.g. "ddpg"; also the run names' and config.json's."""
    config_cls: type
    """Hyperparameter dataclass (defaults = the paper's profile)."""
    train: Callable[[TrainConfig, Any, bool], list[dict[str, Any]]]
    """``train(tc, config, resume)``: trains through ``tc``'s stages, returns the episode rows."""
    policy_from_checkpoint: Callable[[RunSettings, "dict[str, Any] | None", int, float], StagePolicy]
    """``(settings, agent state or None for the untrained networks, action dim, action bound)``
    → the deterministic policy in that stage's reduced actions."""
    extend: Callable[[Any, np.ndarray, np.ndarray], None]
    """``extend(agent, f, ext)``: PEAD's extension of every part of the agent (eq. 18, 19)."""

    def config(self, values: Mapping[str, Any] | None = None) -> Any:
        """The hyperparameter dataclass from saved or spec values; an unknown name is a
        ``ConfigError`` naming it."""
        known = {f.name for f in fields(self.config_cls)}
        unknown = sorted(set(values or {}) - known)
        if unknown:
            raise ConfigError(f"invalid config: unknown {self.name} hyperparameter `{unknown[0]}`")
        return self.config_cls(**(values or {}))

    def profiles(self) -> dict[str, Profile]:
        """The profiles this learner has: ``paper`` always, ``tuned`` once a search wrote one."""
        have = {"paper": Profile("paper", {}, {})}
        table = read_profiles().get(self.name)
        if table is not None:
            values = {k: v for k, v in table.items() if k != "search"}
            try:
                self.config(values)
            except (ConfigError, TypeError) as e:
                raise ConfigError(f"profiles file {PROFILES_FILE}: [{self.name}]: {e}") from None
            have["tuned"] = Profile("tuned", values, dict(table.get("search", {})))
        return have

    def default_profile(self) -> str:
        """``tuned`` where a search has written one for this learner, else ``paper``."""
        return "tuned" if "tuned" in self.profiles() else "paper"

    def profile(self, name: str, overrides: Mapping[str, Any] | None = None) -> Any:
        """The hyperparameter dataclass of profile ``name`` (``overrides`` set on top of it). An
        unknown profile, or ``tuned`` before a search has produced one, is a ``ConfigError``:
        never the paper's values under the tuned name."""
        if name not in PROFILES:
            raise ConfigError(f"invalid config: profile `{name}` (use {' or '.join(PROFILES)})")
        have = self.profiles()
        if name not in have:
            raise ConfigError(f"invalid config: {self.name} has no tuned profile yet (no [{self.name}] table in "
                              f"{PROFILES_FILE}): run `pead tune --algo {self.name} ... --write-profile`, or use "
                              "profile paper")
        cfg = self.config(have[name].values)
        if overrides:
            self.config(overrides)  # an unknown name is a ConfigError naming it
            cfg = replace(cfg, **overrides)
        return cfg


#: Observation size of every learner's networks (``pead._native.VecSim``'s 12 features).
OBS_DIM = 12


def off_policy(name: str, config_cls: type, agent_cls: Any, title: str) -> Algo:
    """The registry entry of an off-policy learner, whose file defines only its config and its
    agent ``agent_cls(obs_dim, act_dim, bound, cfg, seed, device=…)``: training is the shared
    loop (``pead.learn.offpolicy.train``), the policy of a run is the agent's deterministic
    action, and ``extend`` is the agent's. ``title`` names the learner on the reward plot."""
    def train(tc: TrainConfig, cfg: Any = None, resume: bool = False) -> list[dict[str, Any]]:
        c = cfg or config_cls()
        return offpolicy.train(tc, name, c, resume,
                               lambda dim, bound, seeds, device: agent_cls(OBS_DIM, dim, bound, c, seeds, device=device),
                               title)

    def policy_from_checkpoint(settings: RunSettings, state: "dict[str, Any] | None", act_dim: int,
                               bound: float) -> StagePolicy:
        return deterministic_policy(lambda cfg: agent_cls(OBS_DIM, act_dim, bound, cfg, settings.train.seed),
                                    algo, settings, state)

    train.__doc__ = (f"Trains {title} through ``tc``'s stages; returns the per-episode rows (also progress.csv). "
                     "With ``resume`` it continues the run in ``tc.out`` from its last checkpoint, bit-identically.")
    algo = Algo(name, config_cls, train, policy_from_checkpoint, agent_cls.extend)
    return algo
