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

from pead.learn import extend as pead_extend
from pead.learn.run import rng_state, set_rng_state


#: What ``Correlated.extend_mode`` may be (DDPG's and TD3's ``extend_noise``).
EXTEND_MODES = ("split", "keep", "inside")


class Correlated:
    """The unit AR(1) state behind the noise; ``draw`` scales it by each dimension's σ.

    ``extend_mode`` says what a PEAD extension does to it. "split" (as before): every full
    dimension draws its own noise from then on, so a reduced dimension copied into k slots (the
    paper's α = β = γ) is explored along that tied direction with 1/k of the variance it had,
    its slots now independent. "keep": the reduced space's noise goes on exactly as it was,
    copied through E, and independent noise of the same σ is added in the directions the old
    space cannot express (``pead.learn.extend.outside_projection``), so the extension adds
    exploration where the policy is new and takes none away where it has learned. "inside":
    the reduced space's noise alone, nothing outside it: the actor is free in the full space,
    its exploration is the reduced one's (DDPG's and TD3's `tuned` profiles; beyond the paper)."""

    def __init__(self, rho: float, rng: np.random.Generator, extend_mode: str = "split") -> None:
        self.rho, self.rng, self.extend_mode = rho, rng, extend_mode
        self.state: np.ndarray | None = None
        # "keep" after an extension: the noise is Σ_k z_k·M_k, z_k a unit AR(1) draw of
        # M_k's row count; one term per space the run has been in (the first is the start's).
        self.terms: list[np.ndarray] = []
        self.term_states: list[np.ndarray | None] = []

    def _unit(self, prev: np.ndarray | None, shape: tuple[int, ...]) -> np.ndarray:
        z = self.rng.standard_normal(shape)
        if self.rho == 0 or prev is None or prev.shape != shape:
            return z  # started stationary: the first draw is already N(0, 1)
        return self.rho * prev + np.sqrt(1.0 - self.rho**2) * z

    def draw(self, mean: np.ndarray | float, std: np.ndarray | float, shape: tuple[int, ...]) -> np.ndarray:
        """Noise of ``shape`` (envs × action dims) with the given mean and σ per dimension."""
        if self.terms:
            z = np.zeros(shape)
            for k, m in enumerate(self.terms):
                u = self._unit(self.term_states[k], (shape[0], m.shape[0]))
                if self.rho:  # white noise has no state to carry (nor to checkpoint)
                    self.term_states[k] = u
                z = z + u @ m
            return mean + std * z
        if self.rho == 0:
            return self.rng.normal(mean, std, shape)
        self.state = self._unit(self.state, shape)
        return mean + std * self.state

    def extend(self, ext: np.ndarray) -> None:
        """Maps the state through E = pinv(F), each full dimension rescaled to unit variance:
        for the paper's F this copies each reduced dimension's state into its slots, so the
        noise continues exactly as the 3-D noise would have, now free to split ("split"); or
        ("keep") maps each term of the noise through E the same way and adds one outside the old
        space."""
        e = np.asarray(ext, dtype=float)
        norm = np.sqrt((e**2).sum(axis=0))
        norm = np.where(norm > 0, norm, 1.0)
        if self.extend_mode in ("keep", "inside"):
            if not self.terms:
                self.terms, self.term_states = [np.eye(e.shape[0])], [self.state]
                self.state = None
            self.terms = [m @ e / norm for m in self.terms]
            if self.extend_mode == "keep":
                self.terms.append(pead_extend.outside_projection(e))
                self.term_states.append(None)
            return
        if self.state is not None:
            self.state = (self.state @ e) / norm

    def state_dict(self) -> dict[str, torch.Tensor]:
        """The state under "noise_state" (and, after a "keep" extension, each term's matrix and
        state under "noise_term_K" and "noise_state_K"), for the agent's checkpoint (empty
        before a draw)."""
        out = {"noise_state": torch.as_tensor(self.state)} if self.state is not None else {}
        out.update({f"noise_term_{k}": torch.as_tensor(m) for k, m in enumerate(self.terms)})
        out.update({f"noise_state_{k}": torch.as_tensor(s) for k, s in enumerate(self.term_states) if s is not None})
        return out

    def load_state_dict(self, state: dict) -> None:
        """Restores ``state_dict()`` from an agent's checkpoint."""
        self.state = state["noise_state"].numpy().copy() if "noise_state" in state else None
        n = sum(1 for key in state if key.startswith("noise_term_"))
        self.terms = [state[f"noise_term_{k}"].numpy().copy() for k in range(n)]
        self.term_states = [state[f"noise_state_{k}"].numpy().copy() if f"noise_state_{k}" in state else None
                            for k in range(n)]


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
