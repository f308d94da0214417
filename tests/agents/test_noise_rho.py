"""``noise_rho``: the deterministic actors (DDPG, TD3) can explore with noise correlated in
time (``pead.learn.noise``). What it pins per agent: the noise state is in the checkpoint, so
a restored agent explores exactly as the original; it is extended with the agent; a ρ outside
[0, 1) is a ConfigError naming the key."""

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
def test_a_restored_agent_explores_exactly_as_the_original(name):
    obs = random_inputs(PAPER.dim, n=4)[0].float().numpy()
    agent = AGENTS[name](12, PAPER.dim, 0.8, agents.get(name).config({**FAST, "noise_rho": 0.9}), 0)
    for _ in range(5):
        agent.act(obs)
    agent.extend(PAPER.f, PAPER.ext)
    assert agent.noise.state.shape == (4, 6)
    agent.act(obs)
    fresh = AGENTS[name](12, 6, 0.8, agent.cfg, 1)
    fresh.load_state_dict(copy.deepcopy(agent.state_dict()))
    fresh.rng.bit_generator.state = agent.rng.bit_generator.state  # the loop restores it with the checkpoint
    for _ in range(3):
        np.testing.assert_array_equal(fresh.act(obs), agent.act(obs))


@pytest.mark.parametrize("name", sorted(AGENTS))
@pytest.mark.parametrize("rho", [-0.1, 1.0])
def test_a_noise_rho_outside_zero_to_one_is_a_config_error_naming_it(name, rho):
    with pytest.raises(ConfigError, match=rf"{name}\.noise_rho"):
        agents.get(name).config({"noise_rho": rho})
