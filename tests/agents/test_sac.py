"""SAC: the squashed Gaussian's log-density is torch's; PEAD extends the mean and log-std heads,
both critics, both critic targets and the replay actions exactly and moves the entropy target to
the new dimension, keeping log α; a mapping the squash cannot follow is refused; every mode
trains through ``pead train --algo sac``, and ``pead eval`` reads the run; a stopped run resumes
bit-identically; with the "inside" noise the extended policy samples the reduced one's
actions and log-densities exactly, and its log-density is that of the surface it draws on."""

import copy

import numpy as np
import pytest
import torch
from offpolicy_cases import CHAINS, FAST, Chain, assert_critics_extended, fill_buffer, float64, perturb, \
    random_inputs, trains_through_the_cli
from tiny_runs import resume_is_bit_identical
from torch.distributions import AffineTransform, Normal, TanhTransform, TransformedDistribution

from pead import _native
from pead.agents import ALGOS, sac
from pead.agents.sac import SACAgent, SACConfig
from pead.errors import ConfigError
from pead.learn.settings import OBS_SCALE



@float64
def test_squashed_gaussian_log_density_is_that_of_bound_times_tanh_of_the_gaussian():
    agent = SACAgent(12, 3, 0.8, SACConfig(hidden=32, buffer_size=8), seed=0)
    s, _, _ = random_inputs(3)
    a, logp = agent.actor.sample(s)
    mu, log_std = agent.actor(s)
    dist = TransformedDistribution(Normal(mu, log_std.exp()), [TanhTransform(), AffineTransform(0.0, 0.8)])
    # Away from the bound, where torch's atanh of the action is still accurate.
    inner = (a.abs() < 0.79).all(-1)
    torch.testing.assert_close(logp[inner], dist.log_prob(a).sum(-1)[inner], atol=1e-6, rtol=1e-6)
    assert torch.all(a.abs() <= 0.8)
    torch.testing.assert_close(agent.actor.deterministic(s), 0.8 * torch.tanh(mu))


@pytest.mark.parametrize("chain", CHAINS.values(), ids=CHAINS.keys())
@float64
def test_sac_extension_preserves_mean_action_log_std_every_critic_and_replay_actions(chain):
    c = Chain(chain)
    agent = SACAgent(12, c.dim, 0.8, SACConfig(hidden=32, buffer_size=512), seed=1)
    perturb(agent.actor, agent.critics.qf1_target, agent.critics.qf2_target)
    with torch.no_grad():
        agent.log_alpha.fill_(-1.7)
    s, _, _ = random_inputs(c.dim)
    e = torch.as_tensor(c.ext)
    with torch.no_grad():
        mean0, (_, log_std0) = agent.actor.deterministic(s), agent.actor(s)
    before = copy.deepcopy(agent.critics)
    acts = fill_buffer(agent, c.dim)
    targets = [agent.target_entropy]

    for f, ext in c.steps:
        agent.extend(f, ext)
        targets.append(agent.target_entropy)

    assert agent.act_dim == 6
    assert targets == [-float(d) for d in (c.dim, *(ext.shape[1] for _, ext in c.steps))]
    assert agent.log_alpha.item() == -1.7
    with torch.no_grad():
        torch.testing.assert_close(agent.actor.deterministic(s), mean0 @ e, atol=1e-6, rtol=0)
        # Each full dimension's σ is its reduced dimension's: every marginal is the old one.
        torch.testing.assert_close(agent.actor(s)[1], log_std0 @ e, atol=1e-6, rtol=0)
    assert_critics_extended(before, agent.critics, c)
    np.testing.assert_allclose(agent.buffer.act[:100], acts @ c.ext.astype(np.float32), atol=1e-6)
    for _ in range(4):  # training goes on in 6-D
        assert all(np.isfinite(float(v)) for v in agent.update(agent.buffer.sample(32)).values())


def test_sac_refuses_a_mapping_its_squash_cannot_follow():
    general = _native.ActionMapping(np.random.default_rng(0).normal(size=(6, 3)))
    agent = SACAgent(12, 3, 0.8, SACConfig(hidden=32, buffer_size=8))
    with pytest.raises(ValueError, match="column-copying"):
        agent.extend(general.f, general.extension)
    assert agent.act_dim == 3


@pytest.mark.parametrize("mode, dims", [("3d", [3] * 4), ("6d", [6] * 4), ("pead", [3, 3, 6, 6])])
@pytest.mark.slow
def test_every_sac_mode_trains_through_the_cli(tmp_path, monkeypatch, mode, dims):
    assert ALGOS["sac"] is sac.ALGO
    trains_through_the_cli(tmp_path, monkeypatch, "sac", mode, dims)


@pytest.mark.parametrize("extend_noise", ["split", "inside"])
@pytest.mark.slow
def test_sac_resume_after_a_stop_is_bit_identical(tmp_path, monkeypatch, extend_noise):
    resume_is_bit_identical(tmp_path, monkeypatch, sac.train, SACConfig(**FAST, extend_noise=extend_noise))


