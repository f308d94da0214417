"""``Run``, a run directory being written (config.json, progress.csv, TensorBoard events, a
progress bar, resumable checkpoints, all placed by ``RunDir``), and ``open_run``: what every
trainer starts and resumes with, its seeding block included."""

from __future__ import annotations

import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch

from pead.envs import AssemblyVecEnv
from pead.errors import ConfigError
from pead.learn.logs import ProgressLog, plot_rewards
from pead.learn.rundir import EXECUTION_KEYS, RunDir, RunSettings, non_default
from pead.learn.settings import RunSeeds, TrainConfig, run_seeds
from pead.learn.stages import PlateauRule, StagePlan
from pead.rollout import physics_digest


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

    def __init__(self, rundir: RunDir, settings: RunSettings, checkpoint_every: int, resume: bool = False,
                 progress_bar: bool | None = None) -> None:
        self.dir = rundir
        self.out = rundir.path
        self.every = checkpoint_every
        self.state: dict[str, Any] | None = None
        if resume and rundir.file(RunDir.CONFIG).exists():
            diff = _config_diff(rundir.settings().to_json(), settings.to_json())
            if diff:
                raise ConfigError(f"invalid config: --resume with different settings: {', '.join(diff)}")
        rundir.write_settings(settings)
        if resume and rundir.has_checkpoint():
            self.state = rundir.checkpoint()
        self.rows: list[dict[str, Any]] = list(self.state["rows"]) if self.state else []
        self._log = ProgressLog(self.out, self.rows)
        self._last_ckpt = len(self.rows)
        self._losses: dict[str, float] = {}
        self._writer = _tensorboard(self.out, purge_step=len(self.rows) + 1 if self.state else None)
        self._bar = _progress_bar(settings.train.episodes, len(self.rows), progress_bar)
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
        self.dir.save_checkpoint({**state, "rows": self.rows, "env_steps": self.steps, "complete": complete})
        self._last_ckpt = self.episodes
        if self._writer is not None:
            self._writer.flush()

    def close(self) -> None:
        self._log.close()
        if self._writer is not None:
            self._writer.close()
        if self._bar is not None:
            self._bar.close()


class RunStart(NamedTuple):
    """What ``open_run`` hands a trainer."""

    plan: StagePlan
    rule: PlateauRule
    device: str
    """The torch device."""
    run: Run
    """Its ``state`` is the checkpoint to resume from, or None."""
    env: AssemblyVecEnv
    """Taking the actions of the current stage (the checkpoint's, else the first)."""
    seeds: RunSeeds
    """The run's random streams (``run_seeds``, the one seeding block)."""


def open_run(tc: TrainConfig, algo: str, algo_cfg: Any, resume: bool) -> RunStart:
    """What every trainer starts with: checks ``tc`` (``TrainConfig.check``), then opens its
    run directory, draws its random streams and builds the vector env."""
    tc.check()
    plan, rule = tc.plan()
    # Env steps (Rust pool) and updates (torch) alternate, so each may use the cores in turn.
    torch.set_num_threads(max(1, tc.torch_threads))
    device = resolve_device(tc.device)
    rundir = RunDir.of(algo, tc, non_default(algo_cfg))
    settings = RunSettings(algo, replace(tc, out=str(rundir.path)), asdict(algo_cfg), physics_digest(tc.env_config()))
    run = Run(rundir, settings, tc.checkpoint_every, resume)
    seeds = run_seeds(tc.seed, tc.num_envs)
    k = int(run.state["stage"]) if run.state else 0
    env = AssemblyVecEnv(num_envs=tc.num_envs, config=tc.env_config(), threads=tc.threads,
                         action_mapping=plan.mapping(k))
    return RunStart(plan, rule, device, run, env, seeds)


def extend_stage(plan: StagePlan, k: int, agent: Any, env: AssemblyVecEnv, trace: Any = None) -> tuple[int, float]:
    """PEAD's extension from stage k to k+1 of agent and env (and the diagnostics trace, if
    any, whose open episodes change dimension): returns k + 1 and the seconds it took."""
    te = time.perf_counter()
    agent.extend(*plan.step_mapping(k))
    env.set_action_mapping(plan.mapping(k + 1))
    if trace is not None:
        trace.discard_open()
    return k + 1, time.perf_counter() - te


def finish_run(run: Run, env: AssemblyVecEnv, plan: StagePlan, tc: TrainConfig, title: str) -> list[dict[str, Any]]:
    """What every trainer ends with: closes the env and the run directory, draws reward.png
    (titled ``title``, e.g. "PPO", with the stages, preset and seed); returns the episode rows."""
    env.close()
    run.close()
    plot_rewards(run.rows, run.out / "reward.png", f"{title} {'→'.join(plan.names)} ({tc.preset}, seed {tc.seed})")
    return run.rows


def restore_loop(st: dict[str, Any], env: Any) -> tuple[np.ndarray, np.ndarray, float, float, int]:
    """Rebuilds the env from a checkpoint and returns the loop's (obs, episode returns,
    optimisation s, extension s, episode the current stage began at)."""
    torch.set_rng_state(st["rng"]["torch"])
    env.restore(st["env"])
    return (st["obs"].numpy(), st["ep_ret"].numpy(), float(st["opt_time_s"]), float(st["extension_time_s"]),
            int(st["stage_start"]))


def _config_diff(saved: dict[str, Any], new: dict[str, Any]) -> list[str]:
    # Where, on what and how fast a run continues may change: results do not depend on them.
    ignore = EXECUTION_KEYS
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

