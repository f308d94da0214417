"""DDPG (Lillicrap et al.) with the paper's settings, and PEAD extension of every part of it.

One file, cleanrl style: hyperparameters as a dataclass, an agent with ``act`` / ``update`` /
``extend``. Rollouts live in the trainer."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F_nn

from pead import extend as pead_extend
from pead.agents.nets import Actor, Critic
from pead.buffers import Batch, ReplayBuffer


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
    learning_starts_episode: int = 30
    """Updates start after this many episodes (paper: 30)."""


class DDPGAgent:
    """Actor, critic, their targets, optimizers, replay buffer and exploration noise."""

    def __init__(self, obs_dim: int, act_dim: int, bound: float, cfg: DDPGConfig, seed: int = 0,
                 squash: str = "tanh", device: str = "cpu") -> None:
        torch.manual_seed(seed)
        self.cfg, self.bound, self.device = cfg, bound, device
        self.actor = Actor(obs_dim, act_dim, bound, cfg.hidden, squash).to(device)
        self.critic = Critic(obs_dim, act_dim, cfg.hidden).to(device)
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_target = copy.deepcopy(self.critic)
        self.buffer = ReplayBuffer(cfg.buffer_size, obs_dim, act_dim, seed)
        self.noise_mean = np.full(act_dim, cfg.noise_mean)
        self.noise_std = np.full(act_dim, cfg.noise_std)
        self.rng = np.random.default_rng(seed)
        self._make_optimizers()

    def _make_optimizers(self) -> None:
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=self.cfg.actor_lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=self.cfg.critic_lr)

    @property
    def act_dim(self) -> int:
        """Current action dimension (changes at extension)."""
        return self.actor.out.out_features

    @torch.no_grad()
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Actions for a batch of observations, with Gaussian noise when exploring."""
        x = torch.as_tensor(obs, dtype=self.actor.out.weight.dtype, device=self.device)
        a = self.actor(x).cpu().numpy()
        if explore:
            a = a + self.rng.normal(self.noise_mean, self.noise_std, a.shape)
        return np.clip(a, -self.bound, self.bound).astype(np.float32)

    def update(self, batch: Batch) -> dict[str, float]:
        """One critic and one actor step, then soft target updates."""
        dtype = self.actor.out.weight.dtype
        t = lambda x: torch.as_tensor(x, dtype=dtype, device=self.device)  # noqa: E731
        obs, act, rew, nxt, done = map(t, batch)
        with torch.no_grad():
            target = rew + self.cfg.gamma * (1.0 - done) * self.critic_target(nxt, self.actor_target(nxt))
        q_loss = F_nn.mse_loss(self.critic(obs, act), target)
        self.critic_opt.zero_grad()
        q_loss.backward()
        self.critic_opt.step()
        pi_loss = -self.critic(obs, self.actor(obs)).mean()
        self.actor_opt.zero_grad()
        pi_loss.backward()
        self.actor_opt.step()
        with torch.no_grad():
            for net, tgt in ((self.actor, self.actor_target), (self.critic, self.critic_target)):
                for p, tp in zip(net.parameters(), tgt.parameters()):
                    tp.lerp_(p, self.cfg.tau)
        return {"losses/qf_loss": q_loss.item(), "losses/actor_loss": pi_loss.item()}

    def extend(self, f: np.ndarray, ext: np.ndarray) -> None:
        """PEAD: extend online and target actor/critic, the replay buffer's actions and the
        exploration noise from l to m action dimensions. Adam is rebuilt: its second moments
        are per-parameter statistics of gradients in the old coordinates and have no exact
        image under the linear map, and a fresh Adam only costs a few bias-corrected steps."""
        for actor in (self.actor, self.actor_target):
            pead_extend.extend_actor(actor, ext)
        for critic in (self.critic, self.critic_target):
            pead_extend.extend_critic(critic, f)
        self.buffer.map_actions(ext)
        self.noise_mean, self.noise_std = pead_extend.extend_gaussian_noise(self.noise_mean, self.noise_std, ext)
        self._make_optimizers()
