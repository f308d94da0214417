"""DDPG's two other forms of the PEAD extension (beyond the paper). ``critic_inputs = "split"``:
the critic reads the old coordinates a·F through its old columns and the part outside the old
space through new ones (``pead.learn.extend.SplitActionInput``). ``actor_head = "residual"``:
the old head is kept and a new one outside the old space is added (``ResidualHead``). What it
pins for each: the function is eq. 19's (eq. 18's) exactly, for every input and across a 1-D →
3-D → 6-D chain; a checkpoint loads into an agent built at the full dimension (as a resumed run
builds it) and learns on bit for bit; a bad value, or one that cannot combine with carried
Adam, is a ConfigError."""

import copy

import numpy as np
import pytest
import torch

from pead import agents
from pead.agents import ddpg
from pead.errors import ConfigError
from pead.learn.extend import ResidualHead, SplitActionInput

from offpolicy_cases import CHAINS, FAST, OBS, Chain, fill_buffer, perturb, random_inputs


def _agent(dim: int, **over) -> ddpg.DDPGAgent:
    cfg = {**FAST, "critic_inputs": "split", "actor_head": "residual", "invert_gradients": True, **over}
    agent = ddpg.DDPGAgent(OBS, dim, 0.8, agents.get("ddpg").config(cfg), 0)
    return agent


@pytest.mark.parametrize("chain", sorted(CHAINS))
def test_a_split_critic_is_eq_19s_function_for_every_full_action(chain):
    c = Chain(CHAINS[chain])
    agent = _agent(c.dim)
    agent.critic.double(), agent.critic_target.double()
    perturb(agent.critic, agent.critic_target)
    s, _, a6 = random_inputs(c.dim)
    old = copy.deepcopy(agent.critic)
    # Each step's reduced action is the full one mapped down through the chain so far.
    for f, ext in c.steps:
        agent.extend(f, ext)
    assert isinstance(agent.critic.act_in, SplitActionInput)
    with torch.no_grad():
        np.testing.assert_allclose(agent.critic(s, a6).numpy(), old(s, a6 @ torch.as_tensor(c.f)).numpy(),
                                   rtol=0, atol=1e-9)


def test_a_split_critic_keeps_the_old_columns_and_starts_the_outside_ones_at_zero():
    c = Chain(CHAINS["paper"])
    agent = _agent(c.dim)
    w = agent.critic.act_in.weight.detach().clone()
    agent.extend(*c.steps[0])
    lin = agent.critic.act_in.lin.weight.detach()
    torch.testing.assert_close(lin[:, :3], w)
    assert lin.shape == (w.shape[0], 3 + 6) and not lin[:, 3:].any()


def test_a_saved_split_critic_and_residual_head_load_into_a_full_agent_and_learn_on_bit_for_bit():
    c = Chain(CHAINS["paper"])
    agent = _agent(c.dim)
    agent.extend(*c.steps[0])
    fill_buffer(agent, 6)
    batch = agent.buffer.sample(16)
    agent.update(batch)
    fresh = _agent(6)
    fresh.load_state_dict(copy.deepcopy(agent.state_dict()))
    s, _, a6 = random_inputs(3, n=8)
    for a in (agent, fresh):
        a.update(batch)
    with torch.no_grad():
        torch.testing.assert_close(fresh.critic(s.float(), a6.float()), agent.critic(s.float(), a6.float()),
                                   rtol=0, atol=0)
        torch.testing.assert_close(fresh.actor(s.float()), agent.actor(s.float()), rtol=0, atol=0)


@pytest.mark.parametrize("chain", sorted(CHAINS))
def test_a_residual_head_is_eq_18s_policy_for_every_state(chain):
    c = Chain(CHAINS[chain])
    agent = _agent(c.dim)
    agent.actor.double()
    perturb(agent.actor)
    s, _, _ = random_inputs(c.dim)
    old = copy.deepcopy(agent.actor)
    for f, ext in c.steps:
        agent.extend(f, ext)
    assert isinstance(agent.actor.out, ResidualHead) and agent.act_dim == 6
    with torch.no_grad():
        np.testing.assert_allclose(agent.actor(s).numpy(), (old(s) @ torch.as_tensor(c.ext)).numpy(),
                                   rtol=0, atol=1e-12)


def test_a_residual_heads_new_part_moves_only_outside_the_old_space():
    c = Chain(CHAINS["paper"])
    agent = _agent(c.dim)
    agent.extend(*c.steps[0])
    with torch.no_grad():
        agent.actor.out.new.weight.normal_()
        agent.actor.out.new.bias.normal_()
        h = torch.randn(64, agent.cfg.hidden)
        moved = agent.actor.out.new(h) @ agent.actor.out.p_out
    np.testing.assert_allclose((moved @ torch.as_tensor(c.f, dtype=moved.dtype)).numpy(), 0.0, atol=1e-5)


@pytest.mark.parametrize("over, key", [({"critic_inputs": "columns"}, "ddpg.critic_inputs"),
                                       ({"critic_inputs": "split", "extend_adam": "carry"}, "ddpg.extend_adam"),
                                       ({"actor_head": "split"}, "ddpg.actor_head"),
                                       ({"actor_head": "residual", "extend_adam": "carry"}, "ddpg.extend_adam")])
def test_a_bad_extension_form_is_a_config_error_naming_it(over, key):
    with pytest.raises(ConfigError, match=key):
        agents.get("ddpg").config(over)
