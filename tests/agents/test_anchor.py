"""``anchor``: after a PEAD extension DDPG's actor can be held near the extended policy by a
trust region. What it pins: the anchor is the exact extended policy, an anchored actor step moves
the policy less than a free one on the same batch, a checkpoint carries the anchor, and without
an extension (or with weight 0) there is none."""

import copy

import numpy as np
import pytest
import torch

from pead import agents
from pead.agents import ddpg
from pead.errors import ConfigError

from offpolicy_cases import FAST, Chain, fill_buffer, random_inputs

PAPER = Chain("3d,6d")


def _extended(anchor: float) -> ddpg.DDPGAgent:
    agent = ddpg.DDPGAgent(12, PAPER.dim, 0.8, agents.get("ddpg").config({**FAST, "anchor": anchor}), 0)
    fill_buffer(agent, PAPER.dim)
    for _ in range(20):
        agent.update(agent.buffer.sample(16))
    agent.extend(PAPER.f, PAPER.ext)
    return agent


def test_the_anchor_is_the_extended_policy_and_holds_an_actor_step_closer_to_it():
    x = random_inputs(PAPER.dim)[0].float()
    anchored, free = _extended(10.0), _extended(0.0)
    assert free.anchor_actor is None
    with torch.no_grad():
        torch.testing.assert_close(anchored.anchor_actor(x), anchored.actor(x), rtol=0, atol=0)
    batch = anchored.buffer.sample(64)
    moved = {}
    for name, agent in (("anchored", anchored), ("free", free)):
        with torch.no_grad():
            before = agent.actor(x).clone()
        for _ in range(30):
            agent._actor_step(torch.as_tensor(batch.obs, dtype=torch.float32))
        with torch.no_grad():
            moved[name] = float((agent.actor(x) - before).pow(2).mean())
    assert 0 < moved["anchored"] < 0.5 * moved["free"], moved


def test_a_checkpoint_carries_the_anchor():
    x = random_inputs(PAPER.dim)[0].float()
    agent = _extended(1.0)
    for _ in range(10):
        agent.update(agent.buffer.sample(16))
    state = copy.deepcopy(agent.state_dict())
    fresh = ddpg.DDPGAgent(12, PAPER.dim, 0.8, agent.cfg, 1)
    fresh.load_state_dict(state, PAPER.f, PAPER.ext)
    with torch.no_grad():
        np.testing.assert_array_equal(fresh.anchor_actor(x).numpy(), agent.anchor_actor(x).numpy())
        assert not torch.equal(agent.anchor_actor(x), agent.actor(x)), "the actor moved, the anchor did not"


def test_a_negative_anchor_is_a_config_error_naming_it():
    with pytest.raises(ConfigError, match=r"ddpg\.anchor"):
        agents.get("ddpg").config({"anchor": -1.0})
