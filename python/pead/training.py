"""Plumbing shared by the trainers (SB3's ``common/`` idea, flat): the stage plan that PEAD
extends through, the plateau rule, and ``Run``, the run directory being written (config.json,
progress.csv, TensorBoard events, a progress bar, resumable checkpoints)."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from pead import _native
from pead.checkpoint import load_checkpoint, save_checkpoint
from pead.errors import ConfigError
from pead.logging_utils import ProgressLog

#: Named action spaces a run can train in: F (6×l) per name. "1d" scales every gain by one
#: factor, "3d" is the paper's eq. 16, "6d" the full space. Each one's actions are a subset
#: of the next one's, so extending along 1d → 3d → 6d preserves the policy exactly.
STAGE_NAMES = ("1d", "3d", "6d")


def stage_reduction(name: str) -> np.ndarray:
    """F (6×l) of a named action space."""
    if name == "1d":
        return np.full((6, 1), 1.0 / 6.0)
    if name == "3d":
        return _native.paper_action_mapping()[0]
    if name == "6d":
        return np.eye(6)
    raise ConfigError(f"invalid config: stage `{name}` (use one of {', '.join(STAGE_NAMES)})")


def _exact(x: np.ndarray) -> np.ndarray:
    # pinv by SVD leaves ~1e-16 noise on entries that are exactly 0 or 1 in theory; snapping it
    # keeps column-copying maps exact, which a tanh actor head needs (``commutes_with_tanh``).
    r = np.round(x)
    return np.where(np.abs(x - r) < 1e-9, r, x)


@dataclass
class StagePlan:
    """Action spaces trained in turn and when to move on."""

    names: list[str]
    """Stage names, e.g. ["3d", "6d"] for PEAD."""
    extend_at: list[int] | None
    """Episode after which each extension happens (len(names) − 1 values), or None for the
    plateau rule (``plateau_reached``)."""

    @classmethod
    def parse(cls, mode: str, stages: str, extend_at: str | int) -> StagePlan:
        """``mode`` 6d / 3d / pead, or an explicit ``stages`` list such as "1d,3d,6d";
        ``extend_at`` as "150", "50,150" or "auto"."""
        if stages:
            names = [s.strip() for s in stages.split(",")]
        elif mode in ("6d", "3d"):
            names = [mode]
        elif mode == "pead":
            names = ["3d", "6d"]
        else:
            raise ValueError(f"mode must be 6d, 3d or pead, got {mode!r}")
        dims = [stage_reduction(n).shape[1] for n in names]
        if any(b <= a for a, b in zip(dims, dims[1:])):
            raise ConfigError(f"invalid config: stages must grow in dimension, got {stages!r}")
        if len(names) == 1:
            return cls(names, [])
        spec = str(extend_at).strip()
        if spec == "auto":
            return cls(names, None)
        try:
            points = [int(v) for v in spec.split(",")]
        except ValueError:
            raise ConfigError(f"invalid config: extend_at must be 'auto' or episode numbers, got {spec!r}") from None
        if len(points) != len(names) - 1 or points != sorted(points) or points[0] < 1:
            raise ConfigError(f"invalid config: extend_at needs {len(names) - 1} increasing episode numbers "
                              f"for stages {names}, got {spec!r}")
        return cls(names, points)

    def reduction(self, k: int) -> np.ndarray:
        """F_k (6×l_k)."""
        return stage_reduction(self.names[k])

    def extension(self, k: int) -> np.ndarray:
        """E_k = pinv(F_k) (l_k×6): the env applies a_k·E_k."""
        return _exact(np.linalg.pinv(self.reduction(k)))

    def step_mapping(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(f, ext) from stage k to k+1: a_k = a_{k+1}·f, a_{k+1} = a_k·ext, with ext = E_k·F_{k+1}.
        Checked to preserve the applied action: a_k·ext·E_{k+1} == a_k·E_k."""
        ext = _exact(self.extension(k) @ self.reduction(k + 1))
        if not np.allclose(ext @ self.extension(k + 1), self.extension(k), atol=1e-9):
            raise ConfigError(f"invalid config: stage {self.names[k]} is not contained in {self.names[k + 1]}")
        return _exact(np.linalg.pinv(ext)), ext

    def due(self, k: int, rows: list[dict[str, Any]], stage_start: int, rule: PlateauRule) -> bool:
        """Whether stage k (not the last) ends now, given the logged episode ``rows`` and the
        episode count at which stage k began."""
        if k >= len(self.names) - 1:
            return False
        if self.extend_at is None:
            return plateau_reached([r["reward"] for r in rows[stage_start:]], rule)
        return len(rows) >= self.extend_at[k]


