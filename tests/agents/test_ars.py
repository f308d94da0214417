"""ARS: its step follows the better side of each pair, the pairs replay one episode, PEAD's
extension preserves the applied action exactly, every mode trains and a resumed run continues
bit-identically."""

import numpy as np
import pytest

from pead.agents import ars
from pead.agents.ars import ARSAgent, ARSConfig
from pead.errors import ConfigError
from pead.learn.settings import TRAIN_SEED_BASE, TRAIN_SEED_STRIDE, TrainConfig, held_out_seed, tuning_seeds
from pead.learn.stages import StagePlan
from tiny_runs import resume_is_bit_identical, tiny


def test_a_step_moves_theta_toward_the_better_side_of_each_pair():
    agent = ARSAgent(3, ARSConfig(directions=1, top=8, step=0.1), np.random.default_rng(0))
    delta = np.array([[1.0, 0.0, 0.0]])
    agent.update(delta, np.array([5.0]), np.array([3.0]))
    # One pair: σ_R = |r⁺ − r⁻|/2, so the step is 2α along δ, whatever the returns' scale.
    np.testing.assert_allclose(agent.b, [0.2, 0.0, 0.0])
    agent.update(delta, np.array([1.0]), np.array([100.0]))
    np.testing.assert_allclose(agent.b, [0.0, 0.0, 0.0], atol=1e-12)


def test_only_the_top_pairs_by_best_return_step_theta():
    agent = ARSAgent(2, ARSConfig(directions=2, top=1, step=0.1), np.random.default_rng(0))
    delta = np.array([[1.0, 0.0], [0.0, 1.0]])
    agent.update(delta, np.array([10.0, 0.0]), np.array([9.0, 5.0]))
    assert agent.b[0] > 0 and agent.b[1] == 0.0


@pytest.mark.parametrize("stages", ["3d,6d", "1d,3d,6d", "1d,6d"])
def test_pead_extension_applies_the_same_action_in_every_state(stages):
    plan = StagePlan.parse("pead", stages, ",".join(str(i + 1) for i in range(stages.count(","))))
    rng = np.random.default_rng(1)
    agent = ARSAgent(plan.mapping(0).dim, ARSConfig(policy="linear"), rng)
    agent.set_theta(rng.standard_normal(len(agent.theta)))
    agent.mean, agent.std = rng.standard_normal(12), rng.uniform(0.5, 2.0, 12)
    obs = rng.standard_normal((16, 12))
    for k in range(len(plan.names) - 1):
        before = plan.mapping(k).extend(agent.act(agent.theta, obs, np.inf))
        agent.extend(*plan.step_mapping(k))
        after = plan.mapping(k + 1).extend(agent.act(agent.theta, obs, np.inf))
        np.testing.assert_allclose(after, before, atol=1e-12, rtol=0)
        assert agent.act_dim == plan.mapping(k + 1).dim


def test_a_pair_replays_one_episode_so_a_zero_perturbation_gives_equal_returns(tmp_path, monkeypatch):
    # The pairs' episodes run in different env slots and batches (3 pairs on 2 envs); only the
    # reset seed decides the episode.
    seen = []
    real = ARSAgent.update

    def record(self, delta, r_plus, r_minus, step=None):
        seen.append((r_plus.copy(), r_minus.copy()))
        return real(self, delta, r_plus, r_minus, step)

    monkeypatch.setattr(ARSAgent, "update", record)
    monkeypatch.setattr(ARSAgent, "directions", lambda self: np.zeros((self.cfg.directions, len(self.theta))))
    ars.train(tiny(tmp_path, mode="6d", episodes=12, num_envs=2), ARSConfig(directions=3))
    assert len(seen) == 2
    for r_plus, r_minus in seen:
        np.testing.assert_array_equal(r_plus, r_minus)
        assert len(set(r_plus)) == 3  # a different episode for each pair
    assert not np.array_equal(seen[0][0], seen[1][0])  # and new ones each iteration


