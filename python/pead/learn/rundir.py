"""``RunDir``: the one reader and writer of a run directory, and the one run-name scheme.

A run directory holds ``config.json`` (``RunSettings``: algorithm, ``TrainConfig``, the
algorithm's hyperparameters, profile), ``progress.csv`` (one row per episode, written by
``pead.learn.logs.ProgressLog``), ``checkpoint.pt`` (``pead.learn.checkpoint``) and, once a sweep
has trained and tested it, ``summary.json`` (``RunSummary``). Every other module reads them
through here. A finished run's *compact* copy (``RunDir.compact_to``) keeps the settings, the
summary and the progress columns a report reads, small enough to commit. A missing, unreadable or corrupt file is a ``ConfigError`` naming the file.
torch loads only when a checkpoint is read or written."""

from __future__ import annotations

import csv
import hashlib
import json
import os
import pickle
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from pead._native import ActionMapping
from pead.errors import ConfigError
from pead.learn.checkpoint import load_checkpoint, save_checkpoint
from pead.learn.settings import TrainConfig

#: Settings that cannot change a run's results (determinism): kept out of its name, and free
#: to change when it resumes.
EXECUTION_KEYS = frozenset({"out", "threads", "checkpoint_every", "device"})
#: Settings that the readable part of a run name spells out.
_NAMED_KEYS = frozenset({"mode", "stages", "extend_at", "preset", "seed"})


