"""PPO (Schulman et al.) with the paper's settings and PEAD extension of its Gaussian policy.

One file, cleanrl style. The policy's mean and log-std come from two dense heads (``mu``,
``log_std``: the paper's 64×3 layers); an old actor samples the memory and is synced to the
online actor after each round of updates, when the memory is cleared. PEAD extends both heads
of both actors right after a sync, before the next memory is sampled (paper III-C-2), so no
memory needs mapping."""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from pead.agents.nets import ObsScale
from pead.agents.registry import Algo, StagePolicy
from pead.errors import ConfigError
from pead.learn import extend as pead_extend
from pead.learn import run as training
from pead.learn.diagnostics import EpisodeTrace
from pead.learn.noise import SdeNoise
from pead.learn.rundir import RunSettings
from pead.learn.settings import RunSeeds, TrainConfig, run_seeds


@dataclass
class PPOConfig:
    """PPO hyperparameters; paper values where the paper gives them (section IV-B)."""

    actor_lr: float = 1e-4
    """Actor learning rate (paper 1e-4)."""
    critic_lr: float = 1e-3
    """Critic learning rate (paper 1e-3)."""
    hidden: int = 64
    """Hidden width (paper: 64)."""
    rollout_steps: int = 64
    """Steps per env in one memory (paper silent)."""
    epochs: int = 10
    """Passes over a memory before the old actor is synced (paper silent)."""
    minibatch: int = 64
    """Minibatch size (paper silent)."""
    clip: float = 0.2
    """PPO clip range (paper silent; standard)."""
    gamma: float = 0.99
    """Discount (paper silent)."""
    gae_lambda: float = 0.95
    """GAE λ (paper silent)."""
    init_log_std: float = -1.0
    """Initial log-std bias of the policy (σ ≈ 0.37 in action units)."""
    mean_bias_lr: float = 0.0
    """Learning rate of the mean head's bias alone, the policy's state-independent gains (0:
    ``actor_lr``, as the paper). Adam moves a weight by at most about its lr per step, so at
    1e-4 and 40 steps per memory the mean's bias can travel ≈ 0.9 in a 1200-episode run if every
    step agrees, and the best constant action lies up to 0.8 from fixed K̂ (beyond the paper)."""
    exploration: str = "white"
    """How the memory's actions are drawn from N(mu(s), σ(s)²): "white", a fresh draw each
    step (the paper); "sde", generalized state-dependent exploration (gSDE, Raffin et al.
    2021; beyond the paper): noise σ(s) ⊙ Θᵀ h(s)/|h(s)|, with h the policy's last hidden
    layer and Θ a standard-normal matrix per env, redrawn at each episode start. For a fresh Θ
    each action is N(mu(s), σ(s)²), the law the likelihood ratio uses (as gSDE does), but the
    noise changes only as the state does: the compliance law integrates the gains, and a gain
    change held over an episode moves the return where white noise averages out."""
    sde_sample_steps: int = 0
    """With "sde": Θ is also redrawn every this many steps (0: only at episode starts)."""

    def __post_init__(self) -> None:
        if self.exploration not in ("white", "sde"):
            raise ConfigError(f"invalid config: ppo.exploration = {self.exploration!r} (use white or sde)")
        if self.mean_bias_lr < 0:
            raise ConfigError(f"invalid config: ppo.mean_bias_lr = {self.mean_bias_lr} (must be at least 0)")
        if self.sde_sample_steps < 0:
            raise ConfigError(f"invalid config: ppo.sde_sample_steps = {self.sde_sample_steps} (must be at least 0)")