def test_pair_seeds_are_training_seeds_never_test_seeds():
    s = ars.pair_seeds(3, 10, 5)
    assert len(set(s)) == 5 and s == [TRAIN_SEED_BASE + 3 * TRAIN_SEED_STRIDE + 10 + i for i in range(5)]
    # No held-out episode of any run seed (20 per seed) and no tuning episode is a pair's.
    last = ars.pair_seeds(TRAIN_SEED_STRIDE - 1, TRAIN_SEED_STRIDE - 1, 1)[0]
    assert held_out_seed(TRAIN_SEED_STRIDE - 1, 20) + 20 <= ars.pair_seeds(0, 0, 1)[0]
    assert last < tuning_seeds(0, 1).start
    assert set(s).isdisjoint(ars.pair_seeds(4, 10, 5))
    with pytest.raises(ConfigError, match="episode pairs"):
        ars.pair_seeds(0, 2**16 - 1, 2)


@pytest.mark.parametrize("values, field", [({"policy": "mlp"}, "ars.policy"), ({"top": 0}, "ars.top"),
                                           ({"directions": 0}, "ars.directions"), ({"noise": 0.0}, "ars.noise"),
                                           ({"step": -1.0}, "ars.step"), ({"step_final": 1.5}, "ars.step_final"),
                                           ({"step_final": -0.1}, "ars.step_final")])
def test_bad_hyperparameters_are_config_errors_naming_the_field(values, field):
    with pytest.raises(ConfigError, match=field):
        ARSConfig(**values)


def test_the_step_falls_linearly_with_the_episodes_played_to_its_final_fraction(tmp_path, monkeypatch):
    cfg = ARSConfig(step=0.2, step_final=0.25)
    assert [cfg.step_at(p) for p in (0.0, 0.5, 1.0, 2.0)] == pytest.approx([0.2, 0.125, 0.05, 0.05])
    assert ARSConfig(step=0.2).step_at(1.0) == 0.2  # the default keeps ARS's constant step
    steps = []
    real = ARSAgent.update

    def record(self, delta, r_plus, r_minus, step=None):
        steps.append(step)
        return real(self, delta, r_plus, r_minus, step)

    monkeypatch.setattr(ARSAgent, "update", record)
    # 2 pairs = 4 episodes per iteration: the steps come after 4, 8, 12 and 16 of 16 episodes.
    ars.train(tiny(tmp_path, mode="6d", episodes=16, num_envs=2), ARSConfig(directions=2, step=0.2, step_final=0.0))
    assert steps == pytest.approx([0.15, 0.1, 0.05, 0.0])


@pytest.mark.parametrize("mode, dims", [("6d", {6}), ("3d", {3}), ("pead", {3, 6})])
@pytest.mark.parametrize("policy", ["bias", "linear"])
def test_every_ars_mode_trains(tmp_path, mode, dims, policy):
    rows = ars.train(TrainConfig(mode=mode, episodes=8, extend_at="4", num_envs=2, threads=1, out=str(tmp_path)),
                     ARSConfig(directions=2, policy=policy))
    assert len(rows) == 8 and {r["action_dim"] for r in rows} == dims
    assert all(np.isfinite(r["reward"]) for r in rows)
    assert (tmp_path / "reward.png").exists() and (tmp_path / "checkpoint.pt").exists()


@pytest.mark.parametrize("policy", ["bias", "linear"])
@pytest.mark.slow
def test_ars_resume_continues_bit_identically(tmp_path, monkeypatch, policy):
    # The normaliser's sums and the search's stream are in the checkpoint, and the pair counter
    # picks up the episode seeds where the cut run left them.
    resume_is_bit_identical(tmp_path, monkeypatch, ars.train, ARSConfig(directions=2, policy=policy, step_final=0.1),
                            episodes=16, extend_at="4", checkpoint_every=4, cut=8)
