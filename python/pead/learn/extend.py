"""PEAD: extend networks, replay buffer and noise from a reduced action space (dim l) to a full
one (dim m) so that policy and values are preserved (paper eq. 15, 18, 19).

Conventions: a reduction F is m×l and maps full actions to reduced ones, a_rd = a·F; the
extension E = pinv(F) (l×m) maps back, a = a_rd·E. torch's ``nn.Linear`` stores W as
(out, in), the transpose of the paper's row-vector W, so the paper's W·pinv(F) → W (actor
output) is ``weight ← Eᵀ·weight`` and F·W → W (critic action input) is ``weight ← weight·Fᵀ``.

After extension, for every state s and reduced action a_rd:
    actor_new(s) = actor_old(s)·E            (exact; see ``commutes_with_tanh`` for tanh heads)
    critic_new(s, a_rd·E) = critic_old(s, a_rd), and critic_new(s, a) = critic_old(s, a·F).
"""

from __future__ import annotations

import copy
from typing import Any, Callable, Sequence, cast

import numpy as np
import torch
from torch import nn


def commutes_with_tanh(ext: np.ndarray) -> bool:
    """True when E only copies reduced actions into full slots (each full action takes exactly
    one reduced action with weight 1), so tanh(z·E) = tanh(z)·E and a tanh head extends exactly.
    The paper's F has this property; for a general F use a linear actor head (env clipping)."""
    e = np.asarray(ext)
    return bool(np.all(np.isin(e, (0.0, 1.0))) and np.all(e.sum(axis=0) == 1.0))


def _t(x: np.ndarray, like: torch.Tensor) -> torch.Tensor:
    return torch.as_tensor(np.asarray(x), dtype=like.dtype, device=like.device)


@torch.no_grad()
def extend_output_layer(layer: nn.Linear, ext: np.ndarray) -> nn.Linear:
    """A new (hidden → m) layer whose output is the old (hidden → l) output times E (eq. 18)."""
    e = _t(ext, layer.weight)  # l×m
    new = nn.Linear(layer.in_features, e.shape[1], bias=layer.bias is not None).to(layer.weight)
    new.weight.copy_(e.T @ layer.weight)
    if layer.bias is not None:
        new.bias.copy_(layer.bias @ e)
    return new


@torch.no_grad()
def extend_input_layer(layer: nn.Linear, f: np.ndarray) -> nn.Linear:
    """A new (m → hidden) layer that sees a full action a as the old one saw a·F (eq. 19)."""
    fm = _t(f, layer.weight)  # m×l
    new = nn.Linear(fm.shape[0], layer.out_features, bias=layer.bias is not None).to(layer.weight)
    new.weight.copy_(layer.weight @ fm.T)
    if layer.bias is not None:
        new.bias.copy_(layer.bias)
    return new


def extend_actor(actor: nn.Module, ext: np.ndarray, residual: bool = False) -> None:
    """Replaces ``actor.out`` in place: by eq. 18's (hidden → m) layer, or with ``residual`` by
    a ``ResidualHead`` over the old head. A tanh head must satisfy ``commutes_with_tanh``."""
    if getattr(actor, "squash", "linear") == "tanh" and not commutes_with_tanh(ext):
        raise ValueError("a tanh actor head extends exactly only for a column-copying pinv(F); use squash='linear'")
    if residual or isinstance(actor.out, ResidualHead):
        actor.out = ResidualHead(cast(nn.Module, actor.out), ext)
    else:
        actor.out = extend_output_layer(cast(nn.Linear, actor.out), ext)


class ResidualHead(nn.Module):
    """An actor head after a residual extension (beyond the paper): a = old(h)·E + new(h)·P_out,
    the old head kept whole and a new (hidden → m) head whose output is projected outside the
    old space (``outside_projection``), zero at the extension, so the policy is eq. 18's,
    exactly. Eq. 18 copies an old row into each of its slots, and Adam then steps every slot
    on its own: where the critic pulls the slots apart (outside the old space), their steps
    cancel along the tied direction that the old row learned. Here the old head gets the whole
    gradient along the old space and learns as it did in the reduced space."""

    e: torch.Tensor
    p_out: torch.Tensor

    def __init__(self, old: nn.Module, ext: np.ndarray) -> None:
        super().__init__()
        w = cast(torch.Tensor, old.weight)
        self.old = old
        self.register_buffer("e", _t(ext, w))
        self.register_buffer("p_out", _t(outside_projection(ext), w))
        self.new = nn.Linear(w.shape[1], self.e.shape[1]).to(w)
        with torch.no_grad():
            self.new.weight.zero_()
            self.new.bias.zero_()

    @property
    def weight(self) -> torch.Tensor:
        """The old head's weight (callers read its dtype and device)."""
        return cast(torch.Tensor, self.old.weight)

    @property
    def out_features(self) -> int:
        return int(self.e.shape[1])

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return self.old(h) @ self.e + self.new(h) @ self.p_out

    @classmethod
    def from_state(cls, state: dict, prefix: str, hidden: int) -> nn.Module:
        """An actor head of the shapes in a saved ``state`` (its keys under ``prefix``): residual
        heads nest, one per extension, over the first stage's plain layer."""
        if prefix + "e" not in state:
            w = state[prefix + "weight"]
            return nn.Linear(hidden, w.shape[0], bias=prefix + "bias" in state).to(w)
        return cls(cls.from_state(state, prefix + "old.", hidden), state[prefix + "e"].cpu().numpy())


