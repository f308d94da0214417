"""Episodes under a policy, the one owner of "run a policy": ``rollout`` steps one episode per
env through the public ``AssemblyVecEnv`` (so its checks and its penetration warning apply) and
yields every control sample as a ``Step``. Evaluation's statistics, the corner episodes, Fig. 7
and the recorders in ``pead.viz`` all consume it. ``physics_digest`` fingerprints the simulator
by one such episode, so a run records the physics it was made with."""

from __future__ import annotations

import functools
import hashlib
import json
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from pead.config import PeadConfig
from pead.envs import AssemblyVecEnv

#: obs (n, 12) → the six correction factors (n, 6).
Policy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Step:
    """One control sample of a batch of episodes; step 0 is the reset sample."""

    step: int
    obs: np.ndarray
    """(n, 12) observations after this step (float32)."""
    action: np.ndarray
    """(n, 6) factors applied at this step (zeros at step 0)."""
    reward: np.ndarray
    """(n,) rewards of this step."""
    live: np.ndarray
    """(n,) bool: env i's episode made this transition (False at step 0, after its end, and on
    the NEXT_STEP reset step)."""
    ended: np.ndarray
    """(n,) bool: env i's episode ended with this step."""
    info: dict[str, np.ndarray]
    """The env's step infos (empty at step 0)."""
    pose: np.ndarray | None = None
    """(n, 6) actual peg poses (hole frame), when asked for."""
    contacts: list[dict[str, np.ndarray]] | None = None
    """Per env ``AssemblyVecEnv.contacts``, when asked for."""


def rollout(policy: Policy, config: PeadConfig, *, seeds: Sequence[int] | None = None,
            errors: np.ndarray | None = None, threads: int = 1, poses: bool = False,
            contacts: bool = False) -> Iterator[Step]:
    """One episode per env under ``policy``, each from its reset seed (``seeds``) or its fixed
    commanded-pose error (``errors``, (n, 6): [x, y, z mm, rx, ry, rz rad]); ends once every
    episode has ended. ``poses`` and ``contacts`` add what ``pead.viz`` draws."""
    if (seeds is None) == (errors is None):
        raise TypeError("rollout takes seeds or errors, not both or neither")
    n = len(seeds) if seeds is not None else len(np.asarray(errors))
    env = AssemblyVecEnv(num_envs=n, config=config, threads=threads)
    try:
        if errors is not None:
            obs, _ = env.reset(options={"initial_errors": errors})
        else:
            obs, _ = env.reset(seed=[int(s) for s in seeds or []])
        no = np.zeros(n, bool)
        yield Step(0, obs, np.zeros((n, 6), np.float32), np.zeros(n), no, no, {}, *_extras(env, poses, contacts))
        done, t = no.copy(), 0
        while not done.all():
            action = np.asarray(policy(obs), np.float32)
            obs, reward, term, trunc, info = env.step(action)
            live = ~done & ~info["autoreset"]
            ended = live & (term | trunc)
            done |= ended
            t += 1
            yield Step(t, obs, action, reward, live, ended, info, *_extras(env, poses, contacts))
    finally:
        env.close()


def _extras(env: AssemblyVecEnv, poses: bool, contacts: bool) -> tuple[Any, Any]:
    return (env.peg_poses() if poses else None,
            [env.contacts(i) for i in range(env.num_envs)] if contacts else None)


def episode(policy: Policy, config: PeadConfig, *, error: np.ndarray | None = None, seed: int = 0,
            contacts: bool = False) -> list[Step]:
    """One episode (n = 1) from a fixed ``error`` or from ``seed``, with peg poses: its reset
    sample and every step up to its end."""
    run = rollout(policy, config, seeds=None if error is not None else [seed],
                  errors=None if error is None else np.asarray(error, np.float64)[None], poses=True,
                  contacts=contacts)
    return [s for s in run if s.step == 0 or s.live[0]]


def physics_digest(config: PeadConfig) -> str:
    """16 hex digits that change when the simulator's numbers for ``config`` do: a hash of the
    resolved config and of one zero-action episode from seed 0 (every observation and reward,
    bit for bit). A build that changes the physics changes it, whatever its version says, so a
    run's record (``RunSettings.physics``) tells which physics made it. Cached per config."""
    return _digest(json.dumps(config.to_dict(), sort_keys=True))


@functools.lru_cache(maxsize=32)
def _digest(config_json: str) -> str:
    h = hashlib.sha256(config_json.encode())
    def zero(obs: np.ndarray) -> np.ndarray:
        return np.zeros((len(obs), 6), np.float32)

    with warnings.catch_warnings():  # the penetration warning is the run's to give, not the probe's
        warnings.simplefilter("ignore")
        for s in episode(zero, PeadConfig.from_dict(json.loads(config_json)), seed=0):
            h.update(np.ascontiguousarray(s.obs, np.float32).tobytes())
            h.update(np.ascontiguousarray(s.reward, np.float64).tobytes())
    return h.hexdigest()[:16]