class GaussianActor(nn.Module):
    """s → N(mu(s), exp(log_std(s))²): two 64-unit layers, then the ``mu`` and ``log_std`` heads."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: int, init_log_std: float) -> None:
        super().__init__()
        self.obs_scale = ObsScale()
        self.fc1 = nn.Linear(obs_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.mu = nn.Linear(hidden, act_dim)
        self.log_std = nn.Linear(hidden, act_dim)
        with torch.no_grad():
            self.log_std.weight.mul_(0.01)
            self.log_std.bias.fill_(init_log_std)

    def forward(self, obs: torch.Tensor) -> torch.distributions.Normal:
        return self.with_features(obs)[0]

    def with_features(self, obs: torch.Tensor) -> tuple[torch.distributions.Normal, torch.Tensor]:
        """The policy and its last hidden layer (gSDE's features)."""
        h = torch.tanh(self.fc2(torch.tanh(self.fc1(self.obs_scale(obs)))))
        return torch.distributions.Normal(self.mu(h), self.log_std(h).clamp(-5, 1).exp()), h


class ValueNet(nn.Module):
    """s → V(s); its input is the state only, so PEAD leaves it unchanged."""

    def __init__(self, obs_dim: int, hidden: int) -> None:
        super().__init__()
        self.obs_scale = ObsScale()
        self.fc1 = nn.Linear(obs_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.v = nn.Linear(hidden, 1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.v(torch.tanh(self.fc2(torch.tanh(self.fc1(self.obs_scale(obs)))))).squeeze(-1)


class PPOAgent:
    """Online actor, old actor, critic and their optimizers."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: PPOConfig, seed: int | RunSeeds = 0, device: str = "cpu") -> None:
        torch.manual_seed((seed if isinstance(seed, RunSeeds) else run_seeds(seed)).torch)
        self.cfg, self.device = cfg, device
        self.actor = GaussianActor(obs_dim, act_dim, cfg.hidden, cfg.init_log_std).to(device)
        self.old_actor = copy.deepcopy(self.actor)
        self.critic = ValueNet(obs_dim, cfg.hidden).to(device)
        self._make_optimizers()

    def _make_optimizers(self) -> None:
        params: Any = self.actor.parameters()
        if self.cfg.mean_bias_lr:
            rest = [p for p in self.actor.parameters() if p is not self.actor.mu.bias]
            params = [{"params": rest}, {"params": [self.actor.mu.bias], "lr": self.cfg.mean_bias_lr}]
        self.actor_opt = torch.optim.Adam(params, lr=self.cfg.actor_lr, fused=True)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=self.cfg.critic_lr, fused=True)

    @property
    def act_dim(self) -> int:
        """Current action dimension."""
        return self.actor.mu.out_features

    @torch.no_grad()
    def sample(self, obs: np.ndarray, theta: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Actions and their log-probabilities under the old actor (the memory's policy);
        ``theta`` (envs × hidden × act): gSDE's noise matrices, else white noise."""
        dist, h = self.old_actor.with_features(torch.as_tensor(obs, dtype=torch.float32, device=self.device))
        if theta is None:
            a = dist.sample()
        else:
            # A unit vector against a standard-normal matrix is standard normal: the same law.
            u = h / h.norm(dim=-1, keepdim=True).clamp_min(1e-12)
            eps = torch.einsum("nh,nha->na", u, torch.as_tensor(theta, dtype=torch.float32, device=self.device))
            a = dist.mean + dist.stddev * eps
        return a.cpu().numpy(), dist.log_prob(a).sum(-1).cpu().numpy()

    @torch.no_grad()
    def value(self, obs: np.ndarray) -> np.ndarray:
        """V(s) for a batch."""
        return self.critic(torch.as_tensor(obs, dtype=torch.float32, device=self.device)).cpu().numpy()

    def update(self, obs: np.ndarray, act: np.ndarray, logp: np.ndarray, adv: np.ndarray, ret: np.ndarray,
               rng: np.random.Generator) -> dict[str, float]:
        """``epochs`` passes of clipped-surrogate and value minibatch steps, then syncs the old actor."""
        t = lambda x: torch.as_tensor(x, dtype=torch.float32, device=self.device)  # noqa: E731
        obs_t, act_t, logp_t, ret_t = t(obs), t(act), t(logp), t(ret)
        adv_t = t((adv - adv.mean()) / (adv.std() + 1e-8))
        pi_loss = v_loss = torch.zeros(())
        for _ in range(self.cfg.epochs):
            for idx in np.array_split(rng.permutation(len(obs)), max(1, len(obs) // self.cfg.minibatch)):
                dist = self.actor(obs_t[idx])
                ratio = (dist.log_prob(act_t[idx]).sum(-1) - logp_t[idx]).exp()
                clipped = ratio.clamp(1 - self.cfg.clip, 1 + self.cfg.clip)
                pi_loss = -torch.min(ratio * adv_t[idx], clipped * adv_t[idx]).mean()
                self.actor_opt.zero_grad()
                pi_loss.backward()
                self.actor_opt.step()
                v_loss = ((self.critic(obs_t[idx]) - ret_t[idx]) ** 2).mean()
                self.critic_opt.zero_grad()
                v_loss.backward()
                self.critic_opt.step()
        self.old_actor.load_state_dict(self.actor.state_dict())
        return {"losses/policy_loss": pi_loss.item(), "losses/value_loss": v_loss.item()}

    def state_dict(self) -> dict:
        """Actors, critic and optimizers as tensors (see ``pead.learn.checkpoint``)."""
        return {"act_dim": self.act_dim, "actor": self.actor.state_dict(), "old_actor": self.old_actor.state_dict(),
                "critic": self.critic.state_dict(), "actor_opt": self.actor_opt.state_dict(),
                "critic_opt": self.critic_opt.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        """Restores ``state_dict()`` into an agent of the same action dimension."""
        for name in ("actor", "old_actor", "critic", "actor_opt", "critic_opt"):
            getattr(self, name).load_state_dict(state[name])

    def extend(self, f: np.ndarray, ext: np.ndarray) -> None:
        """PEAD: both heads of online and old actor, W·pinv(F) → W (eq. 18). The mean is exact
        for any F; the log-std head gets the same map, which for the paper's F copies each
        reduced σ into its slots. The critic sees states only, so ``f`` changes nothing here.
        Called right after a sync, so old == online stays true. Adam is rebuilt (see
        ``DDPGAgent.extend``)."""
        for actor in (self.actor, self.old_actor):
            actor.mu = pead_extend.extend_output_layer(actor.mu, ext)
            actor.log_std = pead_extend.extend_output_layer(actor.log_std, ext)
        self._make_optimizers()


def gae(rew: np.ndarray, val: np.ndarray, next_val: np.ndarray, term: np.ndarray, end: np.ndarray,
        valid: np.ndarray, gamma: float, lam: float) -> np.ndarray:
    """GAE over a (T, n) memory. Terminations cut the bootstrap; truncations (and the memory's
    end) bootstrap from V(next obs); invalid rows (NEXT_STEP reset steps) hold no transition
    and the chain never crosses them, since every episode end is followed by one."""
    adv = np.zeros_like(rew)
    last = np.zeros(rew.shape[1])
    for t in range(len(rew) - 1, -1, -1):
        delta = rew[t] + gamma * (1.0 - term[t]) * next_val[t] - val[t]
        last = np.where(valid[t], delta + gamma * lam * (1.0 - end[t]) * last, 0.0)
        adv[t] = last
    return adv


@torch.no_grad()
def policy_spread(agent: PPOAgent, obs: np.ndarray) -> dict[str, float]:
    """The policy's σ per action dimension and its entropy, averaged over a memory's states:
    whether exploration is collapsing or still wide, gain by gain."""
    dist = agent.actor(torch.as_tensor(obs, dtype=torch.float32, device=agent.device))
    std = dist.stddev.mean(0).cpu().numpy()
    return {"diag/policy_std_mean": float(std.mean()), "diag/entropy": float(dist.entropy().sum(-1).mean()),
            **{f"diag/policy_std_a{j}": float(s) for j, s in enumerate(std)}}


def train(tc: TrainConfig, cfg: PPOConfig | None = None, resume: bool = False) -> list[dict]:
    """Trains PPO through the stages of ``tc``; returns the episode rows. Checkpoints fall on
    memory boundaries (after an update), so a resumed run needs no half-filled memory and
    continues bit-identically."""
    cfg = cfg or PPOConfig()
    plan, rule, device, run, env, seeds = training.open_run(tc, ALGO.name, cfg, resume)
    st = run.state
    k = int(st["stage"]) if st else 0
    agent = PPOAgent(12, plan.mapping(k).dim, cfg, seeds, device)
    rng = seeds.minibatch
    trace = EpisodeTrace(tc.num_envs, cfg.gamma)
    policy_std: float | str = ""  # blank in progress.csv until the first update
    if st:
        trace.load_state_dict(st["diag"])
        policy_std = st["policy_std"]
        agent.load_state_dict(st["agent"])
        training.set_rng_state(rng, st["rng"]["minibatch"])
        obs, ep_ret, opt_time, ext_time, stage_start = training.restore_loop(st, env)
    else:
        obs = env.reset(seed=seeds.envs)[0]
        ep_ret, opt_time, ext_time, stage_start = np.zeros(tc.num_envs), 0.0, 0.0, 0
    n, T = tc.num_envs, cfg.rollout_steps
    sde = SdeNoise(cfg.exploration == "sde", cfg.sde_sample_steps, cfg.hidden, n, agent.act_dim, seeds.noise,
                   st.get("sde") if st else None)
    while run.episodes < tc.episodes:
        # Right after a sync, before the next memory is sampled: the paper's extension moment.
        if plan.due(k, run.rows, stage_start, rule):
            k, dt = training.extend_stage(plan, k, agent, env, trace)
            stage_start, ext_time = run.episodes, ext_time + dt
            sde.redraw(range(n), agent.act_dim)
        d = agent.act_dim
        m = {key: np.zeros((T, n) + shape, np.float32) for key, shape in
             (("obs", (12,)), ("next", (12,)), ("act", (d,)), ("logp", ()), ("rew", ()), ("term", ()),
              ("end", ()), ("valid", ()))}
        for t in range(T):
            a, logp = agent.sample(obs, sde.theta)
            nxt, rew, term, trunc, info = env.step(a)
            live = ~info["autoreset"]
            run.steps += int(live.sum())
            for key, v in (("obs", obs), ("next", nxt), ("act", a), ("logp", logp), ("rew", rew),
                           ("term", term), ("end", term | trunc), ("valid", live)):
                m[key][t] = v
            ep_ret[live] += rew[live]
            trace.add(live, obs, a, rew)
            # Envs that end together may overshoot the budget: log exactly tc.episodes.
            for i in np.flatnonzero(live & (term | trunc))[:max(0, tc.episodes - run.episodes)]:
                trace.end(i)
                if trace.due():
                    d_v = trace.summary(lambda o, _a: agent.critic(o))
                    run.losses({f"diag/{key}": v for key, v in d_v.items()})
                run.episode(ep_ret[i], info, i, action_dim=d, opt_time_s=opt_time, extension_time_s=ext_time,
                            policy_std_mean=policy_std, **trace.row())
                ep_ret[i] = 0.0
            sde.step(np.flatnonzero(live & (term | trunc)))
            obs = nxt
        tu = time.perf_counter()
        flat = lambda key: m[key].reshape((T * n,) + m[key].shape[2:])  # noqa: E731
        val = agent.value(flat("obs")).reshape(T, n)
        next_val = agent.value(flat("next")).reshape(T, n)
        adv = gae(m["rew"], val, next_val, m["term"], m["end"], m["valid"].astype(bool), cfg.gamma, cfg.gae_lambda)
        keep = flat("valid").astype(bool)
        run.losses(agent.update(flat("obs")[keep], flat("act")[keep], flat("logp")[keep], adv.reshape(-1)[keep],
                                (adv + val).reshape(-1)[keep], rng))
        spread = policy_spread(agent, flat("obs")[keep])
        run.losses(spread)
        policy_std = spread["diag/policy_std_mean"]
        opt_time += time.perf_counter() - tu
        if run.checkpoint_due() or run.episodes >= tc.episodes:
            run.checkpoint({"algo": ALGO.name, "stage": k, "stage_start": stage_start,
                            "extension": torch.from_numpy(plan.extension(k)), "agent": agent.state_dict(),
                            "rng": {"minibatch": training.rng_state(rng), "torch": torch.get_rng_state()},
                            "obs": torch.from_numpy(obs), "ep_ret": torch.from_numpy(ep_ret),
                            "env": env.snapshot(), "opt_time_s": opt_time, "extension_time_s": ext_time,
                            "diag": trace.state_dict(), "policy_std": policy_std, "sde": sde.state_dict()},
                           complete=run.episodes >= tc.episodes)
    return training.finish_run(run, env, plan, tc, "PPO")


def policy_from_checkpoint(settings: RunSettings, state: dict[str, Any] | None, act_dim: int,
                           bound: float) -> StagePolicy:
    """The policy's mean, clipped to the bounds (``state`` None: its initial networks)."""
    agent = PPOAgent(12, act_dim, ALGO.config(settings.algo_config), settings.train.seed)
    if state:
        agent.load_state_dict(state)

    def act(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            mu = agent.actor(torch.as_tensor(obs, dtype=torch.float32)).mean.numpy()
        return np.clip(mu, -bound, bound)

    return act


ALGO = Algo("ppo", PPOConfig, train, policy_from_checkpoint, PPOAgent.extend)
