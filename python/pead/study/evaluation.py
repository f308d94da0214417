"""Deterministic test episodes: a trained policy beside the fixed-K̂ compliance controller and
the run's own untrained policy, on the same held-out seeds, and at the paper's corner errors
(Fig. 7: [+0.2 mm ×3, +0.5° ×3], Fig. 8: the negative corner) with Fig. 7-style plots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable

import matplotlib.pyplot as plt
import numpy as np
import torch

from pead import _native
from pead.agents.ddpg import DDPGAgent, DDPGConfig
from pead.agents.ppo import PPOAgent, PPOConfig
from pead.config import PeadConfig
from pead.envs import AssemblyVecEnv
from pead.learn.checkpoint import load_checkpoint
from pead.learn.settings import TEST_SEED_BASE, TrainConfig
from pead.viz import plot_episode, record_rerun, record_video

#: obs (n, 12) → 6-D correction factors (n, 6).
Policy = Callable[[np.ndarray], np.ndarray]

#: The paper's test errors [x, y, z mm, rx, ry, rz rad]: Fig. 7 (+) and Fig. 8 (−).
CORNERS = {"fig7_positive": np.array([0.2, 0.2, 0.2, *np.radians([0.5] * 3)]),
           "fig8_negative": -np.array([0.2, 0.2, 0.2, *np.radians([0.5] * 3)])}


def fixed_k_hat(obs: np.ndarray) -> np.ndarray:
    """The compliance controller with its nominal gains K̂ (all correction factors 0)."""
    return np.zeros((len(obs), 6))


def run_episodes(policy: Policy, preset: str = "paper", episodes: int = 100, seed: int = TEST_SEED_BASE,
                 threads: int = 2, config: PeadConfig | None = None) -> dict[str, Any]:
    """Means over ``episodes`` episodes (env i seeded ``seed + i``) under ``policy``: reward,
    success, peak and mean |F| (N) and |M| (N·m), steps, and ``mean_action``, the six correction
    factors averaged over each episode's steps. ``config`` replaces the preset."""
    env = AssemblyVecEnv(num_envs=episodes, preset=preset, config=config, threads=threads)
    obs, _ = env.reset(seed=seed)
    ret, done = np.zeros(episodes), np.zeros(episodes, bool)
    success, peak_f, peak_m, steps = (np.zeros(episodes) for _ in range(4))
    sum_f, sum_m, sum_a = np.zeros(episodes), np.zeros(episodes), np.zeros((episodes, 6))
    while not done.all():
        a = np.asarray(policy(obs), np.float32)
        obs, r, term, trunc, info = env.step(a)
        live = ~done & ~info["autoreset"]
        sum_a[live] += a[live]
        ret[live] += r[live]
        sum_f[live] += np.linalg.norm(obs[live, 6:9], axis=1)
        sum_m[live] += np.linalg.norm(obs[live, 9:12], axis=1)
        end = live & (term | trunc)
        success[end], peak_f[end], peak_m[end] = info["success"][end], info["peak_force_n"][end], info["peak_moment_nm"][end]
        steps[end] = info["steps"][end]
        done |= end
    env.close()
    return {"episodes": episodes, "reward": float(ret.mean()), "reward_std": float(ret.std()),
            "success": float(success.mean()), "peak_force_n": float(peak_f.mean()),
            "peak_moment_nm": float(peak_m.mean()), "mean_force_n": float((sum_f / steps).mean()),
            "mean_moment_nm": float((sum_m / steps).mean()), "steps": float(steps.mean()),
            "mean_action": (sum_a / steps[:, None]).mean(0).tolist()}


def corner_episode(policy: Policy, preset: str, error: np.ndarray,
                   config: PeadConfig | None = None) -> tuple[np.ndarray, dict[str, float]]:
    """One episode from a fixed initial error: its (T, 12) observations and its summary."""
    sim = _native.VecSim(1, 1, preset, config.to_dict() if config else None)
    obs = [sim.reset_with_errors(np.asarray(error, np.float64)[None])[0]]
    ret = 0.0
    while True:
        o, r, term, trunc, info = sim.step(np.asarray(policy(obs[-1][None]), np.float64), autoreset=False)
        obs.append(o[0])
        ret += float(r[0])
        if term[0] or trunc[0]:
            sim.close()
            o_all = np.stack(obs)
            f, m = np.linalg.norm(o_all[1:, 6:9], axis=1), np.linalg.norm(o_all[1:, 9:12], axis=1)
            return o_all, {"reward": ret, "success": float(info["success"][0]), "peak_force_n": float(f.max()),
                           "mean_force_n": float(f.mean()), "peak_moment_nm": float(m.max()),
                           "mean_moment_nm": float(m.mean()), "steps": float(info["steps"][0])}


