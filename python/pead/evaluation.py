"""Deterministic test episodes: a trained policy beside the fixed-K̂ controller on the same
held-out seeds (success, reward, peak |F| and |M|, steps)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import numpy as np

from pead import _native
from pead.envs import AssemblyVecEnv

Policy = Callable[[np.ndarray], np.ndarray]


def run_episodes(policy: Policy, preset: str = "paper", episodes: int = 100, seed: int = 10_000,
                 threads: int = 2) -> dict[str, float]:
    """Runs ``episodes`` episodes (env i seeded ``seed + i``) under ``policy`` (obs → 6-D action)."""
    env = AssemblyVecEnv(num_envs=episodes, preset=preset, threads=threads)
    obs, _ = env.reset(seed=seed)
    ret, done = np.zeros(episodes), np.zeros(episodes, bool)
    success, peak_f, peak_m, steps = (np.zeros(episodes) for _ in range(4))
    while not done.all():
        obs, r, term, trunc, info = env.step(policy(obs).astype(np.float32))
        live = ~done & ~info["autoreset"]
        ret[live] += r[live]
        end = live & (term | trunc)
        success[end], peak_f[end], peak_m[end] = info["success"][end], info["peak_force_n"][end], info["peak_moment_nm"][end]
        steps[end] = info["steps"][end]
        done |= end
    env.close()
    return {"episodes": episodes, "reward": float(ret.mean()), "reward_std": float(ret.std()),
            "success": float(success.mean()), "peak_force_n": float(peak_f.mean()),
            "peak_moment_nm": float(peak_m.mean()), "steps": float(steps.mean())}


def ddpg_policy(run_dir: str | Path) -> Policy:
    """The deterministic actor of a DDPG run directory (its ``checkpoint.pt``)."""
    import torch

    from pead.agents.ddpg import OBS_SCALE, DDPGAgent, DDPGConfig
    from pead.checkpoint import load_checkpoint

    state = load_checkpoint(Path(run_dir) / "checkpoint.pt")["agent"]
    agent = DDPGAgent(12, state["act_dim"], 0.8, DDPGConfig(buffer_size=1))
    agent.load_state_dict(state)
    ext = _native.paper_action_mapping()[1]

    def act(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            a = agent.act(obs / OBS_SCALE, explore=False)
        return a if a.shape[1] == 6 else a @ ext

    return act


def compare(run_dir: str | Path, preset: str = "paper", episodes: int = 100) -> dict[str, dict[str, float]]:
    """Trained policy vs fixed K̂ on the same held-out seeds; writes ``eval.json``."""
    policy = ddpg_policy(run_dir)
    res = {
        "trained": run_episodes(policy, preset, episodes),
        "fixed_k_hat": run_episodes(lambda o: np.zeros((len(o), 6)), preset, episodes),
        "untrained": run_episodes(_untrained(), preset, episodes),
    }
    (Path(run_dir) / "eval.json").write_text(json.dumps(res, indent=2))
    return res


def _untrained() -> Policy:
    import torch

    from pead.agents.ddpg import OBS_SCALE, DDPGAgent, DDPGConfig

    agent = DDPGAgent(12, 3, 0.8, DDPGConfig(buffer_size=1), seed=0)
    ext = _native.paper_action_mapping()[1]

    def act(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return agent.act(obs / OBS_SCALE, explore=False) @ ext

    return act
