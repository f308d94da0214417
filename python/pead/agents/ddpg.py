"""DDPG (Lillicrap et al.) with the paper's settings, and PEAD extension of every part of it.

One file, cleanrl style: hyperparameters as a dataclass, an agent with ``act`` / ``update`` /
``extend``, the training loop, and ``ALGO``, its entry in ``pead.agents.ALGOS``."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F_nn

from pead.agents.nets import Actor, Critic, actor_backward, small_init_
from pead.agents.registry import off_policy
from pead.errors import ConfigError
from pead.learn import extend as pead_extend
from pead.learn import offpolicy
from pead.learn.buffers import Batch, ReplayBuffer
from pead.learn.noise import EXTEND_MODES, Correlated
from pead.learn.settings import RunSeeds, run_seeds

__all__ = ["ALGO", "DDPGAgent", "DDPGConfig", "train"]


@dataclass
class DDPGConfig:
    """DDPG hyperparameters; paper values where the paper gives them (section IV-B)."""

    actor_lr: float = 1e-3
    """Actor learning rate (paper 1e-3)."""
    critic_lr: float = 1e-2
    """Critic learning rate (paper 1e-2)."""
    tau: float = 1e-3
    """Soft target update rate (paper 1e-3)."""
    gamma: float = 0.99
    """Discount (paper silent; standard)."""
    batch_size: int = 64
    """Minibatch size (paper silent)."""
    buffer_size: int = 100_000
    """Replay capacity in transitions (paper silent)."""
    hidden: int = 32
    """Width of every hidden layer (paper: 32)."""
    noise_mean: float = 0.0
    """Mean μ of the Gaussian exploration noise N(μ, σ²I)."""
    noise_std: float = 0.2
    """σ of the exploration noise, in action units (paper silent)."""
    noise_rho: float = 0.0
    """Correlation of the exploration noise from one control step to the next, in [0, 1):
    0 is white noise (as before); ρ gives sustained gain changes of ~1/(1 − ρ) steps, the
    original DDPG's Ornstein-Uhlenbeck idea (``pead.learn.noise``; beyond the paper)."""
    learning_starts_episode: int = 30
    """Updates start after this many episodes (paper: 30)."""
    actor_out_init: float = 0.0
    """If > 0, the actor's last layer starts uniform in ±this (Lillicrap et al. use 3e-3), so
    the untrained policy is a = 0, fixed K̂ itself; 0 keeps torch's default (paper silent)."""
    action_l2: float = 0.0
    """Weight of the mean squared pre-tanh output in the actor's loss: it keeps the actor off
    tanh's flat tails, where its gradient vanishes and the policy freezes bang-bang. On the
    linear head of ``invert_gradients`` it is the action itself, pulled toward a = 0 (fixed K̂)."""
    actor_hold_episodes: int = 0
    """After a PEAD extension, episodes in which only the critic learns and the actor keeps its
    extended (exact) policy. Right after an extension the critic has seen no action outside the
    old space, so its action gradient there is extrapolation (``diag/unexpressed_grad``); the
    hold lets exploration teach it the new directions before the actor follows it (0: the
    actor learns at once, as before; beyond the paper)."""
    extend_adam: str = "fresh"
    """Adam at a PEAD extension: "fresh" rebuilds it (as before), "carry" keeps its moments,
    mapped onto the extended weights (``pead.learn.extend.adam_moments``; beyond the paper)."""

    invert_gradients: bool = False
    """Hausknecht & Stone (2016)'s inverting gradients instead of the tanh head: the actor's
    output is linear and the actor loss's action gradient is scaled by the room left to the
    bound in the direction it pushes ((b − a)/2b up, (a + b)/2b down; past the bound it turns
    back). A tanh head saturates: once |pre-tanh| > 2 its gradient is 14× weaker and the policy
    freezes at a corner of the box. Here the pull toward a bound fades as it nears it while a
    pull back keeps its strength, so a policy never freezes (beyond the paper)."""
    invert_box: float = 1.0
    """With ``invert_gradients``, the box the inverted gradients push within, as a multiple of
    the env's bound (≥ 1). At 1 a push toward a bound fades to nothing at it; at 1.25 it keeps
    (1.25 − 1)/(2·1.25) = 10 % of its strength there, so a policy whose best is the edge of the
    box (the cited cell's rotation gains) can reach it, the env clipping the rest. Past the bound
    the critic is read at the bound (beyond the paper)."""

    anchor: float = 0.0
    """After a PEAD extension, the weight of a trust region that holds the actor near the
    extended policy (``pead.learn.extend.Anchor``; 0.4 is TD3+BC's α = 2.5; 0: off, as the
    paper)."""
    anchor_space: str = "all"
    """Which directions the anchor holds: "all", or "outside", only those the old space cannot
    express (``pead.learn.extend.outside_projection``), where the critic has seen nothing but
    exploration noise (beyond the paper)."""
    actor_head: str = "copy"
    """The actor's output layer after a PEAD extension: "copy" (eq. 18) copies each old row
    into its slots; "residual" keeps the old head and adds one outside the old space, zero at
    the extension (``pead.learn.extend.ResidualHead``; the same policy; beyond the paper)."""
    critic_inputs: str = "full"
    """How the critic reads the action after a PEAD extension: "full" (eq. 19) through one
    column per full dimension, each old column divided among its copies; "split" through the old
    coordinates a·F, their columns kept, plus new columns for the part outside the old space
    (``pead.learn.extend.SplitActionInput``; the same function at the extension; beyond the
    paper)."""
    extend_noise: str = "split"
    """The exploration noise after a PEAD extension: "split" (as before) draws every full
    dimension on its own, so a tied direction (α = β = γ) keeps 1/3 of the variance it was
    explored with; "keep" goes on with the reduced space's noise copied through E and adds
    noise of the same σ outside the old space; "inside" only the former, so nothing is explored
    outside the old space and the 6-D phase learns at the 3-D rate where 6-D adds nothing
    (DDPG's, TD3's and SAC's `tuned` profiles; ``pead.learn.noise.Correlated``; beyond the paper)."""

    def __post_init__(self) -> None:
        if not 0 <= self.noise_rho < 1:
            raise ConfigError(f"invalid config: ddpg.noise_rho = {self.noise_rho} (must be in [0, 1))")
        if self.anchor < 0:
            raise ConfigError(f"invalid config: ddpg.anchor = {self.anchor} (must be at least 0)")
        if self.anchor_space not in pead_extend.ANCHOR_SPACES:
            raise ConfigError(f"invalid config: ddpg.anchor_space = {self.anchor_space!r} (use all or outside)")
        if self.extend_noise not in EXTEND_MODES:
            raise ConfigError(f"invalid config: ddpg.extend_noise = {self.extend_noise!r} (use split, keep or inside)")
        if self.invert_box < 1:
            raise ConfigError(f"invalid config: ddpg.invert_box = {self.invert_box} (must be at least 1)")
        if self.extend_adam not in ("fresh", "carry"):
            raise ConfigError(f"invalid config: ddpg.extend_adam = {self.extend_adam!r} (use fresh or carry)")
        if self.actor_head not in ("copy", "residual"):
            raise ConfigError(f"invalid config: ddpg.actor_head = {self.actor_head!r} (use copy or residual)")
        if self.actor_head == "residual" and self.extend_adam == "carry":
            raise ConfigError("invalid config: ddpg.actor_head = 'residual' needs ddpg.extend_adam = 'fresh' "
                              "(carried moments are defined for eq. 18's rows)")
        if self.critic_inputs not in ("full", "split"):
            raise ConfigError(f"invalid config: ddpg.critic_inputs = {self.critic_inputs!r} (use full or split)")
        if self.critic_inputs == "split" and self.extend_adam == "carry":
            raise ConfigError("invalid config: ddpg.critic_inputs = 'split' needs ddpg.extend_adam = 'fresh' "
                              "(carried moments are defined for eq. 19's columns)")