def extend_critic(critic: nn.Module, f: np.ndarray, split: bool = False) -> None:
    """Replaces ``critic.act_in`` in place: by eq. 19's (m → hidden) layer, or with ``split`` by
    a ``SplitActionInput`` that reads the old coordinates and those outside the old space."""
    layer = cast(nn.Module, critic.act_in)
    if split or isinstance(layer, SplitActionInput):
        critic.act_in = SplitActionInput.extended(layer, f)
    else:
        critic.act_in = extend_input_layer(cast(nn.Linear, layer), f)


class SplitActionInput(nn.Module):
    """A critic's action input after a split extension (beyond the paper): a full action a
    enters as [a·T_old, a·P_out], the coordinates of every earlier space and the part outside
    the last one (``outside_projection``), through one bias-free layer whose columns for the old
    coordinates are the old layer's and whose new columns start at zero. The function is eq.
    19's, exactly; what differs is how it learns. Eq. 19 divides an old column among the slots
    it was copied into (a third each for α, β, γ), which Adam then moves at full step size, three
    times faster relative to their size than before; here the old directions keep their columns
    and learn as they did in the reduced space."""

    t: torch.Tensor

    def __init__(self, t: torch.Tensor, weight: torch.Tensor) -> None:
        super().__init__()
        self.register_buffer("t", t)
        self.lin = nn.Linear(t.shape[1], weight.shape[0], bias=False).to(weight)
        with torch.no_grad():
            self.lin.weight.copy_(weight)

    def forward(self, act: torch.Tensor) -> torch.Tensor:
        return self.lin(act @ self.t)

    @classmethod
    def extended(cls, layer: nn.Module, f: np.ndarray) -> "SplitActionInput":
        """The split input of the next space from ``layer`` (a plain ``nn.Linear`` or a split
        input) and that step's F (m×l)."""
        if isinstance(layer, SplitActionInput):
            t_old, w_old = layer.t, layer.lin.weight
        else:
            lin = cast(nn.Linear, layer)
            t_old = torch.eye(lin.in_features, dtype=lin.weight.dtype, device=lin.weight.device)
            w_old = lin.weight
        fm = _t(f, w_old)
        p_out = _t(outside_projection(np.asarray(f, float).T), w_old)  # rowspace(pinv F) = colspace(F)
        t = torch.cat([fm @ t_old, p_out], dim=1).detach()
        w = torch.cat([w_old.detach(), torch.zeros(w_old.shape[0], p_out.shape[1]).to(w_old)], dim=1)
        return cls(t, w)

    @classmethod
    def from_state(cls, state: dict, prefix: str) -> "SplitActionInput":
        """An empty split input of the shapes in a saved ``state`` (its keys under ``prefix``)."""
        return cls(state[prefix + "t"].clone(), torch.zeros_like(state[prefix + "lin.weight"]))


