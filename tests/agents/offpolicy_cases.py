"""What the TD3 and SAC tests share: the extension chains and their random inputs, tiny CLI
runs of a learner with fast hyperparameters, and the kill-and-resume comparison."""

import csv
import functools
import json
from dataclasses import make_dataclass, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
import torch

from pead import agents
from pead.cli import main
from pead.learn import twinq
from pead.learn.stages import StagePlan
from pead.learn.twinq import TwinQ

from tiny_runs import tiny

OBS = 12
#: Stage chains whose extensions must be exact: the paper's 3d → 6d, and 1d → 3d → 6d.
CHAINS = {"paper": "3d,6d", "1d-3d-6d": "1d,3d,6d"}
#: Hyperparameters that make a tiny run learn from its first episode, quickly.
FAST = dict(hidden=32, batch_size=16, learning_starts_episode=1)


class Chain:
    """A stage chain's step mappings and its end-to-end F (6×l) and E (l×6)."""

    def __init__(self, stages: str) -> None:
        plan = StagePlan.parse("pead", stages, ",".join(str(i + 1) for i in range(stages.count(","))))
        self.dim = plan.mapping(0).dim
        self.steps = [plan.step_mapping(k) for k in range(len(plan.names) - 1)]
        self.f, self.ext = np.eye(self.dim), np.eye(self.dim)
        for f, ext in self.steps:
            self.f, self.ext = f @ self.f, self.ext @ ext


def random_inputs(dim: int, n: int = 256) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """float64 states at the observations' scales, reduced actions and full actions in ±0.8."""
    rng = np.random.default_rng(0)
    s = torch.as_tensor(rng.normal(size=(n, OBS)) * [1, 1, 10, 0.01, 0.01, 0.01, 20, 20, 20, 1, 1, 1])
    return s, torch.as_tensor(rng.uniform(-0.8, 0.8, (n, dim))), torch.as_tensor(rng.uniform(-0.8, 0.8, (n, 6)))


def perturb(*nets: torch.nn.Module) -> None:
    """Moves every parameter a little, so targets differ from the online networks as after training."""
    with torch.no_grad():
        for net in nets:
            for p in net.parameters():
                p.add_(0.1 * torch.randn_like(p))


def fill_buffer(agent: Any, dim: int, n: int = 100) -> np.ndarray:
    """Stores n random transitions and returns their actions."""
    acts = np.random.default_rng(1).uniform(-0.8, 0.8, (n, dim)).astype(np.float32)
    agent.buffer.add(np.random.default_rng(2).normal(size=(n, OBS)), acts, np.zeros(n), np.zeros((n, OBS)), np.zeros(n))
    return acts


def assert_critics_extended(before: TwinQ, after: TwinQ, chain: Chain) -> None:
    """Each of the four critics now gives Q_old(s, a_rd) at a_rd·E and Q_old(s, a·F) at any full
    a (1e-6)."""
    s, a_rd, a6 = random_inputs(chain.dim)
    e, f = torch.as_tensor(chain.ext), torch.as_tensor(chain.f)
    for name in twinq.NAMES:
        old, new = getattr(before, name), getattr(after, name)
        with torch.no_grad():
            torch.testing.assert_close(new(s, a_rd @ e), old(s, a_rd), atol=1e-6, rtol=0)
            torch.testing.assert_close(new(s, a6), old(s, a6 @ f), atol=1e-6, rtol=0)


def float64(test: Callable) -> Callable:
    """Runs ``test`` with float64 networks, so 1e-6 is a statement about the surgery, not rounding."""
    @functools.wraps(test)
    def run(*args: Any, **kw: Any) -> None:
        torch.set_default_dtype(torch.float64)
        try:
            test(*args, **kw)
        finally:
            torch.set_default_dtype(torch.float32)
    return run


def fast_cli(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    """Makes ``pead train --algo NAME`` use ``FAST`` hyperparameters (the CLI takes the defaults)."""
    algo = agents.ALGOS[name]
    fast = make_dataclass(f"Fast{algo.config_cls.__name__}", [(k, type(v), v) for k, v in FAST.items()],
                          bases=(algo.config_cls,))
    monkeypatch.setitem(agents.ALGOS, name, replace(algo, config_cls=fast))


def trains_through_the_cli(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, name: str, mode: str,
                           dims: list[int]) -> None:
    """``pead train --algo NAME`` (``FAST``) trains 4 episodes in ``mode``, logging ``dims``, a
    reward curve and TensorBoard events; of a PEAD run, ``pead eval`` reads the 6-D checkpoint."""
    fast_cli(monkeypatch, name)
    out = tmp_path / "run"
    assert main(["train", "--algo", name, "--mode", mode, "--episodes", "4", "--extend-at", "2", "--num-envs", "2",
                 "--threads", "1", "--out", str(out)]) == 0
    with open(out / "progress.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["action_dim"]) for r in rows] == dims
    assert all(np.isfinite(float(r["reward"])) for r in rows) and float(rows[-1]["opt_time_s"]) > 0
    saved = json.loads((out / "config.json").read_text())
    assert saved["algo"] == name and saved[name]["hidden"] == FAST["hidden"]
    assert (out / "reward.png").exists() and list(out.glob("events.out.tfevents.*"))
    if mode == "pead":
        assert main(["eval", str(out), "--episodes", "2"]) == 0
        held = json.loads((out / "eval.json").read_text())["held_out"]
        assert set(held) == {"trained", "fixed_k_hat", "untrained"}
