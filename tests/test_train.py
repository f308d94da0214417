"""Smoke tests of the DDPG trainer in every mode, with tiny budgets."""

import csv

import numpy as np
import pytest

from pead.agents.ddpg import DDPGConfig, TrainConfig, train


@pytest.mark.parametrize("mode, dims", [("6d", {6}), ("3d", {3}), ("pead", {3, 6})])
def test_every_mode_trains_logs_and_plots(tmp_path, mode, dims):
    tc = TrainConfig(mode=mode, episodes=6, extend_at=3, num_envs=2, threads=1, out=str(tmp_path))
    rows = train(tc, DDPGConfig(learning_starts_episode=1, batch_size=16))
    assert len(rows) >= 6
    assert {r["action_dim"] for r in rows} == dims
    if mode == "pead":
        # Episodes up to the extension point ran in 3-D, all later ones in 6-D.
        assert [r["action_dim"] for r in rows[:3]] == [3, 3, 3] and rows[3]["action_dim"] == 6
    assert all(np.isfinite(r["reward"]) for r in rows)
    assert rows[-1]["opt_time_s"] > 0
    with open(tmp_path / "progress.csv") as fh:
        assert len(list(csv.DictReader(fh))) == len(rows)
    assert (tmp_path / "reward.png").stat().st_size > 5000


def test_unknown_mode_is_rejected(tmp_path):
    with pytest.raises(ValueError, match="mode"):
        train(TrainConfig(mode="9d", out=str(tmp_path)))


def test_eval_compares_a_trained_run_with_fixed_k_hat_on_the_same_seeds(tmp_path):
    from pead.evaluation import compare

    train(TrainConfig(mode="pead", episodes=4, extend_at=2, num_envs=2, threads=1, out=str(tmp_path)),
          DDPGConfig(learning_starts_episode=1, batch_size=16))
    res = compare(tmp_path, episodes=4)
    assert set(res) == {"trained", "fixed_k_hat", "untrained"}
    for r in res.values():
        assert r["episodes"] == 4 and 0.0 <= r["success"] <= 1.0 and np.isfinite(r["reward"])
    assert (tmp_path / "eval.json").exists()