@pytest.mark.parametrize("chain", CHAINS.values(), ids=CHAINS.keys())
@float64
def test_sac_inside_noise_samples_the_reduced_policy_exactly_after_the_extension(chain):
    c = Chain(chain)
    agent = SACAgent(12, c.dim, 0.8, SACConfig(hidden=32, buffer_size=8, extend_noise="inside"), seed=1)
    perturb(agent.actor)
    s, _, _ = random_inputs(c.dim)
    torch.manual_seed(5)
    a0, logp0 = agent.actor.sample(s)
    for f, ext in c.steps:
        agent.extend(f, ext)
    torch.manual_seed(5)
    a, logp = agent.actor.sample(s)
    assert agent.act_dim == 6 and agent.target_entropy == -float(c.dim)
    torch.testing.assert_close(a, a0 @ torch.as_tensor(c.ext), atol=1e-6, rtol=0)
    torch.testing.assert_close(logp, logp0, atol=1e-6, rtol=0)


@float64
def test_sac_inside_log_density_is_taken_on_the_surface_its_tied_noise_draws():
    c = Chain(CHAINS["paper"])
    agent = SACAgent(12, c.dim, 0.8, SACConfig(hidden=32, buffer_size=8, extend_noise="inside"), seed=2)
    agent.extend(c.f, c.ext)
    perturb(agent.actor)  # the copies' means and σ now differ
    s = random_inputs(c.dim, n=3)[0]
    e = torch.as_tensor(c.ext)
    for i in range(len(s)):
        torch.manual_seed(i)
        _, logp = agent.actor.sample(s[i:i + 1])
        torch.manual_seed(i)
        z = torch.randn(1, c.dim)
        mu, log_std = agent.actor(s[i:i + 1])
        jac = torch.autograd.functional.jacobian(lambda z: 0.8 * torch.tanh(mu + log_std.exp() * (z @ e)), z)
        jac = jac.reshape(6, c.dim)
        # The density on the surface: N(z) / √det(JᵀJ), in the old space's measure carried by E.
        expected = (Normal(0.0, 1.0).log_prob(z).sum() - 0.5 * torch.logdet(jac.T @ jac)
                    + 0.5 * e.sum(-1).log().sum())
        torch.testing.assert_close(logp[0], expected, atol=1e-6, rtol=1e-6)


def test_an_unknown_sac_extend_noise_is_a_config_error_naming_it():
    with pytest.raises(ConfigError, match=r"sac\.extend_noise"):
        SACConfig(extend_noise="keep")


def test_sac_actor_out_init_starts_the_mean_action_at_fixed_k_hat():
    # Observations of the size the networks see after their fixed scaling (OBS_SCALE).
    obs = (np.random.default_rng(0).normal(size=(64, 12)) * OBS_SCALE).astype(np.float32)
    small = SACAgent(12, 6, 0.8, SACConfig(hidden=64, actor_out_init=3e-3), seed=0).act(obs, explore=False)
    default = SACAgent(12, 6, 0.8, SACConfig(hidden=64), seed=0).act(obs, explore=False)
    assert np.abs(small).max() < 0.02
    # torch's default init is what the small one replaces: its mean actions are far from 0.
    assert np.abs(default).max() > 0.1


def test_a_negative_sac_actor_out_init_is_a_config_error_naming_it():
    with pytest.raises(ConfigError, match=r"sac\.actor_out_init"):
        SACConfig(actor_out_init=-1e-3)


def test_sac_action_l2_adds_the_mean_squared_pre_tanh_mean_to_the_actor_loss():
    losses = []
    for l2 in (0.0, 0.5):
        agent = SACAgent(12, 3, 0.8, SACConfig(**FAST, action_l2=l2), seed=0)
        fill_buffer(agent, 3)
        batch = agent.buffer.sample(16)
        obs = torch.as_tensor(batch[0], dtype=torch.float32)
        mu_sq = agent.actor.pre_squash(obs).pow(2).mean().item()
        torch.manual_seed(1)  # the same sampled actions in both agents' actor step
        losses.append(agent.update(batch)["losses/actor_loss"].item())
    assert mu_sq > 1e-3
    assert losses[1] - losses[0] == pytest.approx(0.5 * mu_sq, rel=1e-4)


def test_a_negative_sac_action_l2_is_a_config_error_naming_it():
    with pytest.raises(ConfigError, match=r"sac\.action_l2"):
        SACConfig(action_l2=-0.1)


@pytest.mark.parametrize("target_action, independent", [("mean", True), ("sample", False)])
def test_sac_mean_target_bootstraps_from_the_mean_action_not_a_sample(target_action, independent):
    critics = []
    for rng_seed in (1, 2):
        agent = SACAgent(12, 3, 0.8, SACConfig(**FAST, target_action=target_action), seed=0)
        fill_buffer(agent, 3)
        batch = agent.buffer.sample(16)
        torch.manual_seed(rng_seed)  # what a sampled next action would draw from
        agent.update(batch, train_actor=False)
        critics.append(agent.critics.qf1.q.weight.detach().clone())
    assert torch.equal(critics[0], critics[1]) == independent


def test_an_unknown_sac_target_action_is_a_config_error_naming_it():
    with pytest.raises(ConfigError, match=r"sac\.target_action"):
        SACConfig(target_action="max")
