"""``anchor``: after a PEAD extension the actors (DDPG, TD3, and SAC's mean action) can be held
near the extended policy by a trust region (``pead.learn.extend.Anchor``). What it pins: the anchor is the
exact extended policy, anchored updates move the policy less than free ones on the same batches,
a checkpoint carries the anchor, and without the weight there is none."""

import copy

import numpy as np
import pytest
import torch

from pead import agents
from pead.agents import ddpg, sac, td3
from pead.errors import ConfigError

from offpolicy_cases import FAST, Chain, fill_buffer, random_inputs

PAPER = Chain("3d,6d")
AGENTS = {"ddpg": ddpg.DDPGAgent, "td3": td3.TD3Agent, "sac": sac.SACAgent}


def _action(agent, x):
    """The actor's deterministic action (SAC's mean action)."""
    with torch.no_grad():
        return agent.actor.deterministic(x) if isinstance(agent, sac.SACAgent) else agent.actor(x)


def _extended(name: str, anchor: float):
    agent = AGENTS[name](12, PAPER.dim, 0.8, agents.get(name).config({**FAST, "anchor": anchor}), 0)
    fill_buffer(agent, PAPER.dim)
    for _ in range(20):
        agent.update(agent.buffer.sample(16))
    agent.extend(PAPER.f, PAPER.ext)
    return agent


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_the_anchor_is_the_extended_policy_and_anchored_updates_stay_closer_to_it(name):
    x = random_inputs(PAPER.dim)[0].float()
    # SAC's entropy term pulls its mean without the |Q| scale the penalty has, so at DDPG's and
    # TD3's weight (10) its anchored actor still moved 55 % as much as the free one.
    anchored, free = _extended(name, 100.0 if name == "sac" else 10.0), _extended(name, 0.0)
    assert free.anchor.policy is None
    torch.testing.assert_close(anchored.anchor.action(x), _action(anchored, x), rtol=0, atol=0)
    batches = [anchored.buffer.sample(64) for _ in range(30)]
    moved = {}
    for label, agent in (("anchored", anchored), ("free", free)):
        before = _action(agent, x).clone()
        for b in batches:
            agent.update(b)
        moved[label] = float((_action(agent, x) - before).pow(2).mean())
    assert 0 < moved["anchored"] < 0.5 * moved["free"], moved


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_a_checkpoint_carries_the_anchor(name):
    x = random_inputs(PAPER.dim)[0].float()
    agent = _extended(name, 1.0)
    for _ in range(10):
        agent.update(agent.buffer.sample(16))
    fresh = AGENTS[name](12, 6, 0.8, agent.cfg, 1)
    fresh.load_state_dict(copy.deepcopy(agent.state_dict()))
    np.testing.assert_array_equal(fresh.anchor.action(x).numpy(), agent.anchor.action(x).numpy())
    assert not torch.equal(agent.anchor.action(x), _action(agent, x)), "the actor moved, the anchor did not"


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_a_negative_anchor_is_a_config_error_naming_it(name):
    with pytest.raises(ConfigError, match=rf"{name}\.anchor"):
        agents.get(name).config({"anchor": -1.0})
