"""Evaluation of a trained run: trained vs fixed K̂ vs untrained on held-out seeds and corners."""

import numpy as np
import pytest

from pead.agents import ppo
from pead.agents.ddpg import train

from tiny_runs import FAST, tiny


@pytest.mark.slow
def test_eval_compares_trained_fixed_and_untrained_on_seeds_and_corners(tmp_path):
    from pead.study.evaluation import compare

    train(tiny(tmp_path, episodes=4, extend_at="2"), FAST)
    res = compare(tmp_path, episodes=4)
    assert set(res["held_out"]) == {"trained", "fixed_k_hat", "untrained"}
    for r in res["held_out"].values():
        assert r["episodes"] == 4 and 0.0 <= r["success"] <= 1.0 and np.isfinite(r["reward"])
        assert 0 < r["mean_force_n"] <= r["peak_force_n"]
    assert set(res["corners"]) == {"fig7_positive", "fig8_negative"}
    for corner in res["corners"].values():
        assert corner["trained"]["steps"] >= 1 and corner["fixed_k_hat"]["peak_force_n"] > 0
    for name in ("eval.json", "eval.md", "fig7_positive.png", "fig8_negative.png"):
        assert (tmp_path / name).stat().st_size > 100
    assert "| fig7 positive | fixed_k_hat |" in (tmp_path / "eval.md").read_text()


def test_ppo_runs_evaluate_too(tmp_path):
    from pead.study.evaluation import load_policy

    ppo.train(tiny(tmp_path, episodes=2, mode="3d"), ppo.PPOConfig(rollout_steps=16, epochs=1))
    a = load_policy(tmp_path)(np.zeros((3, 12), np.float32))
    assert a.shape == (3, 6) and np.all(np.abs(a) <= 0.8)


@pytest.mark.slow
def test_env_overrides_reach_training_and_evaluation(tmp_path):
    from pead.study.evaluation import compare

    tc = tiny(tmp_path, mode="3d", episodes=2, env="episode.max_steps=3, reward.overload_reward=-5")
    assert tc.env_config().reward.overload_reward == -5.0
    train(tc, FAST)
    res = compare(tmp_path, episodes=2)
    assert res["env"] == tc.env
    assert res["held_out"]["trained"]["steps"] == 3.0 and res["held_out"]["fixed_k_hat"]["steps"] == 3.0
    # Corner episodes end by the 3-step cap unless they overload sooner.
    corner_steps = [r["steps"] for c in res["corners"].values() for r in c.values()]
    assert max(corner_steps) == 3.0, corner_steps
