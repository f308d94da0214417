"""The DDPG trainer: every mode and custom stages train and log; the extension point is
honoured, by episode or by the plateau rule, and preserves the applied action; a run killed by
SIGKILL resumes bit-identically."""

import csv
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from pead.agents.ddpg import DDPGAgent, DDPGConfig, train
from pead.learn.stages import StagePlan

from tiny_runs import FAST, progress_rows, tiny


@pytest.mark.parametrize("mode, dims", [("6d", {6}), ("3d", {3}), ("pead", {3, 6})])


def test_every_mode_trains_logs_and_plots(tmp_path, mode, dims):
    rows = train(tiny(tmp_path, mode=mode), FAST)
    assert len(rows) == 6
    assert {r["action_dim"] for r in rows} == dims
    if mode == "pead":
        # Episodes up to the extension point ran in 3-D, all later ones in 6-D.
        assert [r["action_dim"] for r in rows] == [3, 3, 3, 6, 6, 6]
    assert all(np.isfinite(r["reward"]) for r in rows)
    assert rows[-1]["opt_time_s"] > 0
    with open(tmp_path / "progress.csv") as fh:
        assert [int(r["episode"]) for r in csv.DictReader(fh)] == list(range(1, 7))
    assert (tmp_path / "reward.png").stat().st_size > 5000


def test_three_stages_extend_one_to_three_to_six_dimensions_at_the_given_episodes(tmp_path):
    rows = train(tiny(tmp_path, stages="1d,3d,6d", extend_at="2,4"), FAST)
    assert [r["action_dim"] for r in rows] == [1, 1, 3, 3, 6, 6]


def test_staged_extension_preserves_the_applied_action():
    plan = StagePlan.parse("pead", "1d,3d,6d", "1,2")
    agent = DDPGAgent(12, 1, 0.8, DDPGConfig(buffer_size=8), seed=3)
    s = np.random.default_rng(0).normal(size=(256, 12)).astype(np.float32) * 3
    applied = agent.act(s, explore=False) @ plan.extension(0)
    for k in (0, 1):
        agent.extend(*plan.step_mapping(k))
        # float32 networks: the extended layers sum the same terms in another order (~1e-6).
        np.testing.assert_allclose(agent.act(s, explore=False) @ plan.extension(k + 1), applied, atol=1e-5)


def test_auto_extension_fires_on_a_plateau(tmp_path):
    rows = train(tiny(tmp_path, episodes=12, extend_at="auto", plateau_window=2, plateau_patience=2,
                      plateau_tol=10.0), FAST)  # any reward is "no gain": fires after 4 episodes
    assert [r["action_dim"] for r in rows[:4]] == [3] * 4 and rows[-1]["action_dim"] == 6


# The Python API as a user calls it: DDPG's defaults (the paper's values), on the thread count
# argv[2] gives (the resume may use another: results do not depend on it).
SCRIPT = """
import sys
from pead.agents.ddpg import DDPGConfig, train
from pead.learn.settings import TrainConfig
train(TrainConfig(mode="pead", episodes=38, extend_at="32", num_envs=2, threads=int(sys.argv[2]), out=sys.argv[1],
                  checkpoint_every=3), DDPGConfig(), resume=True)
"""


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_a_run_killed_by_sigkill_resumes_bit_identically(tmp_path):
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    whole = subprocess.Popen([sys.executable, "-c", SCRIPT, str(ref), "1"])  # beside the killed one
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT, str(cut), "1"])
    # Killed after updates have started (episode 30) and after the extension (32).
    kill_after = int(np.random.default_rng(48).integers(34, 37))
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and len(progress_rows(cut) if (cut / "progress.csv").exists() else []) < kill_after:
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    from pead.learn.checkpoint import load_checkpoint

    state = load_checkpoint(cut / "checkpoint.pt")
    assert not state["complete"] and 32 <= len(state["rows"]) < 38, len(state["rows"])
    assert state["stage"] == 1, "the checkpoint is past the extension"
    # Resumed on two threads: the 2 envs become two worlds of one cell instead of one of two.
    subprocess.run([sys.executable, "-c", SCRIPT, str(cut), "2"], check=True)
    assert whole.wait(timeout=240) == 0
    assert progress_rows(cut) == progress_rows(ref)
    assert len(progress_rows(ref)) == 38