@dataclass
class PlateauRule:
    """Automatic extension: the reward has plateaued when its ``window``-episode moving mean
    has not beaten its best so far by more than ``tol``·|best| for ``patience`` episodes."""

    window: int = 20
    patience: int = 30
    tol: float = 0.01


def plateau_reached(rewards: list[float], rule: PlateauRule) -> bool:
    """The plateau rule over one stage's episode rewards (pure, so a resumed run agrees)."""
    r = np.asarray(rewards, float)
    if len(r) < rule.window + rule.patience:
        return False
    means = np.convolve(r, np.ones(rule.window) / rule.window, mode="valid")
    best, since = means[0], 0
    for m in means[1:]:
        if m > best + rule.tol * abs(best):
            best, since = m, 0
        else:
            since += 1
    return since >= rule.patience


def resolve_device(name: str) -> str:
    """"auto" → cuda when available, else cpu; "cuda" without a GPU is a clear error."""
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and not torch.cuda.is_available():
        raise ConfigError("invalid config: device `cuda` but torch sees no CUDA device (use cpu or auto)")
    if name not in ("cpu", "cuda"):
        raise ConfigError(f"invalid config: device `{name}` (use cpu, cuda or auto)")
    return name


def rng_state(g: np.random.Generator) -> dict[str, Any]:
    """A numpy Generator's state as plain values (safe in a weights-only checkpoint)."""
    return dict(g.bit_generator.state)


def set_rng_state(g: np.random.Generator, state: dict[str, Any]) -> None:
    """Restores ``rng_state`` output."""
    g.bit_generator.state = state


class Run:
    """A run directory being written. With ``resume`` it reloads the last checkpoint (if any):
    ``state`` holds what the trainer saved and ``rows`` the episodes logged up to it; the
    progress.csv and TensorBoard events written after that checkpoint are dropped, so a run
    killed at any moment (SIGKILL included) continues as if it never stopped."""

    CHECKPOINT = "checkpoint.pt"

    def __init__(self, out: str | Path, config: dict[str, Any], total_episodes: int, checkpoint_every: int,
                 resume: bool = False, progress_bar: bool | None = None) -> None:
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.every = checkpoint_every
        self.state: dict[str, Any] | None = None
        cfg_path = self.out / "config.json"
        if resume and cfg_path.exists():
            saved = json.loads(cfg_path.read_text())
            diff = _config_diff(saved, config)
            if diff:
                raise ConfigError(f"invalid config: --resume with different settings: {', '.join(diff)}")
        cfg_path.write_text(json.dumps(config, indent=2))
        if resume and (self.out / self.CHECKPOINT).exists():
            self.state = load_checkpoint(self.out / self.CHECKPOINT)
        self.rows: list[dict[str, Any]] = list(self.state["rows"]) if self.state else []
        self._log = ProgressLog(self.out, self.rows)
        self._last_ckpt = len(self.rows)
        self._losses: dict[str, float] = {}
        self._writer = _tensorboard(self.out, purge_step=len(self.rows) + 1 if self.state else None)
        self._bar = _progress_bar(total_episodes, len(self.rows), progress_bar)
        self.steps = int(self.state["env_steps"]) if self.state else 0
        self._t0 = time.perf_counter() - (self.rows[-1]["wall_time_s"] if self.rows else 0.0)

    @property
    def episodes(self) -> int:
        """Episodes logged so far."""
        return len(self.rows)

    def wall_time_s(self) -> float:
        """Wall-clock seconds of training, resumed runs included."""
        return time.perf_counter() - self._t0

    def losses(self, values: dict[str, Any]) -> None:
        """Latest losses (floats or 0-d tensors); written to TensorBoard with the next episode."""
        self._losses.update(values)

    def episode(self, reward: float, info: dict[str, Any], i: int | np.integer, **extra: Any) -> None:
        """Logs env i's episode that ended this step (success and peaks read from ``info``)."""
        row = dict(episode=len(self.rows) + 1, reward=float(reward), success=bool(info["success"][i]),
                   peak_force_n=float(info["peak_force_n"][i]), peak_moment_nm=float(info["peak_moment_nm"][i]),
                   wall_time_s=self.wall_time_s(), **extra)
        self._log.log(**row)
        n = row["episode"]
        if self._writer is not None:
            for key in ("reward", "success", "peak_force_n", "peak_moment_nm", "action_dim"):
                self._writer.add_scalar(f"charts/{key}", float(row[key]), n)
            self._writer.add_scalar("charts/steps_per_s", self.steps / max(row["wall_time_s"], 1e-9), n)
            for key, v in self._losses.items():
                self._writer.add_scalar(key, float(v), n)
        if self._bar is not None:
            last = self.rows[-10:]
            self._bar.set_postfix(reward=f"{np.mean([r['reward'] for r in last]):.2f}",
                                  success=f"{np.mean([r['success'] for r in last]):.0%}", dim=row["action_dim"],
                                  steps_s=f"{self.steps / max(row['wall_time_s'], 1e-9):.0f}", refresh=False)
            self._bar.update(1)

    def checkpoint_due(self) -> bool:
        """True once ``checkpoint_every`` more episodes are logged since the last checkpoint."""
        return self.episodes // self.every > self._last_ckpt // self.every

    def checkpoint(self, state: dict[str, Any], complete: bool = False) -> None:
        """Writes the trainer's ``state`` with the logged rows, atomically."""
        save_checkpoint(self.out / self.CHECKPOINT,
                        {**state, "rows": self.rows, "env_steps": self.steps, "complete": complete})
        self._last_ckpt = self.episodes
        if self._writer is not None:
            self._writer.flush()

    def close(self) -> None:
        self._log.close()
        if self._writer is not None:
            self._writer.close()
        if self._bar is not None:
            self._bar.close()


