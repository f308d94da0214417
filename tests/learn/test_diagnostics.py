"""The learning diagnostics measure what they say, and never change what training computes."""

import csv

import numpy as np
import pytest
import torch

from pead.learn.diagnostics import EpisodeTrace, return_to_go, saturation, unexpressed_fraction
from pead.learn.stages import stage_mapping


def test_return_to_go_discounts_every_later_reward():
    g = return_to_go(np.array([1.0, 2.0, 4.0]), 0.5)
    np.testing.assert_allclose(g, [1 + 0.5 * 2 + 0.25 * 4, 2 + 0.5 * 4, 4])


def test_saturation_is_the_fraction_beyond_the_threshold_per_dimension():
    z = np.array([[3.0, 0.0], [-2.5, 1.9], [0.0, -2.1], [0.1, 0.0]])
    np.testing.assert_allclose(saturation(z), [0.5, 0.25])


def test_unexpressed_fraction_is_zero_inside_f_and_one_outside():
    f = stage_mapping("3d").f  # 6x3: [Δp, Δz, Δo]
    inside = np.array([[1.0, 1.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 2.0, 2.0, 2.0]])
    outside = np.array([[1.0, -1.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, -1.0, 0.0]])
    assert unexpressed_fraction(inside, f) == pytest.approx(0.0, abs=1e-12)
    assert unexpressed_fraction(outside, f) == pytest.approx(1.0)


def _filled_trace(n_episodes: int = 3) -> EpisodeTrace:
    trace = EpisodeTrace(num_envs=2, gamma=0.9, every=n_episodes)
    rng = np.random.default_rng(0)
    for _ in range(n_episodes):
        for _ in range(5):
            trace.add(np.array([True, False]), rng.normal(size=(2, 12)), rng.uniform(-1, 1, (2, 6)), rng.normal(size=2))
        trace.end(0)
    return trace


def test_a_critic_that_predicts_the_return_correlates_perfectly():
    trace = _filled_trace()
    returns = np.concatenate([d[2] for d in trace._done])
    lookup = {tuple(o): g for d in trace._done for o, g in zip(d[0], d[2])}
    oracle = lambda o, a: torch.tensor([lookup[tuple(r)] for r in o.double().numpy()])  # noqa: E731
    out = trace.summary(oracle, dtype=torch.float64)
    assert out["q_return_corr"] == pytest.approx(1.0)
    assert out["q_mean"] == pytest.approx(returns.mean()) == pytest.approx(out["return_to_go_mean"])
    assert not trace.due()


def test_the_trace_round_trips_through_its_state_dict():
    trace = _filled_trace(4)
    trace.add(np.array([True, True]), np.ones((2, 12)), np.zeros((2, 6)), np.ones(2))
    copy = EpisodeTrace(num_envs=2, gamma=0.9, every=4)
    copy.load_state_dict(trace.state_dict())
    for a, b in zip(copy._done, trace._done):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    assert [len(e) for e in copy._open] == [len(e) for e in trace._open]


@pytest.mark.slow
def test_a_ddpg_run_logs_the_diagnostics_to_progress_csv(tmp_path):
    from pead.agents.ddpg import DDPGConfig, train
    from pead.learn.settings import TrainConfig

    train(TrainConfig(mode="pead", episodes=24, extend_at="12", num_envs=2, threads=1, out=str(tmp_path)),
          DDPGConfig(learning_starts_episode=2, batch_size=16))
    with open(tmp_path / "progress.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert rows[0]["q_mean"] == "" and rows[-1]["q_mean"] != ""
    assert -1.0 <= float(rows[-1]["q_return_corr"]) <= 1.0
    assert 0.0 <= float(rows[-1]["saturation_max"]) <= 1.0
    # After the extension at 12 the critic's gradient outside the 3-D space is measured.
    assert 0.0 <= float(rows[-1]["unexpressed_grad"]) <= 1.0


@pytest.mark.slow
def test_a_ppo_run_logs_its_policy_spread_and_value_against_the_return(tmp_path):
    from pead.agents.ppo import PPOConfig, train
    from pead.learn.settings import TrainConfig

    train(TrainConfig(mode="6d", episodes=12, num_envs=2, threads=1, out=str(tmp_path)), PPOConfig(rollout_steps=32))
    with open(tmp_path / "progress.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert float(rows[-1]["policy_std_mean"]) > 0
    assert rows[-1]["q_mean"] != "" and -1.0 <= float(rows[-1]["q_return_corr"]) <= 1.0
