"""Where a trained policy's held-out episodes fail, and what it does at the first control step.
Rolls each run directory's deterministic policy on its own held-out episodes (the ones its
eval.json scores) and prints, per run, how many fail, at which control step, and the first
step's yaw factor beside the initial yaw moment. On `paper-edge` fixed K̂'s yaw loop gain is
2.0, so a first-step yaw factor above ~0 at a reset with a large initial yaw moment overshoots
into the overload limit (docs/pead.md, "SAC on the edge plant"; its SAC figures are from the
`…-9b21cd` runs of SAC's `tuned` profile before 2026-12-24's eighth sitting).

    .venv/bin/python scripts/first_step.py runs/study-v03/runs/sac-3d-paper-edge-s*-dc841b [more]
    .venv/bin/python scripts/first_step.py --window paper-edge   # SAFE_YAW's sweep, 40 resets
    .venv/bin/python scripts/first_step.py --critic RUN_DIR 10008 0.95   # Q against the return
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import torch

from pead.agents.nets import Critic
from pead.config import PeadConfig
from pead.learn.rundir import RunDir
from pead.learn.settings import TEST_SEED_BASE
from pead.rollout import Step, rollout
from pead.study.evaluation import load_policy

#: |Mz| at the reset above which the first step is "a large initial yaw moment", N·m.
LARGE_MZ_NM = 3.0
#: The first-step yaw factors that pass every one of 40 held-out resets of `paper-edge` when
#: the other factors are 0 (``--window``: −0.8 … +0.8 in steps of 0.2 fail none from −0.6 to 0,
#: 8 of 40 at +0.2 and 17 at −0.8).
SAFE_YAW = (-0.5, 0.1)


def _failed(s: Step) -> np.ndarray:
    """The episodes that ended without success at this step."""
    return s.ended & ~s.info["success"].astype(bool) if s.step else np.zeros(len(s.ended), bool)


def first_step_report(run_dir: str) -> dict[str, object]:
    """Failures (episode index, control step) and the first step's yaw factor at the resets
    with |Mz| > ``LARGE_MZ_NM`` of one run's held-out episodes."""
    run = RunDir(run_dir)
    preset, ev = run.settings().train.preset, run.summary().eval
    seed, episodes = ev["seed"], ev["held_out"]["trained"]["episodes"]
    fails: list[tuple[int, int]] = []
    mz0, yaw1 = np.zeros(episodes), np.zeros(episodes)
    for s in rollout(load_policy(run_dir), PeadConfig.preset(preset), seeds=range(seed, seed + episodes)):
        if s.step == 0:
            mz0 = s.obs[:, 11].copy()
        elif s.step == 1:
            yaw1 = s.action[:, 5].copy()
        fails += [(int(i), s.step) for i in np.flatnonzero(_failed(s))]
    large = np.abs(mz0) > LARGE_MZ_NM
    return {"preset": preset, "episodes": episodes, "fails": fails, "large_mz": int(large.sum()),
            "yaw1_at_large_mz": yaw1[large]}


def window(preset: str, episodes: int = 40) -> None:
    """Failures among the held-out resets 10 000 … when only the first step's factors depart
    from fixed K̂ (then 0 to the end): the yaw factor alone, roll and pitch together."""
    seeds = range(TEST_SEED_BASE, TEST_SEED_BASE + episodes)
    for label, slots in (("yaw", [5]), ("roll and pitch", [3, 4])):
        counts = []
        for a in np.linspace(-0.8, 0.8, 9):
            first = np.zeros(6)
            first[slots] = a
            step = {"t": 0}

            def policy(obs: np.ndarray, first: np.ndarray = first, step: dict[str, int] = step) -> np.ndarray:
                step["t"] += 1
                return np.tile(first, (len(obs), 1)) if step["t"] == 1 else np.zeros((len(obs), 6))

            failed = 0
            for s in rollout(policy, PeadConfig.preset(preset), seeds=seeds):
                failed += int(_failed(s).sum())
            counts.append(f"{a:+.1f}: {failed}")
        print(f"{preset}, first-step {label} factor (others 0), failures of {episodes}: {', '.join(counts)}", flush=True)


