"""Exploration noise of the deterministic actors (DDPG's ``noise_rho``, TD3's): Gaussian, white
or correlated in time.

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