def load_policy(run_dir: str | Path, untrained: bool = False) -> Policy:
    """The deterministic policy of a DDPG or PPO run directory (``checkpoint.pt``); with
    ``untrained``, the same run's initial networks (rebuilt from its seed)."""
    run_dir = Path(run_dir)
    cfg = json.loads((run_dir / "config.json").read_text())
    algo, tc = cfg.get("algo", "ddpg"), TrainConfig(**cfg["train"])
    plan, _ = tc.plan()
    bound = float(tc.env_config().compliance.action_ub)
    if untrained:
        mapping, state = plan.mapping(0), None
    else:
        ckpt = load_checkpoint(run_dir / "checkpoint.pt")
        mapping, state = plan.mapping(int(ckpt["stage"])), ckpt["agent"]
    dim = mapping.dim
    if algo == "ppo":
        agent = PPOAgent(12, dim, PPOConfig(**cfg["ppo"]), tc.seed)
        if state:
            agent.load_state_dict(state)

        def act(obs: np.ndarray) -> np.ndarray:
            with torch.no_grad():
                mu = agent.actor(torch.as_tensor(obs, dtype=torch.float32)).mean.numpy()
            return mapping.extend(np.clip(mu, -bound, bound))
    else:
        ddpg = DDPGAgent(12, dim, bound, DDPGConfig(**{**cfg["ddpg"], "buffer_size": 1}), tc.seed)
        if state:
            ddpg.load_state_dict(state)

        def act(obs: np.ndarray) -> np.ndarray:
            return mapping.extend(ddpg.act(obs, explore=False))

    return act


def compare(run_dir: str | Path, preset: str | None = None, episodes: int = 100, seed: int = TEST_SEED_BASE,
            baselines: bool = True, threads: int = 2) -> dict[str, Any]:
    """Trained policy vs fixed K̂ vs the untrained policy on the same held-out seeds (``seed`` +
    i; without ``baselines`` the trained policy only), and trained vs fixed K̂ at the two corner
    errors; writes eval.json, eval.md and the corner plots."""
    run_dir = Path(run_dir)
    tc = TrainConfig(**json.loads((run_dir / "config.json").read_text())["train"])
    preset = preset or tc.preset
    config = TrainConfig(preset=preset, env=tc.env).env_config()  # the run's env overrides too
    policies = {"trained": load_policy(run_dir), "fixed_k_hat": fixed_k_hat}
    if baselines:
        policies["untrained"] = load_policy(run_dir, untrained=True)
    held = ["trained", "fixed_k_hat", "untrained"] if baselines else ["trained"]
    res: dict[str, Any] = {"preset": preset, "env": tc.env, "seed": seed,
                           "held_out": {k: run_episodes(policies[k], preset, episodes, seed, threads, config)
                                        for k in held},
                           "corners": {}}
    for corner, error in CORNERS.items():
        axes: Any = None
        res["corners"][corner] = {}
        for name in ("trained", "fixed_k_hat"):
            traj, stats = corner_episode(policies[name], preset, error, config)
            res["corners"][corner][name] = stats
            axes = plot_episode(traj, axes=axes, label=name)
        sign = "+" if corner.startswith("fig7") else "−"
        fig = np.ravel(axes)[0].figure
        fig.suptitle(f"{preset}: initial error [{sign}0.2 mm ×3, {sign}0.5° ×3], trained vs fixed K̂")
        fig.tight_layout()
        fig.savefig(run_dir / f"{corner}.png", dpi=100)
        plt.close(fig)
    (run_dir / "eval.json").write_text(json.dumps(res, indent=2))
    (run_dir / "eval.md").write_text(summary_table(res))
    return res


def summary_table(res: dict[str, Any]) -> str:
    """The evaluation as a Markdown table (one row per policy and test case)."""
    head = ("| case | policy | success | reward | peak \\|F\\| N | mean \\|F\\| N | peak \\|M\\| N·m "
            "| mean \\|M\\| N·m | steps |\n|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    cases = [(f"{res['held_out']['trained']['episodes']} held-out seeds", res["held_out"])]
    cases += [(name.replace("_", " "), d) for name, d in res["corners"].items()]
    for case, group in cases:
        for policy, r in group.items():
            lines.append(f"| {case} | {policy} | {100 * r['success']:.0f} % | {r['reward']:.3f} | "
                         f"{r['peak_force_n']:.2f} | {r['mean_force_n']:.2f} | {r['peak_moment_nm']:.3f} | "
                         f"{r['mean_moment_nm']:.3f} | {r['steps']:.1f} |")
    return head + "\n".join(lines) + "\n"


def run_action_dim(run_dir: str | Path) -> int:
    """The action dimension of a run's checkpointed policy (its stage's)."""
    run_dir = Path(run_dir)
    tc = TrainConfig(**json.loads((run_dir / "config.json").read_text())["train"])
    return tc.plan()[0].mapping(int(load_checkpoint(run_dir / "checkpoint.pt")["stage"])).dim


def record(policy: Policy, config: PeadConfig, rerun: str | Path | None = None, video: str | Path | None = None,
           corner: str = "fig8_negative", action_dim: int = 6) -> list[Path]:
    """The corner episodes of ``policy``: the ``corner`` one to a Rerun ``.rrd`` at ``rerun``,
    and a gif per corner into the directory ``video``. Returns the files written."""
    written = []
    if rerun:
        record_rerun(rerun, policy, config, error=CORNERS[corner], action_dim=action_dim)
        written.append(Path(rerun))
    if video:
        Path(video).mkdir(parents=True, exist_ok=True)
        for name, error in CORNERS.items():
            record_video(Path(video) / f"{name}.gif", policy, config, error=error)
            written.append(Path(video) / f"{name}.gif")
    return written
