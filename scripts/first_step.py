"""Where a trained policy's held-out episodes fail, and what it does at the first control step.
Rolls each run directory's deterministic policy on its own held-out episodes (the ones its
eval.json scores) and prints, per run, how many fail, at which control step, and the first
step's yaw factor beside the initial yaw moment. On `paper-edge` fixed K̂'s yaw loop gain is
2.0, so a first-step yaw factor above ~0 at a reset with a large initial yaw moment overshoots
into the overload limit (docs/pead.md, "SAC on the edge plant").

    .venv/bin/python scripts/first_step.py runs/study-v03/runs/sac-3d-paper-edge-s*-9b21cd [more]
    .venv/bin/python scripts/first_step.py --window paper-edge   # SAFE_YAW's sweep, 40 resets
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

from pead.config import PeadConfig
from pead.learn.rundir import RunDir
from pead.learn.settings import TEST_SEED_BASE
from pead.rollout import rollout
from pead.study.evaluation import load_policy

#: |Mz| at the reset above which the first step is "a large initial yaw moment", N·m.
LARGE_MZ_NM = 3.0
#: The first-step yaw factors that pass every one of 40 held-out resets of `paper-edge` when
#: the other factors are 0 (``--window``: −0.8 … +0.8 in steps of 0.2 fail none from −0.6 to 0,
#: 8 of 40 at +0.2 and 17 at −0.8).
SAFE_YAW = (-0.5, 0.1)


def first_step_report(run_dir: str, episodes: int = 20) -> dict[str, object]:
    """Failures (episode index, control step) and the first step's yaw factor at the resets
    with |Mz| > ``LARGE_MZ_NM`` of one run's held-out episodes."""
    run = RunDir(run_dir)
    preset, seed = run.settings().train.preset, run.summary().eval["seed"]
    fails: list[tuple[int, int]] = []
    mz0, yaw1 = np.zeros(episodes), np.zeros(episodes)
    for s in rollout(load_policy(run_dir), PeadConfig.preset(preset), seeds=range(seed, seed + episodes)):
        if s.step == 0:
            mz0 = s.obs[:, 11].copy()
        elif s.step == 1:
            yaw1 = s.action[:, 5].copy()
        for i in np.flatnonzero(s.ended & ~s.info["success"].astype(bool)) if s.step else []:
            fails.append((int(i), s.step))
    large = np.abs(mz0) > LARGE_MZ_NM
    return {"preset": preset, "fails": fails, "large_mz": int(large.sum()),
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
                failed += int((s.ended & ~s.info["success"].astype(bool)).sum()) if s.step else 0
            counts.append(f"{a:+.1f}: {failed}")
        print(f"{preset}, first-step {label} factor (others 0), failures of {episodes}: {', '.join(counts)}", flush=True)


def main(run_dirs: list[str]) -> None:
    warnings.simplefilter("ignore", RuntimeWarning)  # the penetration warnings of pressing policies
    if run_dirs[:1] == ["--window"]:
        window(run_dirs[1] if len(run_dirs) > 1 else "paper-edge")
        return
    for rd in run_dirs:
        r = first_step_report(rd)
        steps = [step for _, step in r["fails"]]  # type: ignore[attr-defined]
        yaw = np.asarray(r["yaw1_at_large_mz"])
        outside = int(((yaw < SAFE_YAW[0]) | (yaw > SAFE_YAW[1])).sum())
        print(f"{rd}: {r['preset']}, {len(steps)} of 20 fail (at steps {sorted(steps)}); at the {r['large_mz']} "
              f"resets with |Mz| > {LARGE_MZ_NM:g} N·m the first yaw factor is {' '.join(f'{y:+.2f}' for y in yaw)}, "
              f"{outside} outside [{SAFE_YAW[0]:+.1f}, {SAFE_YAW[1]:+.1f}]", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
