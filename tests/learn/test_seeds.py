"""Training env seeds: every run seed gets its own streams, none of them a held-out test seed."""

import pytest

from pead.agents import ddpg, ppo
from pead.errors import ConfigError
from pead.learn.checkpoint import load_checkpoint
from pead.learn.settings import TEST_SEED_BASE, TrainConfig, held_out_seed, train_env_seeds


def test_run_seeds_share_no_env_seed_and_avoid_the_test_seeds():
    seeds = [s for run in range(100) for s in train_env_seeds(run, 64)]
    assert len(set(seeds)) == len(seeds)
    # Test seeds of 100 run seeds × up to 10 000 episodes each lie far below every training seed.
    assert min(seeds) > held_out_seed(99, 10_000) + 10_000 > TEST_SEED_BASE


def test_neighbouring_run_seeds_do_not_shift_into_each_other():
    # 0.1 seeded env i of run s with s + i: run 1 replayed runs 0's envs 1..3.
    assert not set(train_env_seeds(0, 4)) & set(train_env_seeds(1, 4))


@pytest.mark.parametrize("seed, num_envs", [(-1, 4), (2**16, 4), (0, 0), (0, 2**16 + 1)])
def test_out_of_range_seeds_are_config_errors(seed, num_envs):
    with pytest.raises(ConfigError, match="seed|num_envs"):
        train_env_seeds(seed, num_envs)


@pytest.mark.parametrize("algo", [ddpg, ppo])
def test_trainers_reset_their_envs_with_the_run_streams(tmp_path, algo):
    tc = TrainConfig(mode="3d", episodes=2, num_envs=2, seed=3, threads=1, out=str(tmp_path / "run"))
    algo.train(tc)
    envs = load_checkpoint(tmp_path / "run" / "checkpoint.pt")["env"]
    assert [int(e["seed"]) for e in envs] == train_env_seeds(3, 2)
