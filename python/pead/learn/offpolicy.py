"""The training loop of the off-policy learners (DDPG, TD3, SAC): act, step, store, log each
episode, extend when the stage plan says so, update once per stored transition, checkpoint.

The algorithms differ only in their agent (``OffPolicyAgent``): its networks, its exploring
action, its update and its PEAD extension. The loop owns what they share and must agree on:
NEXT_STEP autoreset (the reset step is not a transition), done = termination only (a
truncation is bootstrapped), the stage plan, progress rows with the learning diagnostics
(``pead.learn.diagnostics``, read through the agent's ``Probes``), and checkpoints that resume
bit-identically after a kill."""

from __future__ import annotations

import time
from typing import Any, Callable, NamedTuple, Protocol

import numpy as np
import torch

from pead.learn import run as training
from pead.learn.buffers import Batch, ReplayBuffer
from pead.learn.diagnostics import EpisodeTrace
from pead.learn.settings import RunSeeds, TrainConfig


class Probes(NamedTuple):
    """The networks the diagnostics read (``EpisodeTrace.summary``)."""

    q: Callable[[torch.Tensor, torch.Tensor], torch.Tensor]
    """(obs, action) → the critic estimate compared with the return-to-go."""
    pre_squash: Callable[[torch.Tensor], torch.Tensor]
    """obs → the actor head's output before tanh (saturation)."""
    policy: Callable[[torch.Tensor], torch.Tensor]
    """obs → the deterministic action (the critic's action gradient is taken there)."""
    dtype: torch.dtype
    """The networks' dtype."""


class OffPolicyAgent(Protocol):
    """What the loop asks of an agent."""

    buffer: ReplayBuffer

    @property
    def act_dim(self) -> int:
        """Current action dimension (changes at extension)."""
        ...

    def explore(self, obs: np.ndarray, warmup: bool) -> np.ndarray:
        """The actions to take while training (``warmup``: updates have not started yet)."""
        ...

    def update(self, batch: Batch, train_actor: bool) -> dict[str, Any]:
        """One gradient step on a minibatch (the critics only, without ``train_actor``); returns
        TensorBoard scalars (``losses/…``)."""
        ...

    def extend(self, f: np.ndarray, ext: np.ndarray) -> None:
        """PEAD's extension of every part of the agent, the replay buffer included."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Networks, optimizers and counters as tensors and plain values (not the buffer)."""
        ...

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores ``state_dict()`` into an agent of the same action dimension."""
        ...

    def rng_streams(self) -> dict[str, np.random.Generator]:
        """The numpy generators the agent draws from, by checkpoint name (torch's is saved anyway)."""
        ...

    def probes(self) -> Probes:
        """The current networks, for the diagnostics."""
        ...


class OffPolicyConfig(Protocol):
    """The hyperparameters the loop reads."""

    learning_starts_episode: int
    batch_size: int
    gamma: float
    actor_hold_episodes: int


#: (action dim, action bound, the run's seeds, torch device) → a fresh agent.
AgentFactory = Callable[[int, float, RunSeeds, str], OffPolicyAgent]


def train(tc: TrainConfig, algo: str, cfg: OffPolicyConfig, resume: bool, make_agent: AgentFactory,
          title: str) -> list[dict[str, Any]]:
    """Trains ``make_agent``'s agent through ``tc``'s stages; returns the per-episode rows (also
    progress.csv). With ``resume`` it continues the run in ``tc.out`` from its last checkpoint,
    bit-identically. ``title`` names the algorithm on the reward plot."""
    plan, rule, device, run, env, seeds = training.open_run(tc, algo, cfg, resume)
    st = run.state
    k = int(st["stage"]) if st else 0
    bound = float(env.config.compliance.action_ub)
    agent = make_agent(plan.mapping(k).dim, bound, seeds, device)
    trace = EpisodeTrace(tc.num_envs, cfg.gamma)
    if st:
        trace.load_state_dict(st["diag"])
        agent.load_state_dict(st["agent"])
        agent.buffer.load_state_dict(st["buffer"])
        for name, g in agent.rng_streams().items():
            training.set_rng_state(g, st["rng"][name])
        obs, ep_ret, opt_time, ext_time, stage_start = training.restore_loop(st, env)
    else:
        obs = env.reset(seed=seeds.envs)[0]
        ep_ret, opt_time, ext_time, stage_start = np.zeros(tc.num_envs), 0.0, 0.0, 0

    def snapshot() -> dict[str, Any]:
        rngs = {name: training.rng_state(g) for name, g in agent.rng_streams().items()}
        return {"algo": algo, "stage": k, "stage_start": stage_start, "extension": torch.from_numpy(plan.extension(k)),
                "agent": agent.state_dict(), "buffer": agent.buffer.state_dict(),
                "rng": {**rngs, "torch": torch.get_rng_state()},
                "obs": torch.from_numpy(obs), "ep_ret": torch.from_numpy(ep_ret), "env": env.snapshot(),
                "opt_time_s": opt_time, "extension_time_s": ext_time, "diag": trace.state_dict()}

    def diagnose() -> None:
        p = agent.probes()
        # After an extension: the critic's pull outside what the previous stage could express.
        f_prev = plan.step_mapping(k - 1)[0] if k > 0 else None
        values = trace.summary(p.q, p.pre_squash, p.policy, f_prev, p.dtype)
        run.losses({f"diag/{key}": v for key, v in values.items()})

    while run.episodes < tc.episodes:
        a = agent.explore(obs, warmup=run.episodes < cfg.learning_starts_episode)
        nxt, rew, term, trunc, info = env.step(a)
        live = ~info["autoreset"]  # NEXT_STEP: the reset step is not a transition
        run.steps += int(live.sum())
        agent.buffer.add(obs[live], a[live], rew[live], nxt[live], term[live].astype(np.float32))
        ep_ret[live] += rew[live]
        trace.add(live, obs, a, rew)
        # Envs that end together may overshoot the budget: log exactly tc.episodes.
        for i in np.flatnonzero(live & (term | trunc))[:max(0, tc.episodes - run.episodes)]:
            trace.end(i)
            if trace.due():
                diagnose()
            run.episode(ep_ret[i], info, i, action_dim=agent.act_dim, opt_time_s=opt_time, extension_time_s=ext_time,
                        **trace.row())
            ep_ret[i] = 0.0
            if plan.due(k, run.rows, stage_start, rule):
                k, dt = training.extend_stage(plan, k, agent, env, trace)
                stage_start, ext_time = run.episodes, ext_time + dt
        if run.episodes >= cfg.learning_starts_episode and agent.buffer.size >= cfg.batch_size:
            tu = time.perf_counter()
            train_actor = k == 0 or run.episodes - stage_start >= cfg.actor_hold_episodes
            for _ in range(int(live.sum())):
                run.losses(agent.update(agent.buffer.sample(cfg.batch_size), train_actor))
            opt_time += time.perf_counter() - tu
        obs = nxt
        if run.checkpoint_due():
            run.checkpoint(snapshot())
    run.checkpoint(snapshot(), complete=True)
    return training.finish_run(run, env, plan, tc, title)
