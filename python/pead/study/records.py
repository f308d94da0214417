"""Typed records the study layer passes between sweep, evaluation and report, in place of
positional tuples and re-parsed strings. A run's own record, ``RunSummary``, is the run
directory's (``pead.learn.rundir``)."""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from pead.agents import ALGOS
from pead.errors import ConfigError
from pead.learn.rundir import RunSummary, non_default
from pead.learn.settings import TrainConfig


#: Longest file-name part a task's label becomes (``Task.slug``).
SLUG_MAX = 80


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
    def profile(self) -> str:
        """The profile the hyperparameters are: "paper" when none differs from the paper's,
        "tuned" when they are exactly their learner's tuned profile as it is committed now, else
        the hyperparameters themselves (a search's trial, a noise sweep, a profile since retuned)."""
        if not self.hyper:
            return "paper"
        algo = self.hyper.split(".", 1)[0]
        try:
            tuned = non_default(ALGOS[algo].profile("tuned"))
        except (ConfigError, KeyError):
            return self.hyper
        return "tuned" if self.hyper == spell_hyper(algo, tuned) else self.hyper

    @property
    def label(self) -> str:
        """"preset", "preset+overrides", then the profile in brackets unless it is the paper's,
        for tables."""
        base = f"{self.preset}+{self.env}" if self.env else self.preset
        return f"{base} [{self.profile}]" if self.hyper else base

    @property
    def slug(self) -> str:
        """The label as a file-name part: a label that lists many hyperparameters is cut, and a
        hash of the whole label keeps it unique, so the name stays far below the file systems'
        255 bytes."""
        slug = re.sub(r"[^A-Za-z0-9.+-]+", "_", self.label)
        if len(slug) <= SLUG_MAX:
            return slug
        digest = hashlib.sha1(self.label.encode()).hexdigest()[:8]
        return f"{slug[:SLUG_MAX - 9]}_{digest}"

    def config(self) -> Any:
        """The task's ``PeadConfig``."""
        return TrainConfig(preset=self.preset, env=self.env).env_config()


class GroupKey(NamedTuple):
    """Runs that differ only in their seed."""

    algo: str
    """A key of ``pead.agents.ALGOS``."""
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


def spell_hyper(algo: str, hyper: dict[str, Any]) -> str:
    """Hyperparameters as ``Task.hyper`` spells them: sorted ``algo.key=value`` pairs."""
    return ",".join(f"{algo}.{k}={v}" for k, v in sorted(hyper.items()))


def group_of(summary: RunSummary) -> GroupKey:
    """The group a run belongs to."""
    tc = summary.train_config()
    plan, _ = tc.plan()
    stages = "pead" if plan.names == ["3d", "6d"] else "→".join(plan.names)
    return GroupKey(summary.algo, stages, str(tc.extend_at) if len(plan.names) > 1 else "",
                    Task(tc.preset, tc.env, spell_hyper(summary.algo, summary.hyper)))


@dataclass(frozen=True)
class RunRecord:
    """One run as the report reads it: its reward curve, metrics and evaluation."""

    name: str
    seed: int
    reward: np.ndarray
    """Episode rewards (progress.csv)."""
    metrics: dict[str, float]
    """``pead.study.report.run_metrics`` of the curve, plus the run's times."""
    eval: dict[str, Any]
    """``pead.study.evaluation.compare`` output on the run's held-out seeds."""


@dataclass
class Group:
    """The runs of one ``GroupKey`` (seeds of one setting), sorted by seed, with their statistics."""

    runs: list[RunRecord]
    metrics: dict[str, tuple[float, float]] = field(default_factory=dict)
    """Per metric of ``RunRecord.metrics``: (mean, std) over seeds."""
    test: dict[str, float] = field(default_factory=dict)
    """Held-out statistics pooled over every seed's test episodes, and their count ``episodes``."""

    @property
    def seeds(self) -> int:
        """Number of runs (one per seed)."""
        return len(self.runs)