def final_reward(rewards: Any) -> float:
    """Mean episode reward over the last 10 % of episodes (at least one): a run's final reward."""
    r = np.asarray(rewards, float)
    return float(r[-max(1, len(r) // 10):].mean())


def non_default(config: Any) -> dict[str, Any]:
    """The fields of a hyperparameter dataclass that differ from their defaults."""
    return {f.name: getattr(config, f.name) for f in fields(config) if getattr(config, f.name) != f.default}


def run_name(algo: str, train: TrainConfig, hyper: dict[str, Any] | None = None) -> str:
    """The one name scheme, readable and stable: algo, stages, extension point, preset, seed,
    then a short hash of every other non-default setting and hyperparameter (``hyper``), e.g.
    ``ddpg-3d-6d-x150-paper-s0``. Execution settings (``EXECUTION_KEYS``) never enter it."""
    plan, _ = train.plan()
    parts = [algo, "-".join(plan.names)]
    if len(plan.names) > 1:
        parts.append("x" + str(train.extend_at).replace(",", "_"))
    parts += [train.preset, f"s{train.seed}"]
    defaults = asdict(TrainConfig())
    rest = {k: v for k, v in asdict(train).items() if k not in _NAMED_KEYS | EXECUTION_KEYS and v != defaults[k]}
    rest.update({f"{algo}.{k}": v for k, v in (hyper or {}).items()})
    if rest:
        parts.append(hashlib.sha1(json.dumps(rest, sort_keys=True).encode()).hexdigest()[:6])
    return "-".join(parts)


@dataclass(frozen=True)
class RunSettings:
    """What a run was started with (its config.json)."""

    algo: str
    """Learner name, a key of ``pead.agents.ALGOS``."""
    train: TrainConfig
    """The run's settings."""
    algo_config: dict[str, Any]
    """Every field of the algorithm's hyperparameter dataclass (``pead.agents.ALGOS[algo].config``
    turns it back into one)."""
    physics: str = ""
    """``pead.rollout.physics_digest`` of the run's env config when it started ("" in runs
    from before it was recorded): a run is only the same run on the same physics."""

    @property
    def profile(self) -> str:
        """Name of the hyperparameter profile the run started from (``TrainConfig.profile``)."""
        return self.train.profile

    def same_run(self, other: RunSettings) -> bool:
        """Whether both would train the same run: equal but for execution settings
        (``EXECUTION_KEYS``), hyperparameters compared as config.json holds them, on the same
        physics (a run that recorded none matches none)."""
        def key(s: RunSettings) -> Any:
            train = {k: v for k, v in asdict(s.train).items() if k not in EXECUTION_KEYS}
            return s.algo, train, json.loads(json.dumps(s.algo_config))  # tuples read back as lists
        return key(self) == key(other) and self.physics == other.physics != ""

    def with_added_defaults(self, defaults: dict[str, Any]) -> RunSettings:
        """These settings with every hyperparameter that config.json lacks set to its value in
        ``defaults``: one added since the run was made. pead's rule for a new hyperparameter is
        a default that trains as before, so the run is the same run at that default."""
        added = {k: v for k, v in defaults.items() if k not in self.algo_config}
        return replace(self, algo_config={**self.algo_config, **added}) if added else self

    def to_json(self) -> dict[str, Any]:
        """config.json's form: {"algo", "profile", "physics", "train", ALGO: hyperparameters}."""
        return {"algo": self.algo, "profile": self.profile, "physics": self.physics, "train": asdict(self.train),
                self.algo: self.algo_config}

    @classmethod
    def parse(cls, text: str, where: str = "config.json") -> RunSettings:
        """From config.json's text (a run in remote storage); corrupt JSON is a ``ConfigError``."""
        try:
            return cls.from_json(json.loads(text), where)
        except json.JSONDecodeError as e:
            raise ConfigError(f"{where}: corrupt JSON ({e})") from None

    @classmethod
    def from_json(cls, d: Any, where: str = "config.json") -> RunSettings:
        """From ``to_json`` output; a missing part or unknown setting is a ``ConfigError`` naming ``where``."""
        try:
            algo = str(d.get("algo", "ddpg"))
            # Files from before TrainConfig carried the profile kept it at the top only.
            train = {"profile": str(d.get("profile", "paper")), **d["train"]}
            return cls(algo, TrainConfig(**train), dict(d.get(algo, {})), str(d.get("physics", "")))
        except (AttributeError, KeyError, TypeError, ValueError) as e:
            raise ConfigError(f"{where}: not a pead run config ({type(e).__name__}: {e})") from None


@dataclass
class RunSummary:
    """One trained and tested run (its summary.json)."""

    name: str
    algo: str
    train: dict[str, Any]
    """``TrainConfig`` fields of the run."""
    hyper: dict[str, Any] = field(default_factory=dict)
    """Hyperparameters that differ from the algorithm's defaults."""
    episodes: int = 0
    final_reward: float = float("nan")
    """``final_reward`` of the run's episodes."""
    wall_time_s: float = 0.0
    opt_time_s: float = 0.0
    extension_time_s: float = 0.0
    eval: dict[str, Any] = field(default_factory=dict)
    """``pead.study.evaluation.compare`` output on the run's held-out seeds."""

    def train_config(self) -> TrainConfig:
        """The run's settings."""
        return TrainConfig(**{k: v for k, v in self.train.items() if k != "out"})

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunSummary:
        """From ``to_dict`` output (summary.json)."""
        return cls(**{k: d[k] for k in cls.__dataclass_fields__ if k in d})


class RunDir:
    """A run directory: where each part lives, and the one reader and writer of each."""

    CONFIG, PROGRESS, CHECKPOINT, SUMMARY = "config.json", "progress.csv", "checkpoint.pt", "summary.json"
    #: 2: observations and replay buffers hold raw env observations (the networks scale them).
    FORMAT = 2

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    @classmethod
    def of(cls, algo: str, train: TrainConfig, hyper: dict[str, Any] | None = None) -> RunDir:
        """The run's ``out``, or runs/``run_name``."""
        return cls(train.out or Path("runs") / run_name(algo, train, hyper))

    def __str__(self) -> str:
        return str(self.path)

    def file(self, name: str) -> Path:
        """A file of the run by name, e.g. ``file(RunDir.PROGRESS)``."""
        return self.path / name

    def _read(self, name: str) -> str:
        path = self.file(name)
        if not path.is_file():
            what = "not a run directory" if name == self.CONFIG else "the run has none"
            raise ConfigError(f"{path}: no such file ({what})")
        try:
            return path.read_text()
        except (OSError, UnicodeDecodeError) as e:
            raise ConfigError(f"{path}: unreadable ({e})") from None

    def _json(self, name: str) -> Any:
        try:
            return json.loads(self._read(name))
        except json.JSONDecodeError as e:
            raise ConfigError(f"{self.file(name)}: corrupt JSON ({e})") from None

    def _write_json(self, name: str, value: Any) -> None:
        # Atomic: a reader never sees half a file, and a killed writer leaves the old one.
        self.path.mkdir(parents=True, exist_ok=True)
        tmp = self.file(name + ".tmp")
        tmp.write_text(json.dumps(value, indent=2))
        os.replace(tmp, self.file(name))

    def settings(self) -> RunSettings:
        """config.json: the one place it is parsed."""
        return RunSettings.from_json(self._json(self.CONFIG), str(self.file(self.CONFIG)))

    def physics(self) -> str:
        """The physics the run recorded (``RunSettings.physics``), "" if it recorded none or has
        no config.json (a report's synthetic or mirrored runs)."""
        return self.settings().physics if self.file(self.CONFIG).is_file() else ""

    def write_settings(self, settings: RunSettings) -> None:
        """Writes config.json."""
        self._write_json(self.CONFIG, settings.to_json())

    def progress(self) -> dict[str, np.ndarray]:
        """progress.csv as one array per column (booleans as 0/1)."""
        text = self._read(self.PROGRESS)
        try:
            rows = list(csv.DictReader(text.splitlines()))
            # A blank cell (a diagnostic not measured that episode) reads as NaN.
            return {k: np.array([float(r[k] == "True") if r[k] in ("True", "False") else
                                 float(r[k]) if r[k] != "" else np.nan for r in rows])
                    for k in (rows[0] if rows else [])}
        except (TypeError, ValueError) as e:
            raise ConfigError(f"{self.file(self.PROGRESS)}: corrupt ({e})") from None

    def has_checkpoint(self) -> bool:
        """Whether a checkpoint was written."""
        return self.file(self.CHECKPOINT).is_file()

    def checkpoint(self) -> dict[str, Any]:
        """The last checkpoint (tensors and plain values). A truncated, foreign or older-format
        file is a ``ConfigError`` naming it; one holding code is refused, never run."""
        path = self.file(self.CHECKPOINT)
        if not path.is_file():
            raise ConfigError(f"{path}: no such file (the run wrote no checkpoint yet)")
        try:
            state = load_checkpoint(path)
        except (OSError, EOFError, RuntimeError, ValueError, pickle.UnpicklingError) as e:
            # torch's first sentence says what broke; the rest is advice for its own users.
            first = str(e).strip().split(". ")[0] if str(e).strip() else type(e).__name__
            raise ConfigError(f"{path}: corrupt or truncated checkpoint ({first})") from None
        if not isinstance(state, dict) or "stage" not in state or "agent" not in state:
            raise ConfigError(f"{path}: not a pead checkpoint")
        if state.get("format", 1) < self.FORMAT:
            raise ConfigError(f"{path} was written by an older pead (observations stored scaled): resume it with "
                              "that version, or start anew")
        return state

    def save_checkpoint(self, state: dict[str, Any]) -> None:
        """Writes a checkpoint atomically, in this version's format."""
        save_checkpoint(self.file(self.CHECKPOINT), {**state, "format": self.FORMAT})

    def stage_mapping(self, checkpoint: dict[str, Any] | None = None) -> ActionMapping:
        """The action mapping of the checkpoint's stage (``checkpoint``, else the file's)."""
        state = checkpoint if checkpoint is not None else self.checkpoint()
        return self.settings().train.plan()[0].mapping(int(state["stage"]))

    def is_finished(self) -> bool:
        """A sweep run is finished once its summary.json exists (after training and testing)."""
        return self.file(self.SUMMARY).is_file()

    #: The progress.csv columns a compact copy keeps (what ``pead.study.report`` reads, and the
    #: stage change); rewards to 1e-4, far below any difference a report resolves.
    COMPACT_COLUMNS = ("episode", "reward", "success", "action_dim")

    def compact_to(self, dest: str | Path) -> RunDir:
        """A finished run's compact copy in ``dest``: config.json and summary.json as they are,
        progress.csv with ``COMPACT_COLUMNS`` only, no checkpoint or events (~25 KB for 1200
        episodes against ~1 MB), so a study's results fit in a repository. The copy reads as a
        finished run (its report has no policy to replay). summary.json is written last, so a
        killed copy is not mistaken for a finished one."""
        if not self.is_finished():
            raise ConfigError(f"{self.path}: not finished (no {self.SUMMARY}), nothing to archive")
        out = RunDir(dest)
        out.path.mkdir(parents=True, exist_ok=True)
        p = self.progress()
        cols = [c for c in self.COMPACT_COLUMNS if c in p]
        rows = [",".join(f"{p[c][i]:.4f}" if c == "reward" else str(bool(p[c][i])) if c == "success"
                         else str(int(p[c][i])) for c in cols) for i in range(len(p[cols[0]]) if cols else 0)]
        tmp = out.file(self.PROGRESS + ".tmp")
        tmp.write_text("\n".join([",".join(cols), *rows]) + "\n")
        os.replace(tmp, out.file(self.PROGRESS))
        out.write_settings(self.settings())
        out.write_summary(self.summary())
        return out

    def summary(self) -> RunSummary:
        """summary.json."""
        return RunSummary.from_dict(self._json(self.SUMMARY))

    def write_summary(self, summary: RunSummary) -> None:
        """Writes summary.json (atomically: it marks the run finished)."""
        self._write_json(self.SUMMARY, summary.to_dict())
