"""Tiny training runs shared by the trainer, run and evaluation tests (seconds each)."""

import csv
from typing import Any, Callable

import pytest

from pead.agents.ddpg import DDPGConfig
from pead.learn.run import Run
from pead.learn.rundir import RunDir
from pead.learn.settings import TrainConfig

#: DDPG that learns from the first episode on small batches.
FAST = DDPGConfig(learning_starts_episode=1, batch_size=16)
#: progress.csv columns that must match bit for bit between two runs.
KEYS = ("episode", "reward", "success", "peak_force_n", "peak_moment_nm", "action_dim")


def tiny(tmp_path, **kw) -> TrainConfig:
    """Six episodes on two envs, extended at episode 3, into ``tmp_path``."""
    return TrainConfig(**{"episodes": 6, "extend_at": "3", "num_envs": 2, "threads": 1, "out": str(tmp_path), **kw})


def progress_rows(out) -> list[tuple[str, ...]]:
    """The ``KEYS`` columns of a run's progress.csv, as written."""
    with open(out / "progress.csv") as fh:
        return [tuple(r[k] for k in KEYS) for r in csv.DictReader(fh)]


def resume_is_bit_identical(tmp_path: Any, monkeypatch: pytest.MonkeyPatch, train: Callable, cfg: Any,
                            episodes: int = 10, extend_at: str = "3", checkpoint_every: int = 2, cut: int = 5) -> None:
    """A PEAD run stopped right after a checkpoint past its extension (at ``cut`` or more
    episodes), then resumed, logs the same rows as an uninterrupted one, bit for bit: every
    trainer's checkpoint must carry all of its state."""
    kw = dict(mode="pead", episodes=episodes, extend_at=extend_at, num_envs=2, threads=1,
              checkpoint_every=checkpoint_every)
    ref = train(tiny(tmp_path / "ref", **kw), cfg)
    real = Run.checkpoint

    def killed_after_a_checkpoint(self: Run, state: dict, complete: bool = False) -> None:
        real(self, state, complete)
        if self.episodes >= cut:
            raise KeyboardInterrupt

    monkeypatch.setattr(Run, "checkpoint", killed_after_a_checkpoint)
    with pytest.raises(KeyboardInterrupt):
        train(tiny(tmp_path / "cut", **kw), cfg)
    monkeypatch.undo()
    state = RunDir(tmp_path / "cut").checkpoint()
    assert state["stage"] == 1 and cut <= len(state["rows"]) < episodes, "stopped past the extension, before the end"
    full = train(tiny(tmp_path / "cut", **kw), cfg, resume=True)
    assert [tuple(r[k] for k in KEYS) for r in full] == [tuple(r[k] for k in KEYS) for r in ref]
    assert progress_rows(tmp_path / "cut") == progress_rows(tmp_path / "ref")
