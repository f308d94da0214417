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

    def state_dict(self) -> dict:
        """Networks, targets, optimizers and noise as tensors (see ``pead.checkpoint``)."""
        return {
            "act_dim": self.act_dim,
            "actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(), "critic_target": self.critic_target.state_dict(),
            "actor_opt": self.actor_opt.state_dict(), "critic_opt": self.critic_opt.state_dict(),
            "noise_mean": torch.as_tensor(self.noise_mean), "noise_std": torch.as_tensor(self.noise_std),
        }

    def load_state_dict(self, state: dict, f: np.ndarray | None = None, ext: np.ndarray | None = None) -> None:
        """Restores ``state_dict()``; a 6-D state into a 3-D agent extends it first (needs F)."""
        if state["act_dim"] != self.act_dim:
            if f is None or ext is None:
                raise ValueError("checkpoint action dim differs: pass the mapping F to extend first")
            self.extend(f, ext)
        for name in ("actor", "critic", "actor_target", "critic_target", "actor_opt", "critic_opt"):
            getattr(self, name).load_state_dict(state[name])
        self.noise_mean, self.noise_std = state["noise_mean"].numpy(), state["noise_std"].numpy()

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


#: Fixed observation scale so the 32-unit networks see O(1) inputs: pose mm, z over the 30 mm
#: travel, rotations over 10 mrad, forces over 10 N, moments over 1 N·m.
OBS_SCALE = np.array([1, 1, 30, 0.01, 0.01, 0.01, 10, 10, 10, 1, 1, 1], np.float32)


@dataclass
class TrainConfig:
    """One DDPG training run."""

    mode: str = "pead"
    """"6d", "3d" (the paper's reduced space, eq. 16) or "pead" (3-D, then extended to 6-D)."""
    extend_at: int = 150
    """PEAD: episode after which the networks are extended (paper: 150 for DDPG)."""
    episodes: int = 300
    """Episodes to train."""
    num_envs: int = 4
    """Parallel environments (stepped together in Rust)."""
    threads: int = 2
    """Rust worker threads."""
    seed: int = 0
    """Seed of torch, numpy and the environments."""
    preset: str = "paper"
    """Task preset: "paper" or "hard"."""
    out: str = "runs/ddpg"
    """Run directory: progress.csv, reward.png, config.json."""
    device: str = "cpu"
    """torch device: "cpu", "cuda" or "auto"."""


def train(tc: TrainConfig, cfg: DDPGConfig | None = None) -> list[dict]:
    """Trains DDPG in ``tc.mode``; returns the per-episode rows also written to progress.csv."""
    import json
    import time
    from dataclasses import asdict
    from pathlib import Path

    from pead import _native
    from pead.envs import AssemblyVecEnv
    from pead.logging_utils import ProgressLog, plot_rewards

    if tc.mode not in ("6d", "3d", "pead"):
        raise ValueError(f"mode must be 6d, 3d or pead, got {tc.mode!r}")
    cfg = cfg or DDPGConfig()
    device = ("cuda" if torch.cuda.is_available() else "cpu") if tc.device == "auto" else tc.device
    out = Path(tc.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps({"train": asdict(tc), "ddpg": asdict(cfg)}, indent=2))
    f, ext = _native.paper_action_mapping()
    env = AssemblyVecEnv(num_envs=tc.num_envs, preset=tc.preset, threads=tc.threads)
    bound = float(env.config.compliance.action_ub)
    agent = DDPGAgent(12, 6 if tc.mode == "6d" else 3, bound, cfg, tc.seed, device=device)
    log = ProgressLog(out)
    obs, _ = env.reset(seed=tc.seed)
    obs = obs / OBS_SCALE
    n = tc.num_envs
    ep_ret = np.zeros(n)
    finished = 0
    opt_time = ext_time = 0.0
    t0 = time.perf_counter()
    while finished < tc.episodes:
        a = agent.act(obs)
        a_full = a if agent.act_dim == 6 else a @ ext
        nxt, rew, term, trunc, info = env.step(a_full.astype(np.float32))
        nxt = nxt / OBS_SCALE
        live = ~info["autoreset"]  # NEXT_STEP: the reset step is not a transition
        agent.buffer.add(obs[live], a[live], rew[live], nxt[live], term[live].astype(np.float32))
        ep_ret[live] += rew[live]
        for i in np.flatnonzero(live & (term | trunc)):
            finished += 1
            log.episode(finished, ep_ret[i], info, i, action_dim=agent.act_dim, wall_time_s=time.perf_counter() - t0,
                        opt_time_s=opt_time, extension_time_s=ext_time)
            ep_ret[i] = 0.0
            if tc.mode == "pead" and finished == tc.extend_at and agent.act_dim == 3:
                te = time.perf_counter()
                agent.extend(f, ext)
                ext_time += time.perf_counter() - te
        if finished >= cfg.learning_starts_episode and agent.buffer.size >= cfg.batch_size:
            tu = time.perf_counter()
            for _ in range(int(live.sum())):
                agent.update(agent.buffer.sample(cfg.batch_size))
            opt_time += time.perf_counter() - tu
        obs = nxt
    env.close()
    log.close()
    from pead.checkpoint import save_checkpoint

    save_checkpoint(out / "checkpoint.pt", {"agent": agent.state_dict(), "episodes": finished})
    plot_rewards(log.rows, out / "reward.png", f"DDPG {tc.mode} ({tc.preset}, seed {tc.seed})",
                 tc.extend_at if tc.mode == "pead" else None)
    return log.rows