def extend_gaussian_noise(mean: np.ndarray, std: np.ndarray, ext: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian exploration noise N(μ, diag σ²) in the reduced space, mapped: the mean exactly
    (μ·E) and each full component's std as that of a_rd·E for independent components,
    sqrt(σ²·E²). For the paper's F this copies μ and σ into the slots."""
    e = np.asarray(ext)
    return np.asarray(mean) @ e, np.sqrt(np.asarray(std) ** 2 @ (e**2))


def adam_moments(old_opt: torch.optim.Adam, old_params: Sequence[torch.Tensor], new_opt: torch.optim.Adam,
                 ext: np.ndarray) -> None:
    """Carries Adam's state across an extension instead of restarting it. ``old_params`` are
    the optimizer's parameters before the extension, in the order of ``new_opt``'s.

    Why: a fresh Adam's first steps are lr·sign(g) for every weight at once (its bias-corrected
    m/√v is ±1), a coherent jump of the whole network exactly when the critic has seen nothing
    of the new directions. A carried v keeps the steps at the size training had settled to.

    A parameter of unchanged shape keeps its state. An extended one gets the image of its
    moments under the copy that E makes (``commutes_with_tanh``; anything else keeps the fresh
    state): an actor output row copied from reduced action j into k_j slots sees, on tied data,
    a gradient g_j / k_j, so m/k_j and v/k_j²; a critic action column sees the same gradient as
    the column it was copied from (a_i = a_rd,j on tied data), so m and v are copied."""
    e = np.asarray(ext)
    src = e.argmax(axis=0)  # the reduced action each full slot copies
    copies = e.sum(axis=1)[src]
    new_params = [p for g in new_opt.param_groups for p in g["params"]]
    if len(new_params) != len(old_params) or not commutes_with_tanh(e):
        return
    for old, new in zip(old_params, new_params):
        state = old_opt.state.get(old)
        if not state:
            continue
        moved: dict[str, torch.Tensor] = {}
        for key, value in state.items():
            if key == "step" or value.shape == new.shape:
                moved[key] = value.clone()
                continue
            power = 2 if key == "exp_avg_sq" else 1
            idx = torch.as_tensor(src, device=value.device)
            if value.shape[0] != new.shape[0]:  # output rows (weight (l, h) or bias (l,))
                scale = _t(copies.astype(float) ** -power, value).reshape(-1, *([1] * (value.dim() - 1)))
                moved[key] = value.index_select(0, idx) * scale
            elif value.dim() == 2 and value.shape[1] != new.shape[1]:  # action input columns
                moved[key] = value.index_select(1, idx)
            else:
                break
        else:
            new_opt.state[new] = moved


ANCHOR_SPACES = ("all", "outside")


def outside_projection(ext: np.ndarray) -> np.ndarray:
    """The m×m orthogonal projection of full actions (row vectors, d ↦ d·P) onto the
    directions that the old space cannot express: the complement of E's row space, where every
    action of the old space lies (a = a_rd·E). For the paper's F these are a_x − a_y and the
    two splits of α, β, γ that keep their mean."""
    e = np.asarray(ext, dtype=float)
    return np.eye(e.shape[1]) - np.linalg.pinv(e) @ e


class Anchor:
    """A trust region toward the policy of the last extension (``anchor`` of DDPG, TD3 and SAC,
    whose mean action it holds; beyond the paper). Outside the old space the critic has seen
    only exploration noise, so its action gradient there is extrapolation; an actor that follows
    it runs to the box's corners. The penalty is ``weight`` times the batch's mean |Q| times the
    mean squared distance to the anchor's action, so that the weight does not depend on the
    reward's scale (TD3+BC's normalisation, Fujimoto & Gu 2021: weight 0.4 is their α = 2.5)."""

    def __init__(self, weight: float,
                 act: Callable[[Any, torch.Tensor], torch.Tensor] = lambda m, obs: m(obs),
                 space: str = "all") -> None:
        """``act(actor, obs)``: the actor's deterministic action (a stochastic actor's mean).
        ``space``: "all" holds every direction of the action; "outside" only the directions
        the old space cannot express (``outside_projection``), where the critic extrapolates,
        and leaves the actor free along the old space, where the critic has data."""
        if space not in ANCHOR_SPACES:
            raise ValueError(f"anchor space {space!r}: use one of {', '.join(ANCHOR_SPACES)}")
        self.weight, self.act, self.space = weight, act, space
        self.policy: nn.Module | None = None
        self.proj: torch.Tensor | None = None

    def reset(self, actor: nn.Module, ext: np.ndarray) -> None:
        """At an extension by ``ext``: the extended (exact) actor becomes the anchor, if the
        weight is on."""
        if self.weight > 0:
            self.policy = copy.deepcopy(actor).requires_grad_(False)
            if self.space == "outside":
                self.proj = torch.as_tensor(outside_projection(ext), dtype=torch.float32)

    def penalty(self, obs: torch.Tensor, a_pi: torch.Tensor, q: torch.Tensor) -> torch.Tensor | float:
        """What the actor's loss adds for actions ``a_pi`` of value ``q`` (0 before an extension)."""
        if self.policy is None:
            return 0.0
        with torch.no_grad():
            a_0 = self.act(self.policy, obs)
        d = a_pi - a_0 if self.proj is None else (a_pi - a_0) @ self.proj.to(a_pi.device)
        return self.weight * q.abs().mean().detach() * d.pow(2).mean()

    @torch.no_grad()
    def action(self, obs: torch.Tensor) -> torch.Tensor:
        """The anchored policy's action (there must be one)."""
        assert self.policy is not None
        return self.act(self.policy, obs)

    def state_dict(self) -> dict[str, Any]:
        """The anchor's weights under "anchor" and an outside anchor's projection under "anchor_proj",
        for the agent's checkpoint (empty without one)."""
        if self.policy is None:
            return {}
        return {"anchor": self.policy.state_dict(), **({"anchor_proj": self.proj} if self.proj is not None else {})}

    def load_state_dict(self, state: dict, actor: nn.Module) -> None:
        """Restores the anchor from an agent's ``state``, shaped as ``actor``."""
        if "anchor" in state:
            self.policy = self.policy or copy.deepcopy(actor).requires_grad_(False)
            self.policy.load_state_dict(state["anchor"])
            self.proj = state.get("anchor_proj")
