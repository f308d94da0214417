"""Deterministic test episodes: a trained policy beside the fixed-K̂ compliance controller and
the run's own untrained policy, on the same held-out seeds, and at the paper's corner errors
(Fig. 7: [+0.2 mm ×3, +0.5° ×3], Fig. 8: the negative corner) with Fig. 7-style plots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from pead import agents
from pead.config import PeadConfig
from pead.learn.rundir import RunDir
from pead.learn.settings import TEST_SEED_BASE, TrainConfig
from pead.rollout import Policy, episode, rollout
from pead.viz import plot_episode, record_rerun, record_video

#: The paper's test errors [x, y, z mm, rx, ry, rz rad]: Fig. 7 (+) and Fig. 8 (−).
CORNERS = {"fig7_positive": np.array([0.2, 0.2, 0.2, *np.radians([0.5] * 3)]),
           "fig8_negative": -np.array([0.2, 0.2, 0.2, *np.radians([0.5] * 3)])}


def fixed_k_hat(obs: np.ndarray) -> np.ndarray:
    """The compliance controller with its nominal gains K̂ (all correction factors 0)."""
    return np.zeros((len(obs), 6))


def constant_policy(action: np.ndarray | list[float]) -> Policy:
    """The same six correction factors in every state (``action_search``'s best constants,
    ``pead record --action``)."""
    a = np.asarray(action, dtype=float)
    return lambda obs: np.tile(a, (len(obs), 1))


def run_episodes(policy: Policy, preset: str = "paper", episodes: int = 100, seed: int = TEST_SEED_BASE,
                 threads: int = 2, config: PeadConfig | None = None) -> dict[str, Any]:
    """Means over ``episodes`` episodes (env i seeded ``seed + i``) under ``policy``: reward,
    success, peak and mean |F| (N) and |M| (N·m), steps, and ``mean_action``, the six correction
    factors averaged over each episode's steps. ``config`` replaces the preset."""
    ret, success, peak_f, peak_m, steps = (np.zeros(episodes) for _ in range(5))
    sum_f, sum_m, sum_a = np.zeros(episodes), np.zeros(episodes), np.zeros((episodes, 6))
    for s in rollout(policy, config or PeadConfig.preset(preset), seeds=range(seed, seed + episodes), threads=threads):
        live, end = s.live, s.ended
        sum_a[live] += s.action[live]
        ret[live] += s.reward[live]
        sum_f[live] += np.linalg.norm(s.obs[live, 6:9], axis=1)
        sum_m[live] += np.linalg.norm(s.obs[live, 9:12], axis=1)
        if end.any():
            info = s.info
            success[end], peak_f[end], peak_m[end] = info["success"][end], info["peak_force_n"][end], info["peak_moment_nm"][end]
            steps[end] = info["steps"][end]
    return {"episodes": episodes, "reward": float(ret.mean()), "reward_std": float(ret.std()),
            "success": float(success.mean()), "peak_force_n": float(peak_f.mean()),
            "peak_moment_nm": float(peak_m.mean()), "mean_force_n": float((sum_f / steps).mean()),
            "mean_moment_nm": float((sum_m / steps).mean()), "steps": float(steps.mean()),
            "mean_action": (sum_a / steps[:, None]).mean(0).tolist()}


def corner_episode(policy: Policy, config: PeadConfig, error: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
    """One episode from a fixed initial error: its (T, 12) observations and its summary."""
    steps = episode(policy, config, error=error)
    o_all = np.stack([s.obs[0] for s in steps]).astype(float)
    f, m = np.linalg.norm(o_all[1:, 6:9], axis=1), np.linalg.norm(o_all[1:, 9:12], axis=1)
    info = steps[-1].info
    return o_all, {"reward": float(sum(s.reward[0] for s in steps)), "success": float(info["success"][0]),
                   "peak_force_n": float(f.max()), "mean_force_n": float(f.mean()), "peak_moment_nm": float(m.max()),
                   "mean_moment_nm": float(m.mean()), "steps": float(info["steps"][0])}


def load_policy(run_dir: str | Path, untrained: bool = False) -> Policy:
    """The deterministic policy of a run directory (its checkpoint, through the learner's
    ``ALGOS`` entry), in the six factors; with ``untrained``, the same run's initial networks
    (rebuilt from its seed)."""
    rd = RunDir(run_dir)
    settings = rd.settings()
    algo = agents.get(settings.algo)
    bound = float(settings.train.env_config().compliance.action_ub)
    if untrained:
        mapping, state = settings.train.plan()[0].mapping(0), None
    else:
        ckpt = rd.checkpoint()
        mapping, state = rd.stage_mapping(ckpt), ckpt["agent"]
    act = algo.policy_from_checkpoint(settings, state, mapping.dim, bound)
    return lambda obs: mapping.extend(act(obs))


def compare(run_dir: str | Path, preset: str | None = None, episodes: int = 100, seed: int = TEST_SEED_BASE,
            baselines: bool = True, threads: int = 2) -> dict[str, Any]:
    """Trained policy vs fixed K̂ vs the untrained policy on the same held-out seeds (``seed`` +
    i; without ``baselines`` the trained policy only), and trained vs fixed K̂ at the two corner
    errors; writes eval.json, eval.md and the corner plots."""
    run_dir = Path(run_dir)
    tc = RunDir(run_dir).settings().train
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
            traj, stats = corner_episode(policies[name], config, error)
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


def record(policy: Policy, config: PeadConfig, rerun: str | Path | None = None, video: str | Path | None = None,
           corner: str = "fig8_negative", action_dim: int = 6) -> list[Path]:
    """The corner episodes of ``policy``: the ``corner`` one to a Rerun ``.rrd`` at ``rerun``,
    and a gif per corner into the directory ``video``. Returns the files written."""
    written = []
    if rerun:
        record_rerun(rerun, episode(policy, config, error=CORNERS[corner], contacts=True), config, action_dim)
        written.append(Path(rerun))
    if video:
        Path(video).mkdir(parents=True, exist_ok=True)
        for name, error in CORNERS.items():
            record_video(Path(video) / f"{name}.gif", episode(policy, config, error=error), config)
            written.append(Path(video) / f"{name}.gif")
    return written
