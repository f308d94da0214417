"""TD3 (Fujimoto et al. 2018, "Addressing Function Approximation Error in Actor-Critic
Methods") and PEAD extension of every part of it.

One file, cleanrl style (``td3_continuous_action.py``): hyperparameters as a dataclass, an agent
with ``explore`` / ``update`` / ``extend``, and ``ALGO``, its entry in ``pead.agents.ALGOS``. The
loop is the off-policy one every such learner shares (``pead.learn.offpolicy``). TD3 is DDPG
with three changes: twin critics and a clipped double-Q target, target policy smoothing, and
delayed actor and target updates."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch

from pead.agents.nets import Actor, Critic, actor_backward
from pead.agents.registry import off_policy
from pead.errors import ConfigError
from pead.learn import extend as pead_extend
from pead.learn import offpolicy
from pead.learn.buffers import Batch, ReplayBuffer
from pead.learn.noise import EXTEND_MODES, Correlated
from pead.learn.settings import RunSeeds, run_seeds
from pead.learn.twinq import TwinQ

__all__ = ["ALGO", "TD3Agent", "TD3Config", "train"]


@dataclass
class TD3Config:
    """TD3 hyperparameters: the published ones (the authors' code, as cleanrl's
    ``td3_continuous_action.py`` sets them), scaled to this task's ~48-step episodes where noted."""

    actor_lr: float = 3e-4
    """Actor learning rate (the authors' code and cleanrl 3e-4; the paper 1e-3)."""
    critic_lr: float = 3e-4
    """Learning rate of the twin critics (one Adam over both; cleanrl 3e-4)."""
    tau: float = 0.005
    """Soft target update rate (paper 0.005)."""
    gamma: float = 0.99
    """Discount (paper 0.99)."""
    batch_size: int = 256
    """Minibatch size (the authors' code and cleanrl 256; the paper 100)."""
    buffer_size: int = 100_000
    """Replay capacity in transitions. The papers' 1e6 exceeds any run here: 100k already holds
    every transition of a 300-episode run (~14,400) and allocates 13 MB, not 130."""
    hidden: int = 256
    """Width of both hidden layers of actor and critics (the authors' code and cleanrl 256; the
    paper 400 and 300)."""
    exploration_noise: float = 0.1
    """σ of the Gaussian exploration noise, as a fraction of the action bound (paper 0.1)."""
    noise_rho: float = 0.0
    """Step-to-step correlation of the exploration noise, in [0, 1): 0 is white (the paper's);
    see ``pead.agents.ddpg.DDPGConfig.noise_rho`` (``pead.learn.noise``; beyond the paper)."""
    policy_noise: float = 0.2
    """σ of the target policy smoothing noise, as a fraction of the action bound (paper 0.2)."""
    noise_clip: float = 0.5
    """The smoothing noise is clipped to ± this fraction of the action bound (paper 0.5)."""
    policy_delay: int = 2
    """Actor and target networks are updated every this many critic updates (paper 2)."""
    learning_starts_episode: int = 10
    """Updates start after this many episodes: ~480 transitions. cleanrl waits 25,000 steps,
    which is ~520 of these ~48-step episodes, more than the paper's 300-episode budget; 10
    episodes fill ~2 minibatches, as SB3's shorter warm-ups do."""
    actor_hold_episodes: int = 0
    """After a PEAD extension, episodes in which only the critics learn and the actor keeps its
    extended (exact) policy (``pead.agents.ddpg.DDPGConfig.actor_hold_episodes``)."""
    anchor: float = 0.0
    """After a PEAD extension, the weight of a trust region that holds the actor near the
    extended policy (``pead.learn.extend.Anchor``; 0: off)."""
    anchor_space: str = "all"
    """Which directions the anchor holds: "all", or "outside", only those the old space cannot
    express (``pead.learn.extend.outside_projection``), where the critic has seen nothing but
    exploration noise (beyond the paper)."""
    extend_noise: str = "split"
    """The exploration noise after a PEAD extension: "split", "keep" or "inside"
    (``pead.agents.ddpg.DDPGConfig.extend_noise``)."""
    invert_gradients: bool = False
    """A linear actor head with inverted action gradients instead of the tanh head
    (``pead.agents.ddpg.DDPGConfig.invert_gradients``; beyond the paper)."""
    invert_box: float = 1.0
    """The box the inverted gradients push within, × the bound (``pead.agents.ddpg.DDPGConfig.invert_box``)."""
    random_warmup: bool = True
    """Until updates start, act uniformly at random in ±bound (as the paper and cleanrl do);
    False explores with the untrained actor plus noise instead."""

    def __post_init__(self) -> None:
        if not 0 <= self.noise_rho < 1:
            raise ConfigError(f"invalid config: td3.noise_rho = {self.noise_rho} (must be in [0, 1))")
        if self.anchor < 0:
            raise ConfigError(f"invalid config: td3.anchor = {self.anchor} (must be at least 0)")
        if self.invert_box < 1:
            raise ConfigError(f"invalid config: td3.invert_box = {self.invert_box} (must be at least 1)")
        if self.anchor_space not in pead_extend.ANCHOR_SPACES:
            raise ConfigError(f"invalid config: td3.anchor_space = {self.anchor_space!r} (use all or outside)")
        if self.extend_noise not in EXTEND_MODES:
            raise ConfigError(f"invalid config: td3.extend_noise = {self.extend_noise!r} (use split, keep or inside)")


