"""A run killed by SIGKILL and resumed ends exactly as the uninterrupted run, for every learner
with its default profile, through the CLI: the same progress.csv columns, the same final
weights and the same held-out evaluation, bit for bit.

Each learner's run is killed three times, at points drawn from a seeded RNG (so a failure
reproduces): before its first update, after updates have started and after the PEAD extension,
each kill followed by ``pead train --resume``. Until issue 48 a reset left solver colour bits
behind in Rapier's narrow phase, so an env's world carried its history, and a resumed run, whose
envs are rebuilt by replaying only their current episodes, drifted from the uninterrupted one
a few episodes after the resume."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from pead.learn.rundir import RunDir
from pead.learn.settings import held_out_seed
from pead.study.evaluation import load_policy, run_episodes
from tiny_runs import progress_rows

pytestmark = pytest.mark.slow

EXTEND_AT, SEED = 32, 3
TRAIN = [sys.executable, "-m", "pead.cli", "train"]
#: Per learner (its default profile): the run's episodes, the episode by which it has made its
#: first update (the off-policy profiles' ``learning_starts_episode``, PPO's first 64-step
#: rollout of 2 envs, ARS's first iteration of 2 x 8 episodes), and the first row after which a
#: checkpoint holds the extended learner (ARS checkpoints between iterations: at 48).
RUNS = {"ddpg": (42, 30, 34), "td3": (42, 30, 34), "sac": (42, 30, 34), "ppo": (42, 3, 34), "ars": (52, 16, 49)}
#: Seeds the kill points: the same three every run, so a CI failure reproduces.
KILL_SEED = 48


def args(algo: str) -> list[str]:
    return ["--algo", algo, "--mode", "pead", "--episodes", str(RUNS[algo][0]), "--extend-at", str(EXTEND_AT),
            "--num-envs", "2", "--seed", str(SEED), "--checkpoint-every", "3"]


def kill_points(algo: str) -> list[int]:
    """Progress rows after which to kill: one before the first update, one after it and
    before the extension, one after a checkpoint of the extended learner."""
    rng = np.random.default_rng([KILL_SEED, list(RUNS).index(algo)])
    episodes, start, extended = RUNS[algo]
    # After the first checkpoint (row 3) where the first update comes later than that.
    windows = [(4 if start > 6 else 1, max(1, start - 2)), (start + 1, EXTEND_AT - 1), (extended, episodes - 2)]
    return [int(rng.integers(lo, hi + 1)) for lo, hi in windows]


def rows_written(out: Path) -> int:
    try:
        with open(out / "progress.csv") as fh:
            return max(0, sum(1 for _ in fh) - 1)
    except FileNotFoundError:
        return 0


def run_killed_at(cmd: list[str], out: Path, rows: int) -> None:
    """Starts ``cmd`` and SIGKILLs it once progress.csv holds ``rows`` rows."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 110
    try:
        while proc.poll() is None and rows_written(out) < rows and time.monotonic() < deadline:
            time.sleep(0.005)
        assert proc.poll() is None, f"ended before row {rows}: {proc.stderr.read().decode()[-2000:]}"
        assert rows_written(out) >= rows, f"no row {rows} within the time limit"
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait()


def tensors(state) -> list:
    """A checkpoint's agent state flattened to (path, value) pairs, tensors as exact bytes."""
    if isinstance(state, dict):
        return [(f"{k}/{p}", v) for k in sorted(state, key=str) for p, v in tensors(state[k])]
    if isinstance(state, (list, tuple)):
        return [(f"{i}/{p}", v) for i, x in enumerate(state) for p, v in tensors(x)]
    if isinstance(state, torch.Tensor):
        return [("", (state.dtype, tuple(state.shape), state.numpy().tobytes()))]
    return [("", state)]


@pytest.mark.timeout(600)
@pytest.mark.parametrize("algo", list(RUNS))
def test_a_run_killed_at_random_points_resumes_bit_identically(tmp_path, algo):
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    # The uninterrupted run trains beside the killed one: the kills follow progress.csv, not time.
    whole = subprocess.Popen([*TRAIN, *args(algo), "--out", str(ref)], stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE)
    points = kill_points(algo)
    run_killed_at([*TRAIN, *args(algo), "--out", str(cut)], cut, points[0])
    for rows in points[1:]:
        run_killed_at([*TRAIN, "--resume", str(cut)], cut, rows)
    subprocess.run([*TRAIN, "--resume", str(cut)], check=True, capture_output=True)
    assert whole.wait(timeout=300) == 0, whole.stderr.read().decode()[-2000:]

    assert len(progress_rows(ref)) == RUNS[algo][0]
    assert progress_rows(cut) == progress_rows(ref), f"killed after rows {points}"
    a, b = RunDir(ref).checkpoint(), RunDir(cut).checkpoint()
    assert a["complete"] and b["complete"] and a["stage"] == b["stage"] == 1
    assert tensors(b["agent"]) == tensors(a["agent"]), f"final weights differ (killed after rows {points})"
    preset, seed = RunDir(ref).settings().train.preset, held_out_seed(SEED, 4)
    held_out = [run_episodes(load_policy(r), preset, episodes=4, seed=seed, threads=1) for r in (ref, cut)]
    assert held_out[1] == held_out[0]


def test_kill_points_fall_before_the_first_update_after_it_and_after_the_extension():
    for algo, (episodes, start, extended) in RUNS.items():
        before, after, late = kill_points(algo)
        assert 1 <= before < start < after < EXTEND_AT < extended <= late < episodes, (algo, kill_points(algo))
        assert kill_points(algo) == [before, after, late]  # seeded: the same every call