def open_run(tc: Any, algo: str, algo_cfg: Any, resume: bool) -> tuple[StagePlan, PlateauRule, str, Run, Any]:
    """What both trainers start with: the stage plan and rule, the torch device, the ``Run``
    (its ``state`` is the checkpoint to resume from, or None) and the vector env."""
    from dataclasses import asdict

    from pead.envs import AssemblyVecEnv

    plan, rule = tc.plan()
    # Env steps (Rust pool) and updates (torch) alternate, so each may use the cores in turn.
    torch.set_num_threads(max(1, tc.torch_threads))
    device = resolve_device(tc.device)
    run = Run(tc.run_dir(algo), {"algo": algo, "train": asdict(tc), algo: asdict(algo_cfg)}, tc.episodes,
              tc.checkpoint_every, resume)
    env = AssemblyVecEnv(num_envs=tc.num_envs, config=tc.env_config(), threads=tc.threads)
    return plan, rule, device, run, env


def restore_loop(st: dict[str, Any], env: Any) -> tuple[np.ndarray, np.ndarray, float, float, int]:
    """Rebuilds the env from a checkpoint and returns the loop's (obs, episode returns,
    optimisation s, extension s, episode the current stage began at)."""
    torch.set_rng_state(st["rng"]["torch"])
    env.restore(st["env"])
    return (st["obs"].numpy(), st["ep_ret"].numpy(), float(st["opt_time_s"]), float(st["extension_time_s"]),
            int(st["stage_start"]))


def _config_diff(saved: dict[str, Any], new: dict[str, Any]) -> list[str]:
    # Where, on what and how fast a run continues may change: results do not depend on them.
    ignore = {"out", "device", "resume", "threads", "checkpoint_every"}
    diff = []
    for section in sorted(set(saved) | set(new)):
        a, b = saved.get(section), new.get(section)
        if not (isinstance(a, dict) and isinstance(b, dict)):
            if a != b:
                diff.append(f"{section} {a!r} → {b!r}")
            continue
        for k in sorted(set(a) | set(b)):
            if k not in a:  # a setting newer than the saved run: it ran with the default
                continue
            if k not in ignore and a.get(k) != b.get(k):
                diff.append(f"{section}.{k} {a.get(k)!r} → {b.get(k)!r}")
    return diff


def _tensorboard(out: Path, purge_step: int | None) -> Any:
    from torch.utils.tensorboard import SummaryWriter

    # purge_step drops events a killed run wrote after its last checkpoint.
    return SummaryWriter(str(out), purge_step=purge_step)


def _progress_bar(total: int, initial: int, enabled: bool | None) -> Any:
    from tqdm import tqdm

    # disable=None: shown on a terminal, silent in CI logs and pipes.
    return tqdm(total=total, initial=initial, unit="ep", dynamic_ncols=True,
                disable=None if enabled is None else not enabled)

