"""``extend_adam = "carry"``: DDPG keeps Adam's moments across a PEAD extension. What it pins:
unchanged weights keep their state, extended ones get the image of theirs under E's copy, the
policy stays exact, and the first step after the extension is smaller than a fresh Adam's
lr·sign(g) jump."""

import numpy as np
import pytest
import torch

from pead import agents
from pead.agents import ddpg
from pead.errors import ConfigError

from offpolicy_cases import FAST, Chain, fill_buffer, random_inputs

PAPER = Chain("3d,6d")


def _trained(extend_adam: str) -> ddpg.DDPGAgent:
    agent = ddpg.DDPGAgent(12, PAPER.dim, 0.8, agents.get("ddpg").config({**FAST, "extend_adam": extend_adam}), 0)
    fill_buffer(agent, PAPER.dim)
    for _ in range(20):
        agent.update(agent.buffer.sample(16))
    return agent


def _states(opt: torch.optim.Adam) -> list[dict[str, torch.Tensor]]:
    return [{k: v.clone() for k, v in opt.state[p].items()} for g in opt.param_groups for p in g["params"]]


def test_carried_adam_keeps_unchanged_weights_state_and_maps_the_extended_ones():
    agent = _trained("carry")
    actor_before, critic_before = _states(agent.actor_opt), _states(agent.critic_opt)
    agent.extend(PAPER.f, PAPER.ext)
    copies = PAPER.ext.sum(axis=1)
    src = PAPER.ext.argmax(axis=0)
    for before, opt, net, extended in ((actor_before, agent.actor_opt, agent.actor, ("out.weight", "out.bias")),
                                       (critic_before, agent.critic_opt, agent.critic, ("act_in.weight",))):
        names = [n for n, _ in net.named_parameters()]
        after = _states(opt)
        assert len(after) == len(before) == len(names)
        for name, b, a in zip(names, before, after):
            assert torch.equal(a["step"], b["step"])
            if name not in extended:
                assert all(torch.equal(a[k], b[k]) for k in b), name
            elif name.startswith("out"):  # a row copied into k slots: gradient g/k on tied data
                k = torch.as_tensor(copies[src], dtype=b["exp_avg"].dtype).reshape(-1, *[1] * (b["exp_avg"].dim() - 1))
                torch.testing.assert_close(a["exp_avg"], b["exp_avg"][src] / k, rtol=1e-6, atol=0)
                torch.testing.assert_close(a["exp_avg_sq"], b["exp_avg_sq"][src] / k**2, rtol=1e-6, atol=0)
            else:  # an action column copied: the same gradient on tied data
                assert torch.equal(a["exp_avg"], b["exp_avg"][:, src])
                assert torch.equal(a["exp_avg_sq"], b["exp_avg_sq"][:, src])


def test_carried_adam_leaves_the_extension_exact_and_its_first_step_smaller_than_a_fresh_one():
    moved = {}
    for mode in ("fresh", "carry"):
        agent = _trained(mode)
        s, a_rd, _ = random_inputs(PAPER.dim)
        with torch.no_grad():
            before = agent.actor(s.float()) @ torch.as_tensor(PAPER.ext, dtype=torch.float32)
        agent.extend(PAPER.f, PAPER.ext)
        with torch.no_grad():
            torch.testing.assert_close(agent.actor(s.float()), before, atol=1e-6, rtol=0)
        hidden = [p.detach().clone() for n, p in agent.critic.named_parameters() if not n.startswith("act_in")]
        agent.update(agent.buffer.sample(16))
        after = [p.detach() for n, p in agent.critic.named_parameters() if not n.startswith("act_in")]
        moved[mode] = float(torch.cat([(x - y).abs().flatten() for x, y in zip(after, hidden)]).mean())
    # Fresh: every weight with a gradient moves by lr exactly (bias-corrected m/√v = ±1).
    assert moved["fresh"] > 0.5 * agents.get("ddpg").config(FAST).critic_lr
    assert moved["carry"] < 0.5 * moved["fresh"], moved


def test_an_unknown_extend_adam_is_a_config_error_naming_the_field():
    with pytest.raises(ConfigError, match="ddpg.extend_adam"):
        agents.get("ddpg").config({"extend_adam": "warm"})
