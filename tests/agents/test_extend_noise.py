"""``extend_noise``: what the deterministic actors (DDPG, TD3) explore with after a PEAD
extension. "split" (the default) draws each full dimension on its own; "keep" goes on with the
reduced noise and adds noise outside the old space (``pead.learn.noise.Correlated``). What it
pins per agent: "keep" reaches the agent's noise and survives a checkpoint, so a restored agent
explores exactly as the original; any other value is a ConfigError naming the key."""

import copy

import numpy as np
import pytest

from pead import agents
from pead.agents import ddpg, td3
from pead.errors import ConfigError

from offpolicy_cases import FAST, Chain, random_inputs

PAPER = Chain("3d,6d")
AGENTS = {"ddpg": ddpg.DDPGAgent, "td3": td3.TD3Agent}


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_a_restored_agent_with_kept_noise_explores_exactly_as_the_original(name):
    obs = random_inputs(PAPER.dim, n=4)[0].float().numpy()
    cfg = agents.get(name).config({**FAST, "noise_rho": 0.9, "extend_noise": "keep"})
    agent = AGENTS[name](12, PAPER.dim, 0.8, cfg, 0)
    for _ in range(5):
        agent.act(obs)
    agent.extend(PAPER.f, PAPER.ext)
    assert [m.shape for m in agent.noise.terms] == [(3, 6), (6, 6)]
    agent.act(obs)
    fresh = AGENTS[name](12, 6, 0.8, agent.cfg, 1)  # as a resumed run builds it: at the stage's dim
    fresh.load_state_dict(copy.deepcopy(agent.state_dict()))
    fresh.rng.bit_generator.state = agent.rng.bit_generator.state  # the loop restores it with the checkpoint
    for _ in range(3):
        np.testing.assert_array_equal(fresh.act(obs), agent.act(obs))


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_an_unknown_extend_noise_is_a_config_error_naming_it(name):
    with pytest.raises(ConfigError, match=rf"{name}\.extend_noise"):
        agents.get(name).config({"extend_noise": "copy"})
