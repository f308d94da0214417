"""ARS (Mania, Guy and Recht 2018, "Simple random search provides a competitive approach to
reinforcement learning"), beyond the paper, with PEAD's exact extension. One file.

The policy is a = clip(b + W·(s − μ)/σ) in the stage's reduced actions, with μ, σ the running
mean and std of the states seen so far (ARS V2), frozen during an iteration. Each iteration
draws ``directions`` standard-normal perturbations δ_k of θ = (b, W) and plays θ ± ν·δ_k, each
pair on the same episode (the same reset seed, so the same initial pose error and sensor
noise): the difference of a pair is then the perturbation's effect, not the episode's luck,
which on this task spreads returns by more than the gains they are looking for. The ``top``
pairs by best return step θ += α/(top·σ_R)·Σ (r⁺ − r⁻)·δ_k, σ_R the std of their 2·top returns.
A real cell can replay an episode too: its initial error is a commanded pose.

``policy = "bias"`` learns b alone: gains that do not depend on the state, the class that
``action_search`` optimises. PEAD extends θ exactly: b ← b·E, W ← Eᵀ·W (eq. 18 for a linear
layer; the normaliser sees states only and is unchanged)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from pead.agents.registry import OBS_DIM, Algo, StagePolicy
from pead.errors import ConfigError
from pead.learn import run as training
from pead.learn.rundir import RunSettings
from pead.learn.settings import TRAIN_SEED_BASE, TRAIN_SEED_STRIDE, TrainConfig

POLICIES = ("linear", "bias")


@dataclass
class ARSConfig:
    """ARS hyperparameters (not in the paper; chosen on `paper-edge`, docs/pead.md "ARS")."""

    directions: int = 8
    """Perturbations per iteration (N): 2·N episodes, N pairs."""
    top: int = 8
    """Pairs that step θ (ARS's b), the best by max(r⁺, r⁻); all N when ``top`` ≥ N."""
    noise: float = 0.1
    """Perturbation scale ν, in correction-factor units for b."""
    step: float = 0.2
    """Step size α (per unit of return std)."""
    step_final: float = 1.0
    """α at the run's last episode as a fraction of ``step``; α falls linearly with the episodes
    played (1: constant, ARS's own rule). The step is normalised by the returns' std, so a
    constant α keeps θ on a random walk of fixed size around the optimum, which is all that a
    constant-gain learner has left to lose there."""
    policy: str = "bias"
    """"bias": state-independent gains b; "linear": b + W·(s − μ)/σ (ARS V2)."""
    weight_noise: float = 0.1
    """With "linear": W's perturbations are this times ν (the normalised state is O(1) per
    feature, and W sees 12 of them)."""

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ConfigError(f"invalid config: ars.policy = {self.policy!r} (use {' or '.join(POLICIES)})")
        if self.directions < 1:
            raise ConfigError(f"invalid config: ars.directions = {self.directions} (must be at least 1)")
        if self.top < 1:
            raise ConfigError(f"invalid config: ars.top = {self.top} (must be at least 1)")
        for name in ("noise", "step", "weight_noise"):
            if not float(getattr(self, name)) > 0:
                raise ConfigError(f"invalid config: ars.{name} = {getattr(self, name)} (must be positive)")
        if not 0.0 <= float(self.step_final) <= 1.0:
            raise ConfigError(f"invalid config: ars.step_final = {self.step_final} (must be in [0, 1])")

    def step_at(self, progress: float) -> float:
        """α after ``progress`` (episodes played / the run's episodes, 0 … 1) of the run."""
        return self.step * (1.0 - (1.0 - self.step_final) * min(max(progress, 0.0), 1.0))


class ARSAgent:
    """θ = (b, W), the state normaliser and the search's random stream."""

    def __init__(self, act_dim: int, cfg: ARSConfig, rng: np.random.Generator) -> None:
        self.cfg, self.rng = cfg, rng
        self.b = np.zeros(act_dim)
        self.w = np.zeros((act_dim, OBS_DIM))
        self.count = 0.0
        self.sum = np.zeros(OBS_DIM)
        self.sumsq = np.zeros(OBS_DIM)
        self.mean, self.std = np.zeros(OBS_DIM), np.ones(OBS_DIM)

    @property
    def act_dim(self) -> int:
        return len(self.b)

    @property
    def theta(self) -> np.ndarray:
        return np.concatenate([self.b, self.w.ravel()]) if self.cfg.policy == "linear" else self.b.copy()

    def set_theta(self, theta: np.ndarray) -> None:
        d = self.act_dim
        self.b = theta[:d].copy()
        if self.cfg.policy == "linear":
            self.w = theta[d:].reshape(d, OBS_DIM).copy()

    def act(self, thetas: np.ndarray, obs: np.ndarray, bound: float) -> np.ndarray:
        """Row i's action under parameters ``thetas[i]`` ((n, dim θ), or (dim θ,) for all)."""
        thetas = np.broadcast_to(thetas, (len(obs), thetas.shape[-1]))
        d = self.act_dim
        a = thetas[:, :d].copy()
        if self.cfg.policy == "linear":
            z = (np.asarray(obs, float) - self.mean) / self.std
            a += np.einsum("nij,nj->ni", thetas[:, d:].reshape(-1, d, OBS_DIM), z)
        return np.clip(a, -bound, bound)

    def directions(self) -> np.ndarray:
        """This iteration's N perturbations of θ, W's scaled by ``weight_noise``."""
        d = self.rng.standard_normal((self.cfg.directions, len(self.theta)))
        d[:, self.act_dim:] *= self.cfg.weight_noise
        return d

    def update(self, delta: np.ndarray, r_plus: np.ndarray, r_minus: np.ndarray,
               step: float | None = None) -> dict[str, float]:
        """ARS's step (α = ``step``, else the config's) from the N pairs' returns; returns the
        step's scalars."""
        top = min(self.cfg.top, self.cfg.directions)
        k = np.argsort(-np.maximum(r_plus, r_minus), kind="stable")[:top]
        sigma = float(np.concatenate([r_plus[k], r_minus[k]]).std())
        g = ((r_plus[k] - r_minus[k])[:, None] * delta[k]).sum(0) / (top * max(sigma, 1e-8))
        alpha = self.cfg.step if step is None else step
        self.set_theta(self.theta + alpha * g)
        return {"losses/return_std": sigma, "losses/step_norm": float(alpha * np.linalg.norm(g))}

    def observe(self, obs: np.ndarray) -> None:
        """Adds states to the normaliser's sums (applied by ``refresh``, between iterations)."""
        o = np.asarray(obs, float)
        self.count += len(o)
        self.sum += o.sum(0)
        self.sumsq += (o * o).sum(0)

    def refresh(self) -> None:
        if self.count > 1:
            self.mean = self.sum / self.count
            self.std = np.sqrt(np.maximum(self.sumsq / self.count - self.mean ** 2, 0.0)) + 1e-8

    def extend(self, f: np.ndarray, ext: np.ndarray) -> None:
        """PEAD: b ← b·E and W ← Eᵀ·W, so every state gets the same applied action (eq. 18)."""
        e = np.asarray(ext, float)
        self.b = self.b @ e
        self.w = e.T @ self.w

    def state_dict(self) -> dict[str, Any]:
        """θ, the normaliser and the stream, as plain lists (exact for float64)."""
        arrays = {k: getattr(self, k).tolist() for k in ("b", "w", "sum", "sumsq", "mean", "std")}
        return {**arrays, "count": self.count, "rng": training.rng_state(self.rng)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        for k in ("b", "w", "sum", "sumsq", "mean", "std"):
            setattr(self, k, np.array(state[k], float))
        self.count = float(state["count"])
        if "rng" in state:
            training.set_rng_state(self.rng, state["rng"])


def pair_seeds(seed: int, first: int, n: int) -> list[int]:
    """Reset seeds of pairs ``first … first + n − 1`` of run seed ``seed``: training seeds
    (``pead.learn.settings``), disjoint from every held-out test and tuning seed."""
    if first + n > TRAIN_SEED_STRIDE:
        raise ConfigError(f"invalid config: ars needs {first + n} episode pairs, at most {TRAIN_SEED_STRIDE} per run")
    base = TRAIN_SEED_BASE + seed * TRAIN_SEED_STRIDE
    return [base + first + i for i in range(n)]


def train(tc: TrainConfig, cfg: ARSConfig | None = None, resume: bool = False) -> list[dict]:
    """Trains ARS through the stages of ``tc``; returns the episode rows. An iteration's 2·N
    episodes run in batches of ``num_envs``; checkpoints fall between iterations, so a resumed
    run continues bit-identically. The logged episodes are the perturbed policies'."""
    cfg = cfg or ARSConfig()
    plan, rule, _device, run, env, seeds = training.open_run(tc, ALGO.name, cfg, resume)
    st = run.state
    k = int(st["stage"]) if st else 0
    bound = float(env.config.compliance.action_ub)
    agent = ARSAgent(plan.mapping(k).dim, cfg, seeds.noise)
    pairs, opt_time, ext_time, stage_start = 0, 0.0, 0.0, 0
    if st:
        agent.load_state_dict(st["agent"])
        pairs, opt_time, ext_time, stage_start = (int(st["pairs"]), float(st["opt_time_s"]),
                                                  float(st["extension_time_s"]), int(st["stage_start"]))
    n = tc.num_envs
    while run.episodes < tc.episodes:
        if plan.due(k, run.rows, stage_start, rule):
            k, dt = training.extend_stage(plan, k, agent, env)
            stage_start, ext_time = run.episodes, ext_time + dt
        theta, delta = agent.theta, agent.directions()
        nu, N = cfg.noise, cfg.directions
        thetas = np.concatenate([theta + nu * delta, theta - nu * delta])
        ep_seeds = pair_seeds(tc.seed, pairs, N) * 2
        returns = np.zeros(2 * N)
        for lo in range(0, 2 * N, n):
            idx = np.arange(lo, min(lo + n, 2 * N))
            # A short last batch pads with copies of its first episode, which are not logged.
            rows = np.resize(idx, n)
            obs = env.reset(seed=[ep_seeds[i] for i in rows])[0]
            done = np.zeros(n, bool)
            done[len(idx):] = True
            ret, batch = np.zeros(n), thetas[rows]
            while not done.all():
                agent.observe(obs[~done])
                obs, rew, term, trunc, info = env.step(agent.act(batch, obs, bound))
                live = ~done & ~info["autoreset"]
                run.steps += int(live.sum())
                ret[live] += rew[live]
                for i in np.flatnonzero(live & (term | trunc)):
                    if run.episodes < tc.episodes:
                        run.episode(ret[i], info, i, action_dim=agent.act_dim, opt_time_s=opt_time,
                                    extension_time_s=ext_time)
                done |= live & (term | trunc)
            returns[idx] = ret[:len(idx)]
        pairs += N
        tu = time.perf_counter()
        run.losses(agent.update(delta, returns[:N], returns[N:], cfg.step_at(run.episodes / tc.episodes)))
        agent.refresh()
        opt_time += time.perf_counter() - tu
        if run.checkpoint_due() or run.episodes >= tc.episodes:
            run.checkpoint({"algo": ALGO.name, "stage": k, "stage_start": stage_start, "pairs": pairs,
                            "agent": agent.state_dict(), "opt_time_s": opt_time, "extension_time_s": ext_time},
                           complete=run.episodes >= tc.episodes)
    return training.finish_run(run, env, plan, tc, "ARS")


def policy_from_checkpoint(settings: RunSettings, state: dict[str, Any] | None, act_dim: int,
                           bound: float) -> StagePolicy:
    """θ unperturbed (``state`` None: θ = 0, fixed K̂)."""
    agent = ARSAgent(act_dim, ALGO.config(settings.algo_config), np.random.default_rng(0))
    if state:
        agent.load_state_dict(state)
    return lambda obs: agent.act(agent.theta, obs, bound)


ALGO = Algo("ars", ARSConfig, train, policy_from_checkpoint, ARSAgent.extend)