def critic_slice(run_dir: str, episode: int, gamma: float) -> None:
    """At one held-out reset: the critic (the minimum of a twin pair) along the first step's
    rotation factor (yaw alone in 6-D; the one shared factor in 3-D) with the other factors at
    the policy's own, beside the discounted return of that first action followed by the policy,
    and the share of the replay buffer at resets like it (|Mz| > 4 N·m)."""
    run = RunDir(run_dir)
    preset, state = run.settings().train.preset, run.checkpoint()
    agent = state["agent"]
    nets = [agent["critics"]["qf1"], agent["critics"]["qf2"]] if "critics" in agent else [agent["critic"]]
    critics = []
    for sd in nets:
        q = Critic(12, sd["act_in.weight"].shape[1], sd["obs_in.weight"].shape[0])
        q.load_state_dict(sd)
        critics.append(q)
    dim = critics[0].act_in.in_features
    policy, config = load_policy(run_dir), PeadConfig.preset(preset)
    obs0 = next(rollout(policy, config, seeds=[episode])).obs
    a0 = np.asarray(policy(obs0), np.float64)
    q_row, ret_row = [], []
    for r in np.linspace(-0.8, 0.8, 9):
        a = a0.copy()
        a[:, 5] = r
        if dim == 3:
            a[:, 3:5] = r
        learner_a = a[:, [0, 2, 3]] if dim == 3 else a  # the paper's F copies slots (0, 1), 2, (3, 4, 5)
        with torch.no_grad():
            q_row.append(min(float(q(torch.as_tensor(obs0), torch.as_tensor(learner_a, dtype=torch.float32))[0])
                             for q in critics))
        step = {"t": 0}

        def first_then_policy(obs: np.ndarray, a: np.ndarray = a, step: dict[str, int] = step) -> np.ndarray:
            step["t"] += 1
            return a if step["t"] == 1 else policy(obs)

        ret = 0.0
        for s in rollout(first_then_policy, config, seeds=[episode]):
            ret += gamma ** (s.step - 1) * float(s.reward[0]) if s.step and s.live[0] else 0.0
        ret_row.append(ret)
    buf = state["buffer"]
    mz = np.abs(np.asarray(buf["obs"])[: int(buf["size"]), 11])
    print(f"{run_dir}: episode {episode}, |Mz| {abs(obs0[0, 11]):.1f} N·m; first rotation factor -0.8 … +0.8:\n"
          f"  critic  {' '.join(f'{v:+6.2f}' for v in q_row)}\n  return  {' '.join(f'{v:+6.2f}' for v in ret_row)}"
          f" (γ {gamma})\n  buffer: {int((mz > 4).sum())} of {len(mz)} transitions at |Mz| > 4 N·m", flush=True)


def main(run_dirs: list[str]) -> None:
    warnings.simplefilter("ignore", RuntimeWarning)  # the penetration warnings of pressing policies
    if run_dirs[:1] == ["--window"]:
        window(run_dirs[1] if len(run_dirs) > 1 else "paper-edge")
        return
    if run_dirs[:1] == ["--critic"]:
        critic_slice(run_dirs[1], int(run_dirs[2]), float(run_dirs[3]))
        return
    for rd in run_dirs:
        r = first_step_report(rd)
        steps = [step for _, step in r["fails"]]  # type: ignore[attr-defined]
        yaw = np.asarray(r["yaw1_at_large_mz"])
        outside = int(((yaw < SAFE_YAW[0]) | (yaw > SAFE_YAW[1])).sum())
        print(f"{rd}: {r['preset']}, {len(steps)} of {r['episodes']} fail (at steps {sorted(steps)}); at the {r['large_mz']} "
              f"resets with |Mz| > {LARGE_MZ_NM:g} N·m the first yaw factor is {' '.join(f'{y:+.2f}' for y in yaw)}, "
              f"{outside} outside [{SAFE_YAW[0]:+.1f}, {SAFE_YAW[1]:+.1f}]", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
