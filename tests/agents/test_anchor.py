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
from pead.learn.extend import outside_projection

from offpolicy_cases import FAST, Chain, fill_buffer, random_inputs

PAPER = Chain("3d,6d")
AGENTS = {"ddpg": ddpg.DDPGAgent, "td3": td3.TD3Agent, "sac": sac.SACAgent}


def _action(agent, x):
    """The actor's deterministic action (SAC's mean action)."""
    with torch.no_grad():
        return agent.actor.deterministic(x) if isinstance(agent, sac.SACAgent) else agent.actor(x)


def _extended(name: str, anchor: float, space: str = "all"):
    cfg = agents.get(name).config({**FAST, "anchor": anchor, "anchor_space": space})
    agent = AGENTS[name](12, PAPER.dim, 0.8, cfg, 0)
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


def test_the_outside_projection_keeps_what_the_old_space_cannot_express():
    p = outside_projection(PAPER.ext)
    np.testing.assert_allclose(p @ p, p, atol=1e-12)
    np.testing.assert_allclose(PAPER.ext @ p, 0, atol=1e-12)  # every old action projects to 0
    split = np.array([0, 0, 0, 1.0, 1.0, -2.0])  # roll and pitch up, yaw down: mean unchanged
    np.testing.assert_allclose(split @ p, split, atol=1e-12)
    assert np.linalg.matrix_rank(p) == 6 - 3


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_an_outside_anchor_holds_the_new_directions_and_frees_the_old_space(name):
    """Against the "all" anchor of the same weight on the same batches: the component of the
    move that the old space cannot express stays as small, the component along it grows."""
    x = random_inputs(PAPER.dim)[0].float()
    weight = 100.0 if name == "sac" else 10.0
    agents_ = {s: _extended(name, weight, s) for s in ("all", "outside")}
    free = _extended(name, 0.0)
    for agent in (*agents_.values(), free):
        fill_buffer(agent, 6, 200)  # 6-D data: the critics learn the new directions
    p = torch.as_tensor(outside_projection(PAPER.ext), dtype=torch.float32)
    batches = [free.buffer.sample(64) for _ in range(30)]
    moved = {}
    for label, agent in (*agents_.items(), ("free", free)):
        before = _action(agent, x).clone()
        for b in batches:
            agent.update(b)
        d = _action(agent, x) - before
        moved[label] = (float((d @ p).pow(2).mean()), float((d - d @ p).pow(2).mean()))
    assert moved["outside"][0] < 0.5 * moved["free"][0], moved
    assert moved["outside"][1] > 2 * moved["all"][1], moved


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_a_checkpoint_carries_the_outside_projection(name):
    agent = _extended(name, 1.0, "outside")
    fresh = AGENTS[name](12, 6, 0.8, agent.cfg, 1)
    fresh.load_state_dict(copy.deepcopy(agent.state_dict()))
    torch.testing.assert_close(fresh.anchor.proj, agent.anchor.proj, rtol=0, atol=0)


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_an_unknown_anchor_space_is_a_config_error_naming_it(name):
    with pytest.raises(ConfigError, match=rf"{name}\.anchor_space"):
        agents.get(name).config({"anchor_space": "inside"})
