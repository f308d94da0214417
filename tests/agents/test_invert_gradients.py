"""``invert_gradients`` (DDPG, TD3): a linear actor head whose action gradient is scaled by the room
left to the bound (Hausknecht & Stone 2016). What it pins: the scaling itself, that the actor
step follows it (an actor pushed toward a bound settles at it, where a tanh head runs into its
flat tail), the exact PEAD extension on the linear head, and ``action_l2``
on it."""

import numpy as np
import pytest
import torch

from pead import agents
from pead.agents import ddpg, nets, td3
from pead.errors import ConfigError

from offpolicy_cases import FAST, Chain, fill_buffer, random_inputs

PAPER = Chain("3d,6d")


def test_the_gradient_is_scaled_by_the_room_left_toward_the_bound_it_pushes_to():
    a = torch.tensor([-0.8, -0.4, 0.0, 0.4, 0.8, 1.0])
    up, down = torch.full_like(a, -1.0), torch.full_like(a, 1.0)  # loss gradients: raise a, lower a
    torch.testing.assert_close(nets.invert_gradients(up, a, 0.8), -(0.8 - a) / 1.6)
    torch.testing.assert_close(nets.invert_gradients(down, a, 0.8), (a + 0.8) / 1.6)
    # At the bound a push outward vanishes, a push inward keeps its whole strength; past it the
    # push outward turns back inside.
    assert nets.invert_gradients(up, a, 0.8)[4] == 0 and nets.invert_gradients(down, a, 0.8)[4] == 1
    assert nets.invert_gradients(up, a, 0.8)[5] > 0


def _agent(name="ddpg", **over):
    cfg = agents.get(name).config({**FAST, **over})
    agent = (ddpg.DDPGAgent if name == "ddpg" else td3.TD3Agent)(12, PAPER.dim, 0.8, cfg, 0)
    fill_buffer(agent, PAPER.dim)
    return agent


def test_an_actor_pushed_to_a_bound_settles_at_it_instead_of_freezing_past_it():
    """A critic that rewards a large first action (Q = 50·a₀) drives the actor to the bound: the
    tanh head saturates (its pre-activation runs past 2, where it freezes); the inverted one
    settles at the bound, the states it overshoots pulled back by the same rule (the env clips
    the rest)."""
    x = random_inputs(PAPER.dim)[0].float()
    for agent in (_agent(invert_gradients=True), _agent()):
        for p in agent.critic.parameters():
            p.requires_grad_(False)
        agent.critic.forward = lambda obs, act: 50.0 * act[:, :1]
        for _ in range(300):
            agent._actor_step(x)
        with torch.no_grad():
            z = agent.actor.pre_squash(x)[:, 0]
            a = agent.actor(x)[:, 0]
        if agent.cfg.invert_gradients:
            assert agent.actor.squash == "linear"
            assert abs(float(a.mean()) - 0.8) < 0.05 and float(a.max()) < 1.2, a
        else:
            assert float(z.abs().mean()) > 2.0, "the tanh head saturates where the inverted one does not"


@pytest.mark.parametrize("name", ["ddpg", "td3"])
def test_the_linear_head_extends_exactly_and_acts_inside_the_box(name):
    agent = _agent(name, invert_gradients=True)
    assert agent.actor.squash == "linear"
    for _ in range(20):
        agent.update(agent.buffer.sample(16))
    x = random_inputs(PAPER.dim)[0].float()
    obs = x.numpy()
    before = agent.act(obs, explore=False) @ PAPER.ext
    for f, ext in PAPER.steps:
        agent.extend(f, ext)
    np.testing.assert_allclose(agent.act(obs, explore=False), before, atol=1e-6)
    assert np.abs(agent.act(obs, explore=True)).max() <= 0.8


def test_on_the_linear_head_action_l2_pulls_the_action_itself_toward_zero():
    """With no critic gradient (Q constant) only ``action_l2`` moves the actor: toward a = 0."""
    x = random_inputs(PAPER.dim)[0].float()
    agent = _agent(invert_gradients=True, action_l2=1.0)
    agent.critic.forward = lambda obs, act: 0.0 * act[:, :1]
    with torch.no_grad():
        agent.actor.out.bias.fill_(0.5)
    before = float(agent.actor(x).abs().mean())
    for _ in range(50):
        agent._actor_step(x)
    assert float(agent.actor(x).abs().mean()) < 0.5 * before


def test_a_wider_box_keeps_a_push_at_the_bound_and_reads_the_critic_there():
    """``invert_box`` 1.25: a critic that rewards a large first action drives the actor past the
    env's bound, toward 1.25 × 0.8 = 1.0, where box 1 stops at 0.8; the critic is read at the
    clipped action, so a critic that is flat past the bound (Q = 50·clip(a₀)) still pushes."""
    x = random_inputs(PAPER.dim)[0].float()
    ends = {}
    for box in (1.0, 1.25):
        agent = _agent(invert_gradients=True, invert_box=box)
        for p in agent.critic.parameters():
            p.requires_grad_(False)
        seen: list[float] = []

        def q(obs, act, seen=seen):
            seen.append(float(act[:, 0].abs().max()))  # where the actor step reads the critic
            return 50.0 * act[:, :1]

        agent.critic.forward = q
        for _ in range(300):
            agent._actor_step(x)
        with torch.no_grad():
            ends[box] = float(agent.actor(x)[:, 0].mean())
        if box > 1:
            assert max(seen) <= 0.8 + 1e-6, "past the bound the critic is read at the bound"
    assert abs(ends[1.0] - 0.8) < 0.05
    assert 0.85 < ends[1.25] < 1.05, ends
    # The env applies the bound: exploration's actions stay inside it.
    assert np.abs(agent.act(x.numpy(), explore=True)).max() <= 0.8


@pytest.mark.parametrize("name", ["ddpg", "td3"])
def test_a_box_narrower_than_the_bound_is_refused_by_name(name):
    with pytest.raises(ConfigError, match=f"{name}.invert_box"):
        agents.get(name).config({"invert_box": 0.9})
