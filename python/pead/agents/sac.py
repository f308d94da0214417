"""SAC (Haarnoja et al. 2018, "Soft Actor-Critic Algorithms and Applications": twin critics,
no value network, automatic entropy tuning) and PEAD extension of every part of it.

One file, cleanrl style (``sac_continuous_action.py``): hyperparameters as a dataclass, an agent
with ``explore`` / ``update`` / ``extend``, and ``ALGO``, its entry in ``pead.agents.ALGOS``. The
loop is the off-policy one every such learner shares (``pead.learn.offpolicy``). The actor is a
tanh-squashed Gaussian whose mean and log-std come from two dense heads (``mu``, ``log_std``),
so PEAD's weight surgery maps them as it maps PPO's."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F_nn
from torch import nn

from pead.agents.nets import Critic, ObsScale, small_init_
from pead.agents.registry import off_policy
from pead.errors import ConfigError
from pead.learn import extend as pead_extend
from pead.learn import offpolicy
from pead.learn.buffers import Batch, ReplayBuffer
from pead.learn.settings import RunSeeds, run_seeds
from pead.learn.twinq import TwinQ

__all__ = ["ALGO", "SACAgent", "SACConfig", "SquashedGaussianActor", "train"]


@dataclass
class SACConfig:
    """SAC hyperparameters: the published ones (the paper's table, as SB3 and cleanrl set them),
    scaled to this task's ~48-step episodes where noted."""

    actor_lr: float = 3e-4
    """Actor learning rate (paper 3e-4)."""
    critic_lr: float = 3e-4
    """Learning rate of the twin critics (one Adam over both; paper and SB3 3e-4)."""
    alpha_lr: float = 3e-4
    """Learning rate of log α, the entropy temperature (paper and SB3 3e-4)."""
    tau: float = 0.005
    """Soft target update rate (paper 0.005)."""
    gamma: float = 0.99
    """Discount (paper 0.99)."""
    batch_size: int = 256
    """Minibatch size (paper 256)."""
    buffer_size: int = 100_000
    """Replay capacity in transitions. The paper's 1e6 exceeds any run here: 100k already holds
    every transition of a 300-episode run (~14,400) and allocates 13 MB, not 130."""
    hidden: int = 256
    """Width of both hidden layers of actor and critics (paper: 256)."""
    log_std_min: float = -5.0
    """The log-std head's output is clamped to [log_std_min, log_std_max] (cleanrl −5)."""
    log_std_max: float = 2.0
    """Upper clamp of the log-std head (paper code, SB3 and cleanrl: 2)."""
    init_alpha: float = 0.1
    """Initial temperature α. SB3 and cleanrl start at 1, scaled to MuJoCo's O(1–10) rewards
    per step; here a step earns O(0.1–0.6) (an episode ≈ 10 over ~48 steps), so α = 1 would
    weigh entropy several times above reward, and log α, which Adam moves by about ``alpha_lr``
    per update, would need ~10,000 of a 300-episode run's ~14,400 updates to fall by 20×."""
    learning_starts_episode: int = 10
    """Updates start after this many episodes: ~480 transitions (cleanrl waits 5,000 steps,
    ~100 of these episodes, a third of the paper's budget; SB3 100 steps)."""
    actor_out_init: float = 0.0
    """If > 0, the mean head ``mu`` starts uniform in ±this (DDPG's ``actor_out_init``), so the
    untrained policy's mean action is a ≈ 0, fixed K̂ itself; 0 keeps torch's default (beyond
    the paper)."""
    action_l2: float = 0.0
    """Weight of the mean squared pre-tanh mean ``mu`` in the actor's loss (DDPG's
    ``action_l2``): it pulls the mean action toward a = 0, fixed K̂, where the critic gives no
    reason to leave it (beyond the paper; on `paper-edge` it does not keep the first step's yaw
    factor in its window: docs/pead.md, "SAC on the edge plant")."""
    target_action: str = "sample"
    """What the critics' target bootstraps from at the next state: "sample", a sample of the
    policy with its entropy bonus (SAC's soft Q, the value of the sampled policy); "mean", the
    policy's mean action without the bonus (the value of the deterministic policy evaluation
    runs, as DDPG's and TD3's targets are; beyond the paper)."""
    actor_hold_episodes: int = 0
    """After a PEAD extension, episodes in which only the critics learn and the actor keeps its
    extended (exact) policy (``pead.agents.ddpg.DDPGConfig.actor_hold_episodes``)."""
    anchor: float = 0.0
    """After a PEAD extension, the weight of a trust region that holds the actor's mean action
    near the extended policy's (``pead.learn.extend.Anchor``, as TD3's; 0: off)."""
    anchor_space: str = "all"
    """Which directions the anchor holds: "all", or "outside", only those the old space cannot
    express (``pead.learn.extend.outside_projection``), where the critic has seen nothing but
    exploration noise (beyond the paper)."""
    random_warmup: bool = True
    """Until updates start, act uniformly at random in ±bound (as cleanrl and SB3 do); False
    samples the untrained policy instead."""
    extend_noise: str = "split"
    """What the policy explores with after a PEAD extension (beyond the paper; DDPG's and
    TD3's ``extend_noise``). "split": every full dimension draws its own Gaussian noise, so
    the copies of a reduced dimension move apart at once. "inside": the reduced space's draw,
    copied through E (``SquashedGaussianActor.tie``): the mean and each slot's σ are free in the
    full space, nothing is explored outside the old one, and at the extension the sampled
    action and its log-density are the reduced policy's exactly."""

    def __post_init__(self) -> None:
        if self.target_action not in ("sample", "mean"):
            raise ConfigError(f"invalid config: sac.target_action = {self.target_action!r} (use sample or mean)")
        if self.action_l2 < 0:
            raise ConfigError(f"invalid config: sac.action_l2 = {self.action_l2} (must be at least 0)")
        if self.actor_out_init < 0:
            raise ConfigError(f"invalid config: sac.actor_out_init = {self.actor_out_init} (must be at least 0)")
        if self.anchor < 0:
            raise ConfigError(f"invalid config: sac.anchor = {self.anchor} (must be at least 0)")
        if self.anchor_space not in pead_extend.ANCHOR_SPACES:
            raise ConfigError(f"invalid config: sac.anchor_space = {self.anchor_space!r} (use all or outside)")
        if self.extend_noise not in ("split", "inside"):
            raise ConfigError(f"invalid config: sac.extend_noise = {self.extend_noise!r} (use split or inside)")


class SquashedGaussianActor(nn.Module):
    """s → a = bound·tanh(u), u ~ N(mu(s), exp(log_std(s))²): two hidden layers, then the
    ``mu`` and ``log_std`` heads (the two layers whose width is the action dimension)."""

    def __init__(self, obs_dim: int, act_dim: int, bound: float, hidden: int, log_std_min: float,
                 log_std_max: float) -> None:
        super().__init__()
        self.obs_scale = ObsScale()
        self.fc1 = nn.Linear(obs_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.mu = nn.Linear(hidden, act_dim)
        self.log_std = nn.Linear(hidden, act_dim)
        self.bound, self.log_std_min, self.log_std_max = bound, log_std_min, log_std_max
        #: With ``extend_noise = "inside"`` after an extension: the column-copying E (l × dim)
        #: from the space the noise is drawn in to the actions; None draws in every dimension.
        self.tie: torch.Tensor | None = None

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, clamped log-std) of u, before the squash."""
        h = torch.relu(self.fc2(torch.relu(self.fc1(self.obs_scale(obs)))))
        return self.mu(h), self.log_std(h).clamp(self.log_std_min, self.log_std_max)

    def pre_squash(self, obs: torch.Tensor) -> torch.Tensor:
        """The mean of u (the diagnostics' saturation reads it)."""
        return self(obs)[0]

    def deterministic(self, obs: torch.Tensor) -> torch.Tensor:
        """The policy's mean action bound·tanh(mu(s)) (evaluation's policy)."""
        return self.bound * torch.tanh(self.pre_squash(obs))

    def sample(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """A reparameterised action (torch's generator) and its log-density in action space:
        log N(u) − Σ log(bound·(1 − tanh²u)), with log(1 − tanh²u) = 2(log 2 − u − softplus(−2u))
        (stable for large |u|)."""
        mu, log_std = self(obs)
        if self.tie is not None:
            return self._sample_tied(mu, log_std)
        u = mu + log_std.exp() * torch.randn_like(mu)
        log_n = -0.5 * ((u - mu) / log_std.exp()) ** 2 - log_std - 0.5 * math.log(2 * math.pi)
        log_jac = math.log(self.bound) + 2.0 * (math.log(2.0) - u - F_nn.softplus(-2.0 * u))
        return self.bound * torch.tanh(u), (log_n - log_jac).sum(-1)

    def _sample_tied(self, mu: torch.Tensor, log_std: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """u = mu + σ ⊙ (z·E), z ~ N(0, I_l): the action lies on an l-dimensional surface, so its
        log-density is taken on it. The Jacobian ∂a/∂z has orthogonal columns (each full slot
        copies one z_j), of length √Σ_{i∈c(j)} (a′_i σ_i)² over z_j's copies c(j); dividing each
        by √|c(j)| (a constant: the measure the old space carries through E) makes it the
        reduced policy's density exactly while the copies agree, so the entropy target stays −l."""
        assert self.tie is not None
        z = torch.randn(mu.shape[:-1] + (self.tie.shape[0],), dtype=mu.dtype, device=mu.device)
        u = mu + log_std.exp() * (z @ self.tie)
        log_jac = math.log(self.bound) + 2.0 * (math.log(2.0) - u - F_nn.softplus(-2.0 * u))
        scale = 2.0 * (log_std + log_jac).unsqueeze(-2)  # log (a′σ)², per slot
        per_copy = torch.where(self.tie > 0, scale, torch.full_like(scale, -math.inf))
        log_len = 0.5 * (torch.logsumexp(per_copy, -1) - self.tie.sum(-1).log())
        log_n = -0.5 * z**2 - 0.5 * math.log(2 * math.pi)
        return self.bound * torch.tanh(u), (log_n - log_len).sum(-1)


class SACAgent:
    """Actor, twin critics and their targets, the temperature, optimizers and replay buffer."""

    def __init__(self, obs_dim: int, act_dim: int, bound: float, cfg: SACConfig, seed: int | RunSeeds = 0,
                 device: str = "cpu") -> None:
        # The run's streams (an int seed is expanded the same way): networks, warm-up, replay.
        seeds = seed if isinstance(seed, RunSeeds) else run_seeds(seed)
        torch.manual_seed(seeds.torch)
        self.cfg, self.bound, self.device = cfg, bound, device
        self.actor = SquashedGaussianActor(obs_dim, act_dim, bound, cfg.hidden, cfg.log_std_min,
                                           cfg.log_std_max).to(device)
        small_init_(self.actor.mu, cfg.actor_out_init)
        self.critics = TwinQ(lambda: Critic(obs_dim, act_dim, cfg.hidden).to(device), cfg.critic_lr)
        self.log_alpha = torch.tensor(math.log(cfg.init_alpha), device=device, requires_grad=True)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=cfg.alpha_lr)
        self.buffer = ReplayBuffer(cfg.buffer_size, obs_dim, act_dim, seeds.replay)
        self.rng = seeds.noise
        self.anchor = pead_extend.Anchor(cfg.anchor, SquashedGaussianActor.deterministic, cfg.anchor_space)
        self._make_optimizers()

    def _make_optimizers(self) -> None:
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=self.cfg.actor_lr, fused=True)

    @property
    def act_dim(self) -> int:
        """Current action dimension (changes at extension)."""
        return self.actor.mu.out_features

    @property
    def target_entropy(self) -> float:
        """−dim(A), the paper's heuristic: −l in a reduced stage, −6 once extended (with the
        "inside" noise, −l of the space it is drawn in)."""
        tie = self.actor.tie
        return -float(self.act_dim if tie is None else tie.shape[0])

    @torch.no_grad()
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """A sampled action per observation, or with ``explore`` False the mean action."""
        x = torch.as_tensor(obs, dtype=self.actor.mu.weight.dtype, device=self.device)
        a = self.actor.sample(x)[0] if explore else self.actor.deterministic(x)
        return a.cpu().numpy().astype(np.float32)

    def explore(self, obs: np.ndarray, warmup: bool) -> np.ndarray:
        """The training loop's action: uniform in ±bound during the warm-up (``random_warmup``),
        then a sample of the policy."""
        if warmup and self.cfg.random_warmup:
            return self.rng.uniform(-self.bound, self.bound, (len(obs), self.act_dim)).astype(np.float32)
        return self.act(obs)

    def rng_streams(self) -> dict[str, np.random.Generator]:
        """The warm-up stream (the policy samples from torch's generator)."""
        return {"noise": self.rng}

    def probes(self) -> offpolicy.Probes:
        """Twin-critic minimum (a soft Q: it counts the entropy bonus too), the mean head and
        the mean action, for the learning diagnostics."""
        return offpolicy.Probes(self.critics.min, self.actor.pre_squash, self.actor.deterministic,
                                self.actor.mu.weight.dtype)

    def update(self, batch: Batch, train_actor: bool = True) -> dict[str, torch.Tensor]:
        """One step of both critics towards the soft clipped double-Q target, then (unless
        ``train_actor`` is off) one actor step and one temperature step towards
        ``target_entropy``, then the soft target updates."""
        dtype = self.actor.mu.weight.dtype
        t = lambda x: torch.as_tensor(x, dtype=dtype, device=self.device)  # noqa: E731
        obs, act, rew, nxt, done = map(t, batch)
        alpha = self.log_alpha.detach().exp()
        with torch.no_grad():
            if self.cfg.target_action == "mean":
                q_next = self.critics.target_min(nxt, self.actor.deterministic(nxt))
            else:
                nxt_act, nxt_logp = self.actor.sample(nxt)
                q_next = self.critics.target_min(nxt, nxt_act) - alpha * nxt_logp
            target = rew + self.cfg.gamma * (1.0 - done) * q_next
        out = self.critics.step(obs, act, target)
        if train_actor:
            out.update(self._actor_step(obs, alpha))
        self.critics.soft_update(self.cfg.tau)
        return out

    def _actor_step(self, obs: torch.Tensor, alpha: torch.Tensor) -> dict[str, torch.Tensor]:
        pi, logp = self.actor.sample(obs)
        q = self.critics.min(obs, pi)
        pi_loss = (alpha * logp - q).mean()
        if self.cfg.action_l2 > 0:
            pi_loss = pi_loss + self.cfg.action_l2 * self.actor.pre_squash(obs).pow(2).mean()
        if self.anchor.policy is not None:
            pi_loss = pi_loss + self.anchor.penalty(obs, self.actor.deterministic(obs), q)
        self.actor_opt.zero_grad()
        pi_loss.backward()
        self.actor_opt.step()
        alpha_loss = -(self.log_alpha.exp() * (logp.detach() + self.target_entropy)).mean()
        self.alpha_opt.zero_grad()
        alpha_loss.backward()
        self.alpha_opt.step()
        # Detached tensors, not floats: .item() per update would force a device sync on the hot path.
        return {"losses/actor_loss": pi_loss.detach(), "losses/alpha": alpha,
                "losses/alpha_loss": alpha_loss.detach(), "losses/entropy": -logp.detach().mean()}

    def state_dict(self) -> dict:
        """Networks, targets, temperature and optimizers (see ``pead.learn.checkpoint``)."""
        tie = {} if self.actor.tie is None else {"noise_tie": self.actor.tie.clone()}
        return {"act_dim": self.act_dim, "log_alpha": self.log_alpha.detach().clone(), **self.anchor.state_dict(),
                **tie, **{name: getattr(self, name).state_dict() for name in ("actor", "critics", "actor_opt", "alpha_opt")}}

    def load_state_dict(self, state: dict) -> None:
        """Restores ``state_dict()`` into an agent of the same action dimension."""
        for name in ("actor", "critics", "actor_opt", "alpha_opt"):
            getattr(self, name).load_state_dict(state[name])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.actor.tie = state["noise_tie"].clone() if "noise_tie" in state else None
        self.anchor.load_state_dict(state, self.actor)

    def extend(self, f: np.ndarray, ext: np.ndarray) -> None:
        """PEAD: the actor's mean and log-std heads (output rows, eq. 18), both critics and both
        critic targets (action-input columns, eq. 19) and the replay buffer's actions; the
        entropy target follows the dimension (−l → −m) and log α is kept. The squash makes the
        mean action exact only for an E that copies columns (``commutes_with_tanh``: the paper's
        F and the 1d→3d step), so any other is refused. Actor and critic Adam are rebuilt (as
        DDPG's); the temperature's Adam is kept, since log α is the same parameter. With
        ``extend_noise = "inside"`` the noise stays in the first stage's space (E composed)."""
        if not pead_extend.commutes_with_tanh(ext):
            raise ValueError("SAC's tanh squash extends exactly only for a column-copying pinv(F)")
        self.actor.mu = pead_extend.extend_output_layer(self.actor.mu, ext)
        self.actor.log_std = pead_extend.extend_output_layer(self.actor.log_std, ext)
        if self.cfg.extend_noise == "inside":
            e = torch.as_tensor(np.asarray(ext), dtype=self.actor.mu.weight.dtype, device=self.device)
            self.actor.tie = e if self.actor.tie is None else self.actor.tie @ e
        self.critics.extend(f)
        self.buffer.map_actions(ext)
        self._make_optimizers()
        self.anchor.reset(self.actor, ext)


ALGO = off_policy("sac", SACConfig, SACAgent, "SAC")
#: ``ALGO.train``: trains SAC through a run's stages (``pead.learn.offpolicy.train``).
train = ALGO.train