class DDPGAgent:
    """Actor, critic, their targets, optimizers, replay buffer and exploration noise."""

    def __init__(self, obs_dim: int, act_dim: int, bound: float, cfg: DDPGConfig, seed: int | RunSeeds = 0,
                 squash: str = "tanh", device: str = "cpu") -> None:
        # The run's streams (an int seed is expanded the same way): networks, noise, replay.
        seeds = seed if isinstance(seed, RunSeeds) else run_seeds(seed)
        torch.manual_seed(seeds.torch)
        self.cfg, self.bound, self.device = cfg, bound, device
        self.actor = Actor(obs_dim, act_dim, bound, cfg.hidden, "linear" if cfg.invert_gradients else squash).to(device)
        small_init_(self.actor.out, cfg.actor_out_init)
        self.critic = Critic(obs_dim, act_dim, cfg.hidden).to(device)
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_target = copy.deepcopy(self.critic)
        self.buffer = ReplayBuffer(cfg.buffer_size, obs_dim, act_dim, seeds.replay)
        self.noise_mean = np.full(act_dim, cfg.noise_mean)
        self.noise_std = np.full(act_dim, cfg.noise_std)
        self.rng = seeds.noise
        self.noise = Correlated(cfg.noise_rho, self.rng, cfg.extend_noise)
        self.anchor = pead_extend.Anchor(cfg.anchor, space=cfg.anchor_space)
        self._make_optimizers()

    def _make_optimizers(self) -> None:
        # fused: one kernel per step instead of a loop over tensors, 25 % of a 32-unit update.
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=self.cfg.actor_lr, fused=True)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=self.cfg.critic_lr, fused=True)

    @property
    def act_dim(self) -> int:
        """Current action dimension (changes at extension)."""
        return self.actor.out.out_features

    def explore(self, obs: np.ndarray, warmup: bool = False) -> np.ndarray:
        """The training loop's action: the actor plus noise, from the first step on (DDPG has
        no random warm-up)."""
        return self.act(obs)

    def rng_streams(self) -> dict[str, np.random.Generator]:
        """The exploration-noise stream, as checkpoints name it."""
        return {"noise": self.rng}

    def probes(self) -> offpolicy.Probes:
        """Critic, pre-tanh head and actor, for the learning diagnostics."""
        return offpolicy.Probes(self.critic, self.actor.pre_squash, self.actor, self.actor.out.weight.dtype)

    @torch.no_grad()
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Actions for a batch of observations, with Gaussian noise when exploring."""
        x = torch.as_tensor(obs, dtype=self.actor.out.weight.dtype, device=self.device)
        a = self.actor(x).cpu().numpy()
        if explore:
            a = a + self.noise.draw(self.noise_mean, self.noise_std, a.shape)
        return np.clip(a, -self.bound, self.bound).astype(np.float32)

    def update(self, batch: Batch, train_actor: bool = True) -> dict[str, torch.Tensor]:
        """One critic and (unless ``train_actor`` is off) one actor step, then soft target updates."""
        dtype = self.actor.out.weight.dtype
        t = lambda x: torch.as_tensor(x, dtype=dtype, device=self.device)  # noqa: E731
        obs, act, rew, nxt, done = map(t, batch)
        with torch.no_grad():
            a_next = self.actor_target(nxt).clamp(-self.bound, self.bound)  # what the env would apply
            target = rew + self.cfg.gamma * (1.0 - done) * self.critic_target(nxt, a_next)
        q_loss = F_nn.mse_loss(self.critic(obs, act), target)
        self.critic_opt.zero_grad()
        q_loss.backward()
        self.critic_opt.step()
        out = {"losses/qf_loss": q_loss.detach()}
        if train_actor:
            out["losses/actor_loss"] = self._actor_step(obs)
        with torch.no_grad():
            for net, tgt in ((self.actor, self.actor_target), (self.critic, self.critic_target)):
                torch._foreach_lerp_(list(tgt.parameters()), list(net.parameters()), self.cfg.tau)
        # Detached tensors, not floats: .item() per update would force a device sync on the hot path.
        return out

    def _actor_step(self, obs: torch.Tensor) -> torch.Tensor:
        z = self.actor.pre_squash(obs)
        a_pi = self.bound * torch.tanh(z) if self.actor.squash == "tanh" else z

        def loss_at(a: torch.Tensor) -> torch.Tensor:
            q = self.critic(obs, a)
            return -q.mean() + self.anchor.penalty(obs, a, q)

        l2 = self.cfg.action_l2 * z.pow(2).mean() if self.cfg.action_l2 > 0 else None
        self.actor_opt.zero_grad()
        pi_loss = actor_backward(loss_at, a_pi, self.bound, self.cfg.invert_gradients, l2, self.cfg.invert_box)
        self.actor_opt.step()
        return pi_loss

    def state_dict(self) -> dict:
        """Networks, targets, optimizers and noise as tensors (see ``pead.learn.checkpoint``)."""
        return {
            "act_dim": self.act_dim,
            "actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(), "critic_target": self.critic_target.state_dict(),
            "actor_opt": self.actor_opt.state_dict(), "critic_opt": self.critic_opt.state_dict(),
            "noise_mean": torch.as_tensor(self.noise_mean), "noise_std": torch.as_tensor(self.noise_std),
            **self.noise.state_dict(), **self.anchor.state_dict(),
        }

    def load_state_dict(self, state: dict, f: np.ndarray | None = None, ext: np.ndarray | None = None) -> None:
        """Restores ``state_dict()``; a 6-D state into a 3-D agent extends it first (needs F)."""
        if state["act_dim"] != self.act_dim:
            if f is None or ext is None:
                raise ValueError("checkpoint action dim differs: pass the mapping F to extend first")
            self.extend(f, ext)
        if "out.e" in state["actor"]:  # a residual actor head, as the extension left it
            for name in ("actor", "actor_target"):
                getattr(self, name).out = pead_extend.ResidualHead.from_state(state[name], "out.", self.cfg.hidden)
            self._make_optimizers()
        if "act_in.t" in state["critic"]:  # a split critic input, as the extension left it
            for name in ("critic", "critic_target"):
                getattr(self, name).act_in = pead_extend.SplitActionInput.from_state(state[name], "act_in.")
            self._make_optimizers()
        for name in ("actor", "critic", "actor_target", "critic_target", "actor_opt", "critic_opt"):
            getattr(self, name).load_state_dict(state[name])
        self.noise_mean, self.noise_std = state["noise_mean"].numpy(), state["noise_std"].numpy()
        self.noise.load_state_dict(state)
        self.anchor.load_state_dict(state, self.actor)

    def extend(self, f: np.ndarray, ext: np.ndarray) -> None:
        """PEAD: extend online and target actor/critic, the replay buffer's actions and the
        exploration noise from l to m action dimensions. Adam is rebuilt (``extend_adam``
        "fresh"), or its moments are carried onto the extended weights ("carry")."""
        old = {name: (getattr(self, name), list(net.parameters()))
               for name, net in (("actor_opt", self.actor), ("critic_opt", self.critic))}
        for actor in (self.actor, self.actor_target):
            pead_extend.extend_actor(actor, ext, self.cfg.actor_head == "residual")
        for critic in (self.critic, self.critic_target):
            pead_extend.extend_critic(critic, f, self.cfg.critic_inputs == "split")
        self.buffer.map_actions(ext)
        self.noise_mean, self.noise_std = pead_extend.extend_gaussian_noise(self.noise_mean, self.noise_std, ext)
        self.noise.extend(ext)
        self.anchor.reset(self.actor, ext)
        self._make_optimizers()
        if self.cfg.extend_adam == "carry":
            for name, (opt, params) in old.items():
                pead_extend.adam_moments(opt, params, getattr(self, name), ext)


ALGO = off_policy("ddpg", DDPGConfig, DDPGAgent, "DDPG")
#: ``ALGO.train``: trains DDPG through a run's stages (``pead.learn.offpolicy.train``).
train = ALGO.train
