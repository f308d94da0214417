"""Typed records the study layer passes between sweep, evaluation and report, in place of
positional tuples and re-parsed strings."""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field
from typing import Any, NamedTuple

from pead.learn.settings import TrainConfig


class Task(NamedTuple):
    """What a run was trained on: a preset, its env overrides and the algorithm's non-default
    hyperparameters. Groups are compared within one task, so runs that differ in any of the
    three are never pooled as seeds of one group."""

    preset: str
    """Task preset, e.g. "paper"."""
    env: str = ""
    """Env config overrides (``TrainConfig.env``), "" for none."""
    hyper: str = ""
    """Non-default hyperparameters as sorted ``algo.key=value`` pairs, "" for the defaults."""

    @property
    def label(self) -> str:
        """"preset", "preset+overrides", then any hyperparameters in brackets, for tables."""
        base = f"{self.preset}+{self.env}" if self.env else self.preset
        return f"{base} [{self.hyper}]" if self.hyper else base

    @property
    def slug(self) -> str:
        """The label as a file-name part."""
        return re.sub(r"[^A-Za-z0-9.+-]+", "_", self.label)

    def config(self) -> Any:
        """The task's ``PeadConfig``."""
        return TrainConfig(preset=self.preset, env=self.env).env_config()


class GroupKey(NamedTuple):
    """Runs that differ only in their seed."""

    algo: str
    """"ddpg" or "ppo"."""
    stages: str
    """"3d", "6d", "pead" (3d → 6d) or a custom chain such as "1d→3d→6d"."""
    extend_at: str
    """Extension point(s) as given, "" for a single stage."""
    task: Task
    """Preset and env overrides."""

    @property
    def label(self) -> str:
        """Stages with the extension point, e.g. "pead @150"."""
        return f"{self.stages} @{self.extend_at}" if self.extend_at else self.stages

    @property
    def first_extension(self) -> float:
        """Episode of the first extension (sort key); inf for "auto" or none."""
        try:
            return float(self.extend_at.split(",")[0])
        except ValueError:
            return float("inf")


@dataclass
class RunSummary:
    """One finished sweep run (its summary.json)."""

    name: str
    algo: str
    train: dict[str, Any]
    """``TrainConfig`` fields of the run."""
    hyper: dict[str, Any] = field(default_factory=dict)
    """Hyperparameters that differ from the algorithm's defaults."""
    episodes: int = 0
    final_reward: float = float("nan")
    """Mean episode reward over the last 10 % of episodes."""
    wall_time_s: float = 0.0
    opt_time_s: float = 0.0
    extension_time_s: float = 0.0
    eval: dict[str, Any] = field(default_factory=dict)
    """``pead.study.evaluation.compare`` output on the run's held-out seeds."""

    def train_config(self) -> TrainConfig:
        """The run's settings."""
        return TrainConfig(**{k: v for k, v in self.train.items() if k != "out"})

    def group(self) -> GroupKey:
        """The group this run belongs to."""
        tc = self.train_config()
        plan, _ = tc.plan()
        stages = "pead" if plan.names == ["3d", "6d"] else "→".join(plan.names)
        hyper = ",".join(f"{self.algo}.{k}={v}" for k, v in sorted(self.hyper.items()))
        return GroupKey(self.algo, stages, str(tc.extend_at) if len(plan.names) > 1 else "", Task(tc.preset, tc.env, hyper))

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunSummary:
        """From ``to_dict`` output (summary.json)."""
        return cls(**{k: d[k] for k in cls.__dataclass_fields__ if k in d})
