"""Networks as plain modules with named layers, so PEAD's weight surgery is easy to read.

The actor's last layer ``out`` and the critic's action-input layer ``act_in`` are the two layers
whose width is the action dimension (the paper's 32×3 and 3×32 matrices). Every network takes
the env's raw observations and scales them first (``ObsScale``), the one place that does."""

from __future__ import annotations

from typing import Callable

import torch
from torch import nn

from pead.learn.settings import OBS_SCALE


class ObsScale(nn.Module):
    """obs → obs / ``OBS_SCALE``: fixed, so it is a buffer outside the state dict (checkpoints
    and PEAD's extension never see it)."""

    scale: torch.Tensor

    def __init__(self) -> None:
        super().__init__()
        self.register_buffer("scale", torch.as_tensor(OBS_SCALE), persistent=False)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return obs / self.scale


class Actor(nn.Module):
    """s → a: two 32-unit layers, then ``out``. ``squash="tanh"`` bounds a to ±``bound``;
    ``"linear"`` leaves it to the env's clipping (exact PEAD extension for any F)."""

    def __init__(self, obs_dim: int, act_dim: int, bound: float, hidden: int = 32, squash: str = "tanh") -> None:
        super().__init__()
        self.obs_scale = ObsScale()
        self.fc1 = nn.Linear(obs_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.out = nn.Linear(hidden, act_dim)
        self.bound = bound
        self.squash = squash

    def pre_squash(self, obs: torch.Tensor) -> torch.Tensor:
        """The head's linear output z (before tanh)."""
        return self.out(torch.relu(self.fc2(torch.relu(self.fc1(self.obs_scale(obs))))))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        z = self.pre_squash(obs)
        return self.bound * torch.tanh(z) if self.squash == "tanh" else z


class Critic(nn.Module):
    """(s, a) → Q: the state and the action enter through separate layers (``obs_in``,
    ``act_in``: the paper's 3×32 action input) that are summed, then one hidden layer."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: int = 32) -> None:
        super().__init__()
        self.obs_scale = ObsScale()
        self.obs_in = nn.Linear(obs_dim, hidden)
        self.act_in = nn.Linear(act_dim, hidden, bias=False)
        self.fc2 = nn.Linear(hidden, hidden)
        self.q = nn.Linear(hidden, 1)

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        h = torch.relu(self.obs_in(self.obs_scale(obs)) + self.act_in(act))
        return self.q(torch.relu(self.fc2(h))).squeeze(-1)


def small_init_(layer: nn.Linear, bound: float) -> None:
    """Weights and bias uniform in ±``bound`` when it is > 0 (Lillicrap et al.'s 3e-3 for the
    actor's last layer): the untrained policy's action is then ≈ 0, fixed K̂ itself."""
    if bound > 0:
        with torch.no_grad():
            for p in (layer.weight, layer.bias):
                p.uniform_(-bound, bound)


def invert_gradients(g: torch.Tensor, a: torch.Tensor, bound: float) -> torch.Tensor:
    """The loss gradient ``g`` at actions ``a`` in [−bound, bound], inverted (Hausknecht & Stone
    2016, section 4.2.3): a step that would raise a (g < 0) is scaled by (bound − a)/(2 bound), one
    that would lower it by (a + bound)/(2 bound); beyond the bound the factor is negative and the
    step points back inside."""
    return g * torch.where(g < 0, bound - a, a + bound) / (2.0 * bound)


def actor_backward(loss_at: Callable[[torch.Tensor], torch.Tensor], a_pi: torch.Tensor, bound: float,
                   invert: bool, extra: torch.Tensor | None = None, box: float = 1.0) -> torch.Tensor:
    """Backpropagates an off-policy actor's loss ``loss_at(a)`` (plus ``extra``) at its actions
    ``a_pi``; with ``invert`` the loss is taken at the detached actions and its action gradient
    goes back through the actor inverted (``invert_gradients``) toward ``box`` × ``bound``.
    Returns the detached loss."""
    if not invert:
        loss = loss_at(a_pi) if extra is None else loss_at(a_pi) + extra
        loss.backward()
        return loss.detach()
    a_in = a_pi.detach()
    if box != 1.0:
        # A policy past the env's bound is applied at the bound, so the critic is read there
        # (where its data are), not extrapolated; box 1 keeps Hausknecht & Stone's own rule.
        a_in = a_in.clamp(-bound, bound)
    a_in.requires_grad_(True)
    loss = loss_at(a_in)
    (g,) = torch.autograd.grad(loss, a_in)
    # The surrogate's gradient is Jᵀ·(inverted g), plus ``extra``'s own, uninverted.
    surrogate = (a_pi * invert_gradients(g, a_pi.detach(), box * bound)).sum()
    (surrogate if extra is None else surrogate + extra).backward()
    return loss.detach() if extra is None else (loss + extra).detach()
