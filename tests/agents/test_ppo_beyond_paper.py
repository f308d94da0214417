"""PPO's options beyond the paper. gSDE (``PPOConfig.exploration = "sde"``): for a fresh
noise matrix an action has the policy's Gaussian law, so the likelihood ratio stays right; the
noise is held while the state is (white noise is not; the matrices' redraws and stream:
tests/learn/test_noise.py). ``mean_bias_lr`` gives the mean head's bias its own learning rate. Bad settings
are ConfigErrors naming the key."""

import numpy as np
import pytest
import torch

from pead.agents.ppo import PPOAgent, PPOConfig
from pead.errors import ConfigError


def _agent(act_dim: int = 6) -> tuple[PPOAgent, np.ndarray]:
    agent = PPOAgent(12, act_dim, PPOConfig(hidden=16), seed=0)
    obs = np.random.default_rng(1).normal(size=(1, 12)).astype(np.float32) * [1, 1, 1, 0.01, 0.01, 0.01, 5, 5, 5, 0.2, 0.2, 0.2]
    return agent, obs.astype(np.float32)


def test_for_a_fresh_matrix_an_sde_action_has_the_policy_law():
    agent, obs = _agent()
    n = 20_000
    many = np.repeat(obs, n, axis=0)
    theta = np.random.default_rng(2).standard_normal((n, 16, 6))
    a, logp = agent.sample(many, theta)
    with torch.no_grad():
        dist = agent.old_actor(torch.as_tensor(obs))
    z = (a - dist.mean.numpy()) / dist.stddev.numpy()
    np.testing.assert_allclose(z.mean(0), 0, atol=0.03)
    np.testing.assert_allclose(z.std(0), 1, atol=0.03)
    np.testing.assert_allclose(np.corrcoef(z.T) - np.eye(6), 0, atol=0.04)  # independent gains
    np.testing.assert_allclose(logp, dist.log_prob(torch.as_tensor(a)).sum(-1).numpy(), rtol=1e-5, atol=1e-5)


def test_sde_noise_is_held_while_the_state_is_and_white_noise_is_not():
    agent, obs = _agent()
    theta = np.random.default_rng(3).standard_normal((1, 16, 6))
    first, again = agent.sample(obs, theta)[0], agent.sample(obs, theta)[0]
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(agent.sample(obs)[0], agent.sample(obs)[0])
    other = agent.sample(obs, np.random.default_rng(4).standard_normal((1, 16, 6)))[0]
    assert not np.array_equal(first, other)


@pytest.mark.parametrize("key, value", [("exploration", "pink"), ("sde_sample_steps", -1)])
def test_a_bad_sde_setting_is_a_config_error_naming_it(key, value):
    with pytest.raises(ConfigError, match=rf"ppo\.{key}"):
        PPOConfig(**{key: value})



def test_mean_bias_lr_moves_only_the_mean_heads_bias_at_its_own_rate():
    obs = torch.as_tensor(np.random.default_rng(5).normal(size=(32, 12)), dtype=torch.float32)
    moved = {}
    for lr in (0.0, 1e-2):
        agent = PPOAgent(12, 6, PPOConfig(hidden=16, mean_bias_lr=lr), seed=0)
        before = {n: p.detach().clone() for n, p in agent.actor.named_parameters()}
        dist = agent.actor(obs)
        (dist.mean.sum() + dist.stddev.sum()).backward()
        agent.actor_opt.step()  # Adam's first step: about lr per weight
        moved[lr] = {n: (p.detach() - before[n]).abs().max().item() for n, p in agent.actor.named_parameters()}
    assert moved[1e-2]["mu.bias"] == pytest.approx(1e-2, rel=1e-3)
    assert moved[0.0]["mu.bias"] == pytest.approx(1e-4, rel=1e-3)
    assert {n: v for n, v in moved[1e-2].items() if n != "mu.bias"} == {n: v for n, v in moved[0.0].items() if n != "mu.bias"}


def test_a_negative_mean_bias_lr_is_a_config_error_naming_it():
    with pytest.raises(ConfigError, match=r"ppo\.mean_bias_lr"):
        PPOConfig(mean_bias_lr=-1e-3)