class TD3Agent:
    """Actor, twin critics, their targets, optimizers, replay buffer and the two noises."""

    def __init__(self, obs_dim: int, act_dim: int, bound: float, cfg: TD3Config, seed: int | RunSeeds = 0,
                 device: str = "cpu") -> None:
        # The run's streams (an int seed is expanded the same way): networks, noise, replay.
        seeds = seed if isinstance(seed, RunSeeds) else run_seeds(seed)
        torch.manual_seed(seeds.torch)
        self.cfg, self.bound, self.device = cfg, bound, device
        self.actor = Actor(obs_dim, act_dim, bound, cfg.hidden, "linear" if cfg.invert_gradients else "tanh").to(device)
        self.critics = TwinQ(lambda: Critic(obs_dim, act_dim, cfg.hidden).to(device), cfg.critic_lr)
        self.actor_target = copy.deepcopy(self.actor)
        self.buffer = ReplayBuffer(cfg.buffer_size, obs_dim, act_dim, seeds.replay)
        # Per action dimension, so that PEAD can map them (``extend``); in action units.
        self.explore_std = np.full(act_dim, cfg.exploration_noise * bound)
        self.smooth_std = np.full(act_dim, cfg.policy_noise * bound)
        self.smooth_clip = np.full(act_dim, cfg.noise_clip * bound)
        self.rng = seeds.noise
        self.noise = Correlated(cfg.noise_rho, self.rng, cfg.extend_noise)
        self.updates = 0  # critic updates so far: the actor's delay counts them
        self.anchor = pead_extend.Anchor(cfg.anchor, space=cfg.anchor_space)
        self._make_optimizers()

    def _make_optimizers(self) -> None:
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=self.cfg.actor_lr, fused=True)

    @property
    def act_dim(self) -> int:
        """Current action dimension (changes at extension)."""
        return self.actor.out.out_features

    @torch.no_grad()
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Actions for a batch of observations, with Gaussian exploration noise when exploring."""
        x = torch.as_tensor(obs, dtype=self.actor.out.weight.dtype, device=self.device)
        a = self.actor(x).cpu().numpy()
        if explore:
            a = a + self.noise.draw(0.0, self.explore_std, a.shape)
        return np.clip(a, -self.bound, self.bound).astype(np.float32)

    def explore(self, obs: np.ndarray, warmup: bool) -> np.ndarray:
        """The training loop's action: uniform in ±bound during the warm-up (``random_warmup``),
        then the actor plus noise."""
        if warmup and self.cfg.random_warmup:
            return self.rng.uniform(-self.bound, self.bound, (len(obs), self.act_dim)).astype(np.float32)
        return self.act(obs)

    def rng_streams(self) -> dict[str, np.random.Generator]:
        """The exploration stream (the smoothing noise draws from torch's generator)."""
        return {"noise": self.rng}

    def probes(self) -> offpolicy.Probes:
        """Twin-critic minimum, pre-tanh head and actor, for the learning diagnostics."""
        return offpolicy.Probes(self.critics.min, self.actor.pre_squash, self.actor, self.actor.out.weight.dtype)

    def update(self, batch: Batch, train_actor: bool = True) -> dict[str, torch.Tensor]:
        """One step of both critics towards the clipped double-Q target of the smoothed target
        action; every ``policy_delay``-th call also an actor step (unless ``train_actor`` is off) and
        the soft target updates."""
        dtype = self.actor.out.weight.dtype
        t = lambda x: torch.as_tensor(x, dtype=dtype, device=self.device)  # noqa: E731
        obs, act, rew, nxt, done = map(t, batch)
        with torch.no_grad():
            clip = t(self.smooth_clip)
            eps = torch.max(torch.min(torch.randn_like(act) * t(self.smooth_std), clip), -clip)
            nxt_act = (self.actor_target(nxt) + eps).clamp(-self.bound, self.bound)
            target = rew + self.cfg.gamma * (1.0 - done) * self.critics.target_min(nxt, nxt_act)
        out = self.critics.step(obs, act, target)
        self.updates += 1
        if self.updates % self.cfg.policy_delay == 0:
            if train_actor:
                def loss_at(a: torch.Tensor) -> torch.Tensor:
                    q = self.critics.qf1(obs, a)
                    return -q.mean() + self.anchor.penalty(obs, a, q)

                self.actor_opt.zero_grad()
                out["losses/actor_loss"] = actor_backward(loss_at, self.actor(obs), self.bound,
                                                              self.cfg.invert_gradients, box=self.cfg.invert_box)
                self.actor_opt.step()
            with torch.no_grad():
                torch._foreach_lerp_(list(self.actor_target.parameters()), list(self.actor.parameters()), self.cfg.tau)
            self.critics.soft_update(self.cfg.tau)
        return out

    def state_dict(self) -> dict:
        """Networks, targets, optimizers, noises and the update count (see ``pead.learn.checkpoint``)."""
        return {"act_dim": self.act_dim, "updates": self.updates,
                **{name: getattr(self, name).state_dict()
                   for name in ("actor", "actor_target", "critics", "actor_opt")},
                **self.noise.state_dict(), **self.anchor.state_dict(),
                **{name: torch.as_tensor(getattr(self, name)) for name in ("explore_std", "smooth_std", "smooth_clip")}}

    def load_state_dict(self, state: dict) -> None:
        """Restores ``state_dict()`` into an agent of the same action dimension."""
        for name in ("actor", "actor_target", "critics", "actor_opt"):
            getattr(self, name).load_state_dict(state[name])
        for name in ("explore_std", "smooth_std", "smooth_clip"):
            setattr(self, name, state[name].numpy())
        self.updates = int(state["updates"])
        self.noise.load_state_dict(state)
        self.anchor.load_state_dict(state, self.actor)

    def extend(self, f: np.ndarray, ext: np.ndarray) -> None:
        """PEAD: online and target actor (output rows, eq. 18), both critics and both critic
        targets (action-input columns, eq. 19), the replay buffer's actions, and the exploration
        and smoothing noises (each full dimension's σ and clip as ``extend_gaussian_noise``
        maps a σ: copied into the slots for the paper's F). Adam is rebuilt (as DDPG's)."""
        for actor in (self.actor, self.actor_target):
            pead_extend.extend_actor(actor, ext)
        self.critics.extend(f)
        self.buffer.map_actions(ext)
        zero = np.zeros(len(self.explore_std))
        for name in ("explore_std", "smooth_std", "smooth_clip"):
            setattr(self, name, pead_extend.extend_gaussian_noise(zero, getattr(self, name), ext)[1])
        self.noise.extend(ext)
        self.anchor.reset(self.actor, ext)
        self._make_optimizers()


ALGO = off_policy("td3", TD3Config, TD3Agent, "TD3")
#: ``ALGO.train``: trains TD3 through a run's stages (``pead.learn.offpolicy.train``).
train = ALGO.train
