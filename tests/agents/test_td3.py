"""TD3: PEAD extends actor, actor target, both critics, both critic targets, the replay
actions and both noises exactly; the actor and the targets move every second update; every mode
trains through ``pead train --algo td3``, and ``pead eval`` reads the run; a stopped run
resumes bit-identically."""

import copy

import numpy as np
import pytest
import torch
from offpolicy_cases import CHAINS, FAST, Chain, assert_critics_extended, fill_buffer, float64, perturb, \
    random_inputs, trains_through_the_cli
from tiny_runs import resume_is_bit_identical

from pead.agents import ALGOS, td3
from pead.agents.td3 import TD3Agent, TD3Config



@pytest.mark.parametrize("chain", CHAINS.values(), ids=CHAINS.keys())
@float64
def test_td3_extension_preserves_policy_every_critic_replay_actions_and_noises(chain):
    c = Chain(chain)
    agent = TD3Agent(12, c.dim, 0.8, TD3Config(hidden=32, buffer_size=512), seed=1)
    perturb(agent.actor_target, agent.critics.qf1_target, agent.critics.qf2_target)
    s, _, _ = random_inputs(c.dim)
    e = torch.as_tensor(c.ext)
    with torch.no_grad():
        pi, pi_t = agent.actor(s), agent.actor_target(s)
    before = copy.deepcopy(agent.critics)
    acts = fill_buffer(agent, c.dim)

    for f, ext in c.steps:
        agent.extend(f, ext)

    assert agent.act_dim == 6
    with torch.no_grad():
        torch.testing.assert_close(agent.actor(s), pi @ e, atol=1e-6, rtol=0)
        torch.testing.assert_close(agent.actor_target(s), pi_t @ e, atol=1e-6, rtol=0)
    assert_critics_extended(before, agent.critics, c)
    np.testing.assert_allclose(agent.buffer.act[:100], acts @ c.ext.astype(np.float32), atol=1e-6)
    # Each full dimension takes its reduced dimension's σ and clip (the chains copy columns).
    np.testing.assert_allclose(agent.explore_std, np.full(6, 0.1 * 0.8))
    np.testing.assert_allclose(agent.smooth_std, np.full(6, 0.2 * 0.8))
    np.testing.assert_allclose(agent.smooth_clip, np.full(6, 0.5 * 0.8))
    for _ in range(4):  # training goes on in 6-D
        assert all(np.isfinite(float(v)) for v in agent.update(agent.buffer.sample(32)).values())


def test_td3_moves_actor_and_targets_only_every_second_update():
    agent = TD3Agent(12, 3, 0.8, TD3Config(hidden=32, buffer_size=64), seed=0)
    fill_buffer(agent, 3, 64)
    nets = {"actor": agent.actor, "actor_target": agent.actor_target, "qf1_target": agent.critics.qf1_target,
            "qf2_target": agent.critics.qf2_target}
    snap = lambda: {n: [p.detach().clone() for p in net.parameters()] for n, net in nets.items()}  # noqa: E731
    same = lambda a, b: all(torch.equal(x, y) for x, y in zip(a, b))  # noqa: E731
    start = snap()
    first = agent.update(agent.buffer.sample(16))
    assert "losses/actor_loss" not in first and all(same(start[n], v) for n, v in snap().items())
    assert "losses/actor_loss" in agent.update(agent.buffer.sample(16))
    assert not any(same(start[n], v) for n, v in snap().items())


@pytest.mark.parametrize("mode, dims", [("3d", [3] * 4), ("6d", [6] * 4), ("pead", [3, 3, 6, 6])])
@pytest.mark.slow
def test_every_td3_mode_trains_through_the_cli(tmp_path, monkeypatch, mode, dims):
    assert ALGOS["td3"] is td3.ALGO
    trains_through_the_cli(tmp_path, monkeypatch, "td3", mode, dims)


@pytest.mark.slow
def test_td3_resume_after_a_stop_is_bit_identical(tmp_path, monkeypatch):
    resume_is_bit_identical(tmp_path, monkeypatch, td3.train, TD3Config(**FAST))
