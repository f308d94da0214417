"""``actor_hold_episodes``: after a PEAD extension the off-policy learners can train their critics
alone for a while. What it pins: a held update moves the critics and never the actor, an unheld
one moves both, and a run holds its actor through the episodes after the extension."""

import numpy as np
import pytest
import torch

from pead import agents
from pead.agents import ddpg, sac, td3
from pead.learn.settings import TrainConfig
from pead.study.evaluation import load_policy

from offpolicy_cases import FAST, fill_buffer

AGENTS = {"ddpg": ddpg.DDPGAgent, "td3": td3.TD3Agent, "sac": sac.SACAgent}


def _flat(net: torch.nn.Module) -> torch.Tensor:
    return torch.cat([p.detach().flatten().clone() for p in net.parameters()])


@pytest.mark.parametrize("name", sorted(AGENTS))
@pytest.mark.slow
def test_a_held_update_moves_the_critic_and_not_the_actor(name):
    cfg = agents.get(name).config({**FAST, **({"policy_delay": 1} if name == "td3" else {})})
    agent = AGENTS[name](12, 6, 0.8, cfg, 0)
    fill_buffer(agent, 6)
    critic = agent.critic if name == "ddpg" else agent.critics.qf1
    actor0, critic0 = _flat(agent.actor), _flat(critic)
    agent.update(agent.buffer.sample(16), False)
    actor1, critic1 = _flat(agent.actor), _flat(critic)
    assert torch.equal(actor0, actor1) and not torch.equal(critic0, critic1)
    agent.update(agent.buffer.sample(16), True)
    assert not torch.equal(actor1, _flat(agent.actor))


@pytest.mark.slow
def test_a_run_holds_its_actor_after_the_extension_and_not_before_or_beyond(tmp_path):
    # Extended after episode 2 with a 3-episode hold, the actor trains again from episode 5: a
    # run stopped at episode 3 and one stopped at 4 end with the same actor; without the hold,
    # or past it, the actor has moved.
    algo = agents.get("ddpg")
    probe = np.random.default_rng(1).normal(size=(16, 12)).astype(np.float32)

    def final_policy(name: str, episodes: int, hold: int) -> np.ndarray:
        tc = TrainConfig(mode="pead", episodes=episodes, extend_at="2", num_envs=1, threads=1, seed=0,
                         out=str(tmp_path / name))
        algo.train(tc, algo.config({**FAST, "actor_hold_episodes": hold}), False)
        return load_policy(tmp_path / name)(probe)

    held3, held4 = final_policy("held3", 3, 3), final_policy("held4", 4, 3)
    np.testing.assert_array_equal(held3, held4)
    assert not np.array_equal(held4, final_policy("free4", 4, 0))
    assert not np.array_equal(held4, final_policy("past", 7, 3))
