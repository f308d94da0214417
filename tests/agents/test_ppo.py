"""PPO: GAE handles terminations, truncations and reset rows; PEAD extends both heads of both
actors exactly; every mode trains; a resumed run continues bit-identically."""

import numpy as np
import pytest
import torch

from pead import _native
from pead.agents import ppo
from pead.agents.ppo import PPOAgent, PPOConfig, gae, train
from pead.learn.settings import TrainConfig

from tiny_runs import resume_is_bit_identical


def test_gae_cuts_at_terminations_bootstraps_truncations_and_skips_reset_rows():
    # One env: t0 normal, t1 truncated, t2 reset row, t3 terminated.
    rew = np.array([[1.0], [1.0], [0.0], [1.0]])
    val = np.array([[0.5], [0.5], [9.0], [0.5]])
    nxt = np.array([[0.5], [2.0], [9.0], [7.0]])
    term = np.array([[0.0], [0.0], [0.0], [1.0]])
    end = np.array([[0.0], [1.0], [0.0], [1.0]])
    valid = np.array([[True], [True], [False], [True]])
    adv = gae(rew, val, nxt, term, end, valid, gamma=0.9, lam=0.5)
    d1 = 1.0 + 0.9 * 2.0 - 0.5  # truncation: bootstrapped from V(final obs)
    assert adv[3, 0] == pytest.approx(1.0 - 0.5)  # termination: no bootstrap
    assert adv[2, 0] == 0.0
    assert adv[1, 0] == pytest.approx(d1)  # the chain stops at the episode end
    assert adv[0, 0] == pytest.approx((1.0 + 0.9 * 0.5 - 0.5) + 0.9 * 0.5 * d1)


def test_ppo_extension_maps_both_heads_of_both_actors():
    agent = PPOAgent(12, 3, PPOConfig(), seed=0)
    with torch.no_grad():
        for p in agent.actor.parameters():
            p.add_(0.1 * torch.randn_like(p))
    agent.old_actor.load_state_dict(agent.actor.state_dict())  # a sync, as before extension
    s = torch.randn(256, 12)
    rng = np.random.default_rng(0)
    paper = _native.ActionMapping("paper")
    ext = paper.extension
    E = torch.as_tensor(ext, dtype=torch.float32)
    with torch.no_grad():
        d0 = agent.actor(s)
    agent.extend(paper.f, ext)
    assert agent.act_dim == 6
    with torch.no_grad():
        for actor in (agent.actor, agent.old_actor):
            d = actor(s)
            torch.testing.assert_close(d.mean, d0.mean @ E, atol=1e-6, rtol=0)
            torch.testing.assert_close(d.stddev, d0.stddev @ E, atol=1e-6, rtol=0)
    # The mean head is exact for a general F too.
    general = _native.ActionMapping(rng.normal(size=(6, 3)))
    f2, ext2 = general.f, general.extension
    b = PPOAgent(12, 3, PPOConfig(), seed=1)
    with torch.no_grad():
        m0 = b.actor(s).mean
    b.extend(f2, ext2)
    with torch.no_grad():
        torch.testing.assert_close(b.actor(s).mean, m0 @ torch.as_tensor(ext2, dtype=torch.float32), atol=1e-5, rtol=0)


@pytest.mark.parametrize("mode, dims", [("6d", {6}), ("3d", {3}), ("pead", {3, 6})])


def test_every_ppo_mode_trains(tmp_path, mode, dims):
    tc = TrainConfig(mode=mode, episodes=6, extend_at=2, num_envs=2, threads=1, out=str(tmp_path))
    rows = train(tc, PPOConfig(rollout_steps=64, epochs=2))
    assert {r["action_dim"] for r in rows} == dims
    assert all(np.isfinite(r["reward"]) for r in rows)
    assert (tmp_path / "reward.png").exists() and (tmp_path / "checkpoint.pt").exists()


@pytest.mark.parametrize("extra", [{}, {"exploration": "sde", "sde_sample_steps": 5}, {"mean_bias_lr": 1e-3}],
                         ids=["paper", "sde", "mean_bias_lr"])
@pytest.mark.slow
def test_ppo_resume_continues_bit_identically(tmp_path, monkeypatch, extra):
    # gSDE's matrices and their stream are in the checkpoint (redrawn at episode ends and every
    # 5 steps), and so is an actor optimizer with the mean's bias in a group of its own.
    resume_is_bit_identical(tmp_path, monkeypatch, ppo.train, ppo.PPOConfig(rollout_steps=16, epochs=2, **extra),
                            episodes=12, extend_at="4", checkpoint_every=3, cut=6)
