"""Exploration noise correlated in time: the deterministic actors' (DDPG's and TD3's
``noise_rho``), Gaussian, white or AR(1); and PPO's gSDE matrices (``SdeNoise``).

Why correlation: the compliance law integrates the gains it is given, so a gain perturbation
that changes sign every control step averages out over the ~10 steps the loop takes to answer,
and the critic sees little of what a sustained change of that gain would do. The best actions
on these plants are constant ones (``action_search``), and a sustained perturbation is what
explores them, as the Ornstein-Uhlenbeck noise of the original DDPG (Lillicrap et al. 2016)
did. Here it is an AR(1) process per env and action dimension, x ← ρ·x + √(1 − ρ²)·ε, which
is stationary at N(0, 1) for every ρ, so σ keeps its meaning: ρ 0 is today's white noise, draw
for draw, and a correlation time of ~1/(1 − ρ) control steps (ρ 0.9: ten steps, a fifth of an
episode)."""

from __future__ import annotations

import numpy as np
import torch

from pead.learn.run import rng_state, set_rng_state


class Correlated:
    """The unit AR(1) state behind the noise; ``draw`` scales it by each dimension's σ."""

    def __init__(self, rho: float, rng: np.random.Generator) -> None:
        self.rho, self.rng = rho, rng
        self.state: np.ndarray | None = None

    def draw(self, mean: np.ndarray | float, std: np.ndarray | float, shape: tuple[int, ...]) -> np.ndarray:
        """Noise of ``shape`` (envs × action dims) with the given mean and σ per dimension."""
        if self.rho == 0:
            return self.rng.normal(mean, std, shape)
        z = self.rng.standard_normal(shape)
        if self.state is None or self.state.shape != shape:
            self.state = z  # started stationary: the first draw is already N(0, 1)
        else:
            self.state = self.rho * self.state + np.sqrt(1.0 - self.rho**2) * z
        return mean + std * self.state

    def extend(self, ext: np.ndarray) -> None:
        """Maps the state through E = pinv(F), each full dimension rescaled to unit variance:
        for the paper's F this copies each reduced dimension's state into its slots, so the
        noise continues exactly as the 3-D noise would have, now free to split."""
        if self.state is not None:
            e = np.asarray(ext)
            norm = np.sqrt((e**2).sum(axis=0))
            self.state = (self.state @ e) / np.where(norm > 0, norm, 1.0)

    def state_dict(self) -> dict[str, torch.Tensor]:
        """The state under "noise_state", for the agent's checkpoint (empty before a draw)."""
        return {"noise_state": torch.as_tensor(self.state)} if self.state is not None else {}

    def load_state_dict(self, state: dict) -> None:
        """Restores ``state_dict()`` from an agent's checkpoint."""
        self.state = state["noise_state"].numpy().copy() if "noise_state" in state else None


class SdeNoise:
    """gSDE's noise matrices Θ (Raffin et al. 2021), one per env: PPO's ``exploration = "sde"``
    draws its noise as σ(s) ⊙ Θᵀ h(s)/|h(s)| (``PPOAgent.sample``), so a gain change is held
    while the state is, for the reason above. ``theta`` is None when off (white noise). The
    matrices come from the run's noise stream, which PPO uses for nothing else, so white-noise
    runs draw exactly what they drew before."""

    def __init__(self, on: bool, every: int, hidden: int, n: int, act_dim: int, rng: np.random.Generator,
                 state: dict | None) -> None:
        self.on, self.every, self.hidden, self.n, self.rng = on, every, hidden, n, rng
        self.theta: np.ndarray | None = None
        self.steps = 0
        if state:
            set_rng_state(rng, state["rng"])
            self.theta, self.steps = state["theta"].numpy(), int(state["steps"])
        elif self.on:
            self.redraw(range(n), act_dim)

    def redraw(self, envs, act_dim: int | None = None) -> None:
        """New Θ for ``envs``; with ``act_dim`` (an extension, or the start) every env's Θ gets
        that width. Float32, as the policy computes, so a step reads it without a copy."""
        if not self.on:
            return
        if act_dim is not None:
            self.theta = np.zeros((self.n, self.hidden, act_dim), np.float32)
        assert self.theta is not None
        for i in envs:
            self.theta[i] = self.rng.standard_normal(self.theta.shape[1:])

    def step(self, ended: np.ndarray) -> None:
        """After a step: envs whose episode ended draw anew, and all every ``sde_sample_steps``."""
        self.steps += 1
        if self.on:
            assert self.theta is not None
            self.redraw(range(self.n) if self.every and self.steps % self.every == 0 else ended)

    def state_dict(self) -> dict | None:
        if not self.on:
            return None
        return {"theta": torch.from_numpy(self.theta), "steps": self.steps, "rng": rng_state(self.rng)}
