"""``pead tune``: an Optuna search of one learner's hyperparameters; its best trial becomes the
learner's ``tuned`` profile (``pead.agents.registry.write_profile``).

How a search runs:

- **One study in an RDB storage** (default ``sqlite:///OUT/tune.db``), created or loaded by
  name: a killed search resumes where it stopped, and several ``pead tune`` processes (or
  machines, given a shared database URL) can work on one study. The study records what its
  objective is (learner, schedule, preset, seeds, search space); resuming it with another is a
  ``ConfigError``.
- **A trial is ordinary training runs.** Its hyperparameters are drawn from ``SPACES[algo]`` by a
  TPE sampler seeded by the trial's place in the search (ask/tell; ``trial_sampler``), and it
  trains one run per search seed through the learner's ``Algo.train``, each in its own process,
  into ``OUT/trials/N/sSEED`` (a normal run directory: settings, progress.csv, checkpoint,
  TensorBoard, and ``tune.log``).
- **Pruning on training reward.** The driver reads the runs' progress.csv and reports the mean
  training reward of the last ``report_every`` episodes (mean over the seeds) at every multiple
  of it; a median pruner (after 5 trials and a third of the episodes) stops trials below the
  median, killing their processes.
- **The objective is held-out reward on tuning seeds, over fixed K̂'s, on the worst plant**:
  each trained policy runs ``eval_episodes`` episodes seeded from
  ``pead.learn.settings.tuning_seeds`` (disjoint from every training env seed and every held-out
  test seed of the report) through ``pead.study.evaluation.run_episodes``, and so does fixed K̂
  on the same episodes; both are written as the run's summary.json. A trial's value is its
  advantage over fixed K̂ (trained − fixed, mean over its seeds) on the plant where that is
  lowest: with ``preset = "paper,paper-edge"`` a trial must hold on both, and the rewards of
  plants on different scales are never added.
- **Nothing finished is lost.** A trial is told to the study only once its runs are scored, and a
  finished trial is never run again. A trial whose driver died (its process is gone on this
  host, or its heartbeat is older than ``STALE_S`` from elsewhere) is marked failed and queued
  again with the same values; the retry continues the dead trial's run directories from their
  last checkpoint, bit-identically, as ``pead train --resume`` does.

Everything a trial's process needs is plain values (``score_run``), and the driver reads only
run directories and the study. Trial runs start through an engine with the face of a
``multiprocessing`` context (``Process(target, args, name)``, a run with start, exitcode,
terminate, kill and join): ``engine="local"`` is one (``_processes``); ``engine="ray"`` is
``pead.study.tune_ray.RayTrials``, whose runs are Ray tasks on any node, living at a storage
URI (``trial_storage``, ``pead.study.storage``) from which the driver copies their progress and
summaries (``RayRun.refresh``). The driver still asks and tells, and several drivers can still
share one study (docs/scaling.md)."""

from __future__ import annotations

import json
import multiprocessing
import os
import shlex
import signal
import socket
import sys
import threading
import time
import warnings
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from pead.agents import ALGOS, registry
from pead.errors import ConfigError
from pead.learn.rundir import RunDir, RunSummary, final_reward
from pead.learn.settings import TrainConfig, tuning_seeds
from pead.study.evaluation import fixed_k_hat, load_policy, run_episodes
from pead.study.storage import Storage
from pead.study.tune_ray import RayRun, RayTrials


class LogUniform(NamedTuple):
    """A float drawn log-uniformly from [low, high] (learning rates, τ, σ)."""

    low: float
    high: float


class Uniform(NamedTuple):
    """A float drawn uniformly from [low, high]."""

    low: float
    high: float


class IntRange(NamedTuple):
    """An integer from low to high, both included."""

    low: int
    high: int


class Choice(NamedTuple):
    """One of a few values (batch sizes, widths, discounts)."""

    options: tuple[Any, ...]


Param = LogUniform | Uniform | IntRange | Choice


def admits(p: Param, value: Any) -> bool:
    """Whether ``value`` is one ``p`` can draw (a bool is no number, nor 1 a True)."""
    if isinstance(p, Choice):
        return any(o == value and isinstance(o, bool) == isinstance(value, bool) for o in p.options)
    kinds = (int,) if isinstance(p, IntRange) else (int, float)
    return isinstance(value, kinds) and not isinstance(value, bool) and p.low <= value <= p.high


def describe(p: Param) -> str:
    """``p``'s values, as an error names them."""
    return ", ".join(map(str, p.options)) if isinstance(p, Choice) else f"{p.low} to {p.high}"

#: The search space of each learner, the one place it is written: hyperparameter → range. A
#: learner of ``pead.agents.ALGOS`` without an entry cannot be tuned yet.
SPACES: dict[str, dict[str, Param]] = {
    "ddpg": {
        "actor_lr": LogUniform(1e-5, 1e-2),
        "critic_lr": LogUniform(1e-4, 3e-2),
        "tau": LogUniform(1e-3, 5e-2),
        "gamma": Choice((0.95, 0.98, 0.99)),
        "batch_size": Choice((32, 64, 128, 256)),
        "hidden": Choice((32, 64, 128)),
        "noise_std": LogUniform(0.02, 0.4),
        "learning_starts_episode": Choice((5, 10, 20, 30)),
        "actor_out_init": Choice((0.0, 3e-3)),
        "action_l2": Choice((0.0, 1e-3, 1e-2, 3e-2, 1e-1, 3e-1)),
        "actor_hold_episodes": Choice((0, 30)),
        "anchor": Choice((0.0, 0.4, 2.0)),
        "anchor_space": Choice(("all", "outside")),
        "invert_gradients": Choice((False, True)),
        "invert_box": Choice((1.0, 1.25, 1.5)),
    },
    "td3": {
        "actor_lr": LogUniform(3e-5, 3e-3),
        "critic_lr": LogUniform(3e-5, 3e-3),
        "tau": LogUniform(1e-3, 5e-2),
        "gamma": Choice((0.95, 0.98, 0.99)),
        "batch_size": Choice((64, 128, 256)),
        "hidden": Choice((64, 128, 256)),
        "exploration_noise": LogUniform(0.02, 0.4),
        "policy_noise": Uniform(0.05, 0.4),
        "policy_delay": IntRange(1, 3),
        "learning_starts_episode": Choice((5, 10, 20, 30)),
        "anchor": Choice((0.0, 0.4, 2.0)),
        "anchor_space": Choice(("all", "outside")),
        "invert_gradients": Choice((False, True)),
        "invert_box": Choice((1.0, 1.25, 1.5)),
    },
    "sac": {
        "actor_lr": LogUniform(3e-5, 3e-3),
        "critic_lr": LogUniform(3e-5, 1e-2),
        "alpha_lr": LogUniform(3e-5, 3e-3),
        "tau": LogUniform(1e-3, 5e-2),
        "gamma": Choice((0.95, 0.98, 0.99)),
        "batch_size": Choice((64, 128, 256)),
        "hidden": Choice((32, 64, 128, 256)),
        "init_alpha": LogUniform(0.01, 1.0),
        "learning_starts_episode": Choice((5, 10, 20, 30)),
        "anchor": Choice((0.0, 0.4, 2.0)),
        "anchor_space": Choice(("all", "outside")),
    },
    "ppo": {
        "actor_lr": LogUniform(1e-5, 3e-3),
        "critic_lr": LogUniform(1e-4, 1e-2),
        "hidden": Choice((32, 64, 128)),
        "rollout_steps": Choice((32, 64, 128)),
        "epochs": IntRange(3, 15),
        "minibatch": Choice((32, 64, 128, 256)),
        "clip": Uniform(0.1, 0.3),
        "gamma": Choice((0.95, 0.98, 0.99)),
        "gae_lambda": Uniform(0.9, 0.99),
        "init_log_std": Uniform(-2.0, -0.5),
        "mean_bias_lr": Choice((0.0, 1e-3, 3e-3, 1e-2)),
        "exploration": Choice(("white", "sde")),
    },
    "ars": {
        "directions": Choice((4, 8, 16)),
        "top": Choice((2, 4, 8)),
        "noise": LogUniform(0.02, 0.3),
        "step": LogUniform(0.02, 0.8),
        "step_final": Choice((1.0, 0.3, 0.1)),
        "policy": Choice(("bias", "linear")),
        "weight_noise": LogUniform(0.01, 1.0),
    },
}

#: What a trial's value is (``_Live.value``); a study started with another is not resumed.
VALUE = "min over presets of the mean over seeds of held-out reward minus fixed K̂'s, same tuning episodes"

#: A running trial whose heartbeat is older than this is taken for dead (driver on another host).
STALE_S = 300.0
#: A running trial that names no driver this long after it started is dead (killed just after asking).
ASK_GRACE_S = 5.0
#: Seconds between heartbeats of a running trial, and between checks for dead trials.
HEARTBEAT_S = 30.0
#: Seconds between reads of the running trials' progress.
POLL_S = 0.5
#: A trial killed with its driver is run again at most this many times (and, on Ray, a trial run
#: lost with its worker or node: ``pead.study.tune_ray``).
MAX_RETRIES = 3
#: A search stops after this many trials in a row whose runs failed (a bug, not a bad trial).
MAX_FAILED_IN_A_ROW = 3
#: Each trial run's stdout and stderr (progress bar, warnings, a traceback), in its run directory.
LOG = "tune.log"


def suggest(trial: Any, space: dict[str, Param]) -> dict[str, Any]:
    """Draws one value per hyperparameter of ``space`` from an Optuna trial."""
    values: dict[str, Any] = {}
    for name, p in space.items():
        if isinstance(p, LogUniform):
            values[name] = trial.suggest_float(name, p.low, p.high, log=True)
        elif isinstance(p, Uniform):
            values[name] = trial.suggest_float(name, p.low, p.high)
        elif isinstance(p, IntRange):
            values[name] = trial.suggest_int(name, p.low, p.high)
        else:
            values[name] = trial.suggest_categorical(name, list(p.options))
    return values


def parse_overrides(text: str, space: dict[str, Param]) -> dict[str, Any]:
    """``key=value,...`` as values of ``space``'s hyperparameters; a key outside the space or a
    value outside its range is a ``ConfigError`` naming it."""
    out: dict[str, Any] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        key, eq, raw = item.partition("=")
        key, raw = key.strip(), raw.strip()
        if not eq or key not in space:
            raise ConfigError(f"--also-try {text}: `{key}` is not a hyperparameter of the search space "
                              f"(use one of {', '.join(sorted(space))})")
        p = space[key]
        try:
            if isinstance(p, Choice):
                value = next(o for o in p.options if str(o).lower() == raw.lower())
            else:
                value = int(raw) if isinstance(p, IntRange) else float(raw)
                if not admits(p, value):
                    raise ValueError
        except (StopIteration, ValueError):
            raise ConfigError(f"--also-try {text}: {key} = {raw} is outside the search space ({describe(p)})") from None
        out[key] = value
    if not out:
        raise ConfigError(f"--also-try {text!r}: give key=value,...")
    return out


def space_of(algo: str) -> dict[str, Param]:
    """``SPACES[algo]``; a learner without one is a ``ConfigError``."""
    if algo not in ALGOS:
        raise ConfigError(f"invalid config: algo `{algo}` (use one of {', '.join(sorted(ALGOS))})")
    if algo not in SPACES:
        raise ConfigError(f"invalid config: {algo} has no search space yet (add one to pead.study.tune.SPACES; "
                          f"tunable: {', '.join(sorted(SPACES))})")
    return SPACES[algo]


@dataclass(frozen=True)
class TuneSpec:
    """One search: what a trial trains and how it is scored, and how the search is run."""

    algo: str
    """A key of ``pead.agents.ALGOS`` with a search space in ``SPACES``."""
    out: str
    """Search directory: tune.db (default storage), trials/N/sSEED run dirs, profile.toml."""
    budget: int = 50
    """Finished (complete or pruned) trials to reach, over every process working on the study."""
    episodes: int = 300
    """Training episodes of each trial run."""
    mode: str = "pead"
    """"6d", "3d" or "pead"."""
    extend_at: str = ""
    """PEAD extension episode (default: half the episodes)."""
    preset: str = "paper"
    """Task preset, or several, comma-separated: each trial trains every seed on each."""
    env: str = ""
    """Env config overrides, key=value,..."""
    seeds: tuple[int, ...] = (100, 101)
    """Run seeds of each trial (one run each; away from the report's 0-4 by default)."""
    eval_episodes: int = 20
    """Held-out episodes per seed on the tuning seeds."""
    num_envs: int = 4
    """Envs per run."""
    threads: int = 1
    """Rust threads per run (each run also uses one torch thread)."""
    report_every: int = 0
    """Episodes between intermediate training rewards for the pruner (default: a tenth of them)."""
    storage: str = ""
    """Optuna storage URL (default: sqlite:///OUT/tune.db)."""
    study_name: str = ""
    """Study name (default: ALGO-PRESET-MODE-EPISODESep)."""
    workers: int = 1
    """Trials this process runs at once (each uses len(seeds) × threads cores)."""
    seed: int = 0
    """Sampler seed."""
    engine: str = "local"
    """Where trial runs train: "local" processes, or "ray" tasks (``pead.study.tune_ray``)."""
    address: str = ""
    """Ray cluster address (default: a local Ray, or the cluster this process runs on)."""
    trial_storage: str = ""
    """Ray: where trial runs live, a path or a storage URI (``pead.study.storage``; default OUT)."""
    start_from: str = ""
    """A profile to try first: "tuned" (a search that continues from the committed profile) or
    "paper" (the paper's values, so the search has them as a baseline trial). Every trial keeps
    the profile's values outside the search space (``fixed``)."""
    also_try: tuple[str, ...] = ()
    """Trials a new study queues next, each "key=value,..." over the ``start_from`` profile (the
    paper profile without one): hand-picked variants that TPE's first draws would rarely hit."""

    @property
    def name(self) -> str:
        return self.study_name or f"{self.algo}-{self.preset.replace(',', '+')}-{self.mode}-{self.episodes}ep"

    @property
    def presets(self) -> tuple[str, ...]:
        return tuple(p.strip() for p in self.preset.split(","))

    def runs(self) -> list[tuple[str, int, str]]:
        """(preset, seed, run name) of each run of a trial: ``sSEED``, or ``PRESET-sSEED`` when
        the search spans several plants."""
        many = len(self.presets) > 1
        return [(p, s, f"{p}-s{s}" if many else f"s{s}") for p in self.presets for s in self.seeds]

    @property
    def storage_url(self) -> str:
        return self.storage or f"sqlite:///{Path(self.out).resolve() / 'tune.db'}"

    @property
    def every(self) -> int:
        return self.report_every or max(1, self.episodes // 10)

    def fixed(self) -> dict[str, Any]:
        """The ``start_from`` profile's values outside the search space, which every trial trains
        with and the chosen profile keeps: a search from ``tuned`` varies the space, not the rest
        of the profile (e.g. a knob a screen added by hand after the last search). Empty for the
        paper profile and without ``start_from``: the config's defaults."""
        profile = ALGOS[self.algo].profiles().get(self.start_from) if self.start_from else None
        space = space_of(self.algo)
        return {k: v for k, v in (profile.values if profile else {}).items() if k not in space}

    def hyper(self, params: dict[str, Any]) -> dict[str, Any]:
        """A trial's hyperparameters: its values of the space over ``fixed``."""
        return {**self.fixed(), **params}

    def train_config(self, seed: int, out: str | Path, preset: str = "") -> TrainConfig:
        """A trial run's settings (its hyperparameters are ``hyper``'s)."""
        return TrainConfig(mode=self.mode, extend_at=self.extend_at or str(max(1, self.episodes // 2)),
                           episodes=self.episodes, num_envs=self.num_envs, threads=self.threads, torch_threads=1,
                           seed=seed, preset=preset or self.presets[0], env=self.env, out=str(out))

    def objective(self) -> dict[str, Any]:
        """What the trials' values mean: a resumed study must have been started with the same."""
        fixed = self.fixed()
        return {"algo": self.algo, "episodes": self.episodes, "mode": self.mode,
                "extend_at": self.train_config(0, "").extend_at, "preset": self.preset, "env": self.env,
                "seeds": list(self.seeds), "eval_episodes": self.eval_episodes, "num_envs": self.num_envs,
                "value": VALUE, "start_from": self.start_from,
                "space": {k: repr(v) for k, v in space_of(self.algo).items()},
                # Only when given, so that studies started before the options still resume.
                **({"also_try": list(self.also_try)} if self.also_try else {}),
                **({"fixed": fixed} if fixed else {})}

    def queued(self) -> list[tuple[dict[str, Any], dict[str, Any]]]:
        """(values, user attrs) of the trials a new study queues before TPE draws: the
        ``start_from`` profile, then each ``also_try`` variant of it."""
        space = space_of(self.algo)
        base = ALGOS[self.algo].profile(self.start_from or "paper")
        values = {k: getattr(base, k) for k in space}
        for k, v in values.items():
            if not admits(space[k], v):
                # Optuna would run it anyway, and TPE then models a value it can never draw.
                raise ConfigError(f"--start-from {self.start_from or 'paper'}: its {k} = {v} is outside the search "
                                  f"space ({describe(space[k])}): widen the space in pead.study.tune.SPACES")
        out = [(values, {"start_from": self.start_from})] if self.start_from else []
        out += [({**values, **parse_overrides(text, space)}, {"also_try": text}) for text in self.also_try]
        return out

    def check(self) -> TuneSpec:
        """A ``ConfigError`` naming the first setting that cannot work; returns ``self``."""
        space_of(self.algo)
        for name in ("budget", "eval_episodes", "workers"):
            if getattr(self, name) < 1:
                raise ConfigError(f"--{name.replace('_', '-')} {getattr(self, name)}: must be at least 1")
        if self.report_every < 0:
            raise ConfigError(f"--report-every {self.report_every}: must be at least 1")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ConfigError(f"--seeds {','.join(map(str, self.seeds))}: needs distinct run seeds")
        if len(set(self.presets)) != len(self.presets):
            raise ConfigError(f"--preset {self.preset}: names a plant twice")
        for p, s, _ in self.runs():
            self.train_config(s, "", p).check()
            tuning_seeds(s, self.eval_episodes)
        if self.start_from not in ("", "paper", "tuned"):
            raise ConfigError(f"--start-from {self.start_from}: use paper or tuned (or leave it out)")
        if self.start_from:
            ALGOS[self.algo].profile(self.start_from)  # a ConfigError if the learner has no tuned one yet
        self.queued()  # a ConfigError naming a bad --also-try key or value
        if self.engine not in ("local", "ray"):
            raise ConfigError(f"--engine {self.engine}: use local or ray")
        if self.engine == "local" and (self.trial_storage or self.address):
            raise ConfigError(f"--{'trial-storage' if self.trial_storage else 'address'}: needs --engine ray")
        Storage(self.trial_storage or self.out).check_shared("Ray workers")
        return self

    def command(self) -> str:
        """The ``pead tune`` command line that reruns this search."""
        args = ["pead", "tune", "--algo", self.algo, "--budget", str(self.budget), "--episodes", str(self.episodes),
                "--mode", self.mode, "--extend-at", self.train_config(0, "").extend_at, "--preset", self.preset,
                "--seeds", ",".join(map(str, self.seeds)), "--eval-episodes", str(self.eval_episodes),
                "--num-envs", str(self.num_envs), "--seed", str(self.seed)]
        if self.env:
            args += ["--env", self.env]
        if self.start_from:
            args += ["--start-from", self.start_from]
        for text in self.also_try:
            args += ["--also-try", text]
        return shlex.join(args)


@dataclass
class TuneResult:
    """Where a search stands after ``tune``."""

    study: str
    budget: int
    complete: int
    pruned: int
    failed: int
    best_number: int | None = None
    best_value: float | None = None
    best_params: dict[str, Any] = field(default_factory=dict)
    written: list[str] = field(default_factory=list)
    """Profile files written."""


def score_run(algo: str, train: dict[str, Any], hyper: dict[str, Any], eval_episodes: int,
              parent: int | None) -> None:
    """One trial run, in its own process: trains it through ``Algo.train`` (continuing from its
    checkpoint if it has one), then runs the policy on its tuning seeds and writes summary.json.
    Exits when ``parent`` (the driver) is gone, so a killed search leaves no orphan training.
    ``parent`` None: a Ray task (``pead.study.tune_ray.score_stored``), which Ray stops and whose
    output Ray keeps."""
    rd = RunDir(train["out"])
    rd.path.mkdir(parents=True, exist_ok=True)
    if parent is not None:
        _exit_with(parent)
        # A pruned trial's runs are stopped with SIGTERM: exit through Python, releasing what they hold.
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))
        with open(rd.file(LOG), "a") as log:
            os.dup2(log.fileno(), 1)
            os.dup2(log.fileno(), 2)
    if rd.is_finished():
        return
    tc = TrainConfig(**train)
    learner = ALGOS[algo]
    rows = learner.train(tc, learner.config(hyper), True)
    seeds = tuning_seeds(tc.seed, eval_episodes)
    held = {name: run_episodes(policy, episodes=eval_episodes, seed=seeds.start, threads=tc.threads,
                               config=tc.env_config())
            for name, policy in (("trained", load_policy(rd.path)), ("fixed", fixed_k_hat))}
    rd.write_summary(RunSummary(rd.path.name, algo, asdict(tc), hyper, len(rows),
                                final_reward([r["reward"] for r in rows]), rows[-1]["wall_time_s"],
                                rows[-1]["opt_time_s"], rows[-1]["extension_time_s"],
                                {"seeds": "tuning", "seed": seeds.start, "held_out": held}))


def _exit_with(parent: int) -> None:
    def watch() -> None:
        while _alive(parent):
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _alive(pid: Any) -> bool:
    try:
        os.kill(int(pid), 0)
    except (ProcessLookupError, TypeError, ValueError):
        return False
    except PermissionError:
        return True
    return True


class _Live:
    """A trial this process is running: its runs' processes and what it reported."""

    def __init__(self, trial: Any, spec: TuneSpec, ctx: Any) -> None:
        self.trial, self.spec = trial, spec
        # Who runs it, first: a driver killed before this leaves a trial found dead by its age.
        trial.set_user_attr("pid", os.getpid())
        trial.set_user_attr("host", socket.gethostname())
        self.beat = time.time()
        trial.set_user_attr("heartbeat", self.beat)
        root = int(trial.user_attrs.get("run_of", trial.number))  # a retry continues the dead trial's runs
        self.dir = Path(spec.out) / "trials" / str(root)
        trial.set_user_attr("run_dir", str(self.dir))
        self.params = suggest(trial, space_of(spec.algo))
        self.runs = [RunDir(self.dir / name) for _, _, name in spec.runs()]
        self.procs = []
        for (preset, s, name), rd in zip(spec.runs(), self.runs):
            tc = spec.train_config(s, rd.path, preset)
            p = ctx.Process(target=score_run, args=(spec.algo, asdict(tc), spec.hyper(self.params), spec.eval_episodes,
                                                    os.getpid()), name=f"trial{trial.number}-{name}")
            p.start()
            self.procs.append(p)
        self.reported = 0
        self.t0 = time.perf_counter()

    def rewards(self) -> list[np.ndarray]:
        for p in self.procs:
            if isinstance(p, RayRun):
                p.refresh()
        out = []
        for rd in self.runs:
            try:
                out.append(rd.progress().get("reward", np.zeros(0)))
            except ConfigError:  # not written yet, or a line half written: read it next time
                out.append(np.zeros(0))
        return out

    def report(self) -> float | None:
        """Reports the training rewards reached since the last poll; the last value if the
        pruner says stop, else None."""
        rewards = self.rewards()
        n = min(len(r) for r in rewards)
        k = self.spec.every
        # Only before the last episode: a run that has finished training is scored, not pruned.
        for step in range(self.reported + k, min(n, self.spec.episodes - 1) + 1, k):
            value = float(np.mean([r[step - k:step].mean() for r in rewards]))
            self.trial.report(value, step)
            self.reported = step
            if self.trial.should_prune():
                return value
        if time.time() - self.beat > HEARTBEAT_S:
            self.beat = time.time()
            self.trial.set_user_attr("heartbeat", self.beat)
        return None

    def done(self) -> bool:
        return all(p.exitcode is not None for p in self.procs)

    def kill(self) -> int:
        """Stops the trial's runs; how many were still training (a run that ended between two
        polls has already written its summary, and keeps it)."""
        live = sum(p.exitcode is None for p in self.procs)
        for p in self.procs:
            p.terminate()
        for p in self.procs:
            p.join(10)
            if p.exitcode is None:
                p.kill()
                p.join()
        return live

    def value(self) -> float | None:
        """The trial's objective once its runs are scored; None if one failed."""
        if any(p.exitcode != 0 for p in self.procs) or not all(rd.is_finished() for rd in self.runs):
            return None
        gain: dict[str, list[float]] = {}
        for (preset, _, name), rd in zip(self.spec.runs(), self.runs):
            held = rd.summary().eval["held_out"]
            h, fixed = held["trained"], held["fixed"]
            self.trial.set_user_attr(name, {"reward": h["reward"], "success": h["success"], "fixed": fixed["reward"]})
            gain.setdefault(preset, []).append(h["reward"] - fixed["reward"])
        return float(min(np.mean(g) for g in gain.values()))


def _processes() -> Any:
    """Where trial runs start: forked from a server that has imported pead and torch but run
    nothing (no torch or rayon threads to inherit), which saves each run the imports; a fresh
    interpreter where there is no fork server."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    # torch._dynamo too: torch imports it lazily when the first optimizer is built (seconds).
    ctx.set_forkserver_preload([__name__, "torch._dynamo"])
    return ctx


def _optuna() -> Any:
    try:
        import optuna
    except ImportError:
        raise ConfigError("pead tune needs Optuna: pip install 'pead[tune]'") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


def _create_study(optuna: Any, url: str, name: str, attempts: int = 5) -> Any:
    """The study in ``url``, created if absent. Two processes that open a new database at once
    (several ``pead tune`` sharing one study, or a reader) both create its tables, and the
    slower one fails with "table … already exists": it opens the now complete schema again."""
    for attempt in range(attempts):
        try:
            storage: Any = url
            if url.startswith("sqlite:"):
                # Several processes write one file: wait for the lock instead of failing at once.
                storage = optuna.storages.RDBStorage(url, engine_kwargs={"connect_args": {"timeout": 60}})
            return optuna.create_study(storage=storage, study_name=name, direction="maximize", load_if_exists=True)
        except Exception as e:
            if "already exists" not in str(e) or attempt == attempts - 1:
                raise
            time.sleep(0.2 * (attempt + 1))
    raise AssertionError("unreachable")


def open_study(spec: TuneSpec) -> Any:
    """Creates the study, or loads it if it exists with the same objective (else a ``ConfigError``)."""
    optuna = _optuna()
    marker = Path(spec.out) / "tune.json"
    if marker.is_file():
        held = json.loads(marker.read_text())
        if held.get("study") != spec.name:
            raise ConfigError(f"--out {spec.out}: holds the trials of study {held.get('study')!r}, not "
                              f"{spec.name!r} (use another --out)")
    Path(spec.out).mkdir(parents=True, exist_ok=True)
    url = spec.storage_url
    try:
        study = _create_study(optuna, url, spec.name)
    except Exception as e:  # a bad URL or an unreachable database: SQLAlchemy's and Optuna's own types
        raise ConfigError(f"--storage {url}: {type(e).__name__}: {' '.join(str(e).split())[:200]}") from None
    objective = spec.objective()
    saved = study.user_attrs.get("objective")
    if saved is None:
        study.set_user_attr("objective", objective)
    elif saved != objective:
        key = next(k for k in (*objective, *saved) if saved.get(k) != objective.get(k))
        raise ConfigError(f"study {spec.name} in {url} was started with {key} = {saved.get(key)!r}, not "
                          f"{objective.get(key)!r}: resume it with its own settings, or use another --study-name")
    marker.write_text(json.dumps({"study": spec.name, "storage": url}, indent=2))
    if not study.trials:
        for values, attrs in spec.queued():
            study.enqueue_trial(values, user_attrs=attrs)
    study.sampler = trial_sampler(spec, study, len(study.trials))
    study.pruner = optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=spec.episodes // 3)
    return study


def trial_sampler(spec: TuneSpec, study: Any, number: int) -> Any:
    """The TPE sampler that draws trial ``number``'s values, seeded by its place in the search
    (trials killed and queued again do not count), so a search killed and resumed draws what
    the uninterrupted one would have: TPE reads the finished trials, and the seed is the same.
    With ``--workers 1``; with more, which trials are finished at each draw depends on timing."""
    killed = sum(1 for t in study.get_trials(deepcopy=False)
                 if "retry_of" in t.user_attrs and int(t.user_attrs["retry_of"]) < number)
    return _optuna().samplers.TPESampler(seed=spec.seed + number - killed, constant_liar=True)


def fail_dead_trials(study: Any, log: Any = print) -> int:
    """Marks failed the running trials whose driver is gone, and queues each again with the same
    values (its retry continues the dead trial's runs). Returns how many."""
    optuna = _optuna()
    state = optuna.trial.TrialState
    n = 0
    for t in study.get_trials(deepcopy=False, states=(state.RUNNING,)):
        attrs = t.user_attrs
        age = time.time() - (t.datetime_start.timestamp() if t.datetime_start else time.time())
        if "heartbeat" not in attrs:
            dead = age > ASK_GRACE_S
        else:
            here = attrs.get("host") == socket.gethostname()
            dead = (here and not _alive(attrs.get("pid"))) or time.time() - float(attrs["heartbeat"]) > STALE_S
        if not dead:
            continue
        study.tell(t.number, state=state.FAIL, skip_if_finished=True)
        n += 1
        retries = int(attrs.get("retries", 0))
        if retries < MAX_RETRIES:
            study.enqueue_trial(t.params, user_attrs={"run_of": int(attrs.get("run_of", t.number)),
                                                      "retries": retries + 1, "retry_of": t.number})
        log(f"trial {t.number}: its search was killed; marked failed"
            + (", queued again (continues its runs)" if retries < MAX_RETRIES else f", after {retries} retries dropped"))
    return n


def _counts(study: Any) -> dict[str, int]:
    state = _optuna().trial.TrialState
    trials = study.get_trials(deepcopy=False)
    return {s: sum(t.state == getattr(state, s.upper()) for t in trials)
            for s in ("complete", "pruned", "fail", "running", "waiting")}


def _fmt(params: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in params.items())


def tune(spec: TuneSpec, write_profile: bool = False, log: Any = print) -> TuneResult:
    """Runs trials until the study has ``budget`` finished ones, then writes the best trial's
    values as ``OUT/profile.toml`` (and, with ``write_profile``, into the package's profiles
    file) and returns the summary."""
    spec.check()
    optuna = _optuna()
    state = optuna.trial.TrialState
    study = open_study(spec)
    fail_dead_trials(study, log)
    c = _counts(study)
    log(f"study {spec.name} ({spec.storage_url}): budget {spec.budget}, {c['complete'] + c['pruned']} finished; "
        f"{spec.workers} at a time, each {len(spec.runs())} run(s) of {spec.threads} thread(s); trials in {spec.out}/trials")
    ctx = (RayTrials(spec.out, spec.trial_storage, spec.address, spec.threads, MAX_RETRIES)
           if spec.engine == "ray" else _processes())
    live: list[_Live] = []
    failed_in_a_row = 0
    waiting = False
    last_check = time.time()
    try:
        while True:
            c = _counts(study)
            while len(live) < spec.workers and c["complete"] + c["pruned"] + c["running"] < spec.budget:
                trial = study.ask()
                study.sampler = trial_sampler(spec, study, trial.number)  # read by the trial's draws
                live.append(_Live(trial, spec, ctx))
                c["running"] += 1
            if not live:
                if c["complete"] + c["pruned"] >= spec.budget:
                    break
                # The budget waits on trials that another process runs; a dead one is queued again.
                if not waiting:
                    log(f"waiting for {c['running']} trial(s) run by other processes")
                waiting = True
                time.sleep(4 * POLL_S)
                fail_dead_trials(study, log)
                continue
            waiting = False
            time.sleep(POLL_S)
            if time.time() - last_check > HEARTBEAT_S:
                fail_dead_trials(study, log)
                last_check = time.time()
            for t in list(live):
                pruned_at = t.report()
                if pruned_at is not None:
                    t.trial.set_user_attr("stopped_runs", t.kill())
                    study.tell(t.trial, state=state.PRUNED)
                    log(f"trial {t.trial.number}: pruned at episode {t.reported} (training reward {pruned_at:.3f})")
                elif t.done():
                    value = t.value()
                    if value is None:
                        study.tell(t.trial, state=state.FAIL)
                        failed_in_a_row += 1
                        logs = ", ".join(str(rd.file(LOG)) for rd in t.runs)
                        log(f"trial {t.trial.number}: FAILED (see {logs})")
                        if failed_in_a_row >= MAX_FAILED_IN_A_ROW:
                            raise ConfigError(f"{failed_in_a_row} trials in a row failed: see {logs}")
                    else:
                        failed_in_a_row = 0
                        study.tell(t.trial, value)
                        log(f"trial {t.trial.number}: held-out reward {value:+.3f} over fixed K̂ ({time.perf_counter() - t.t0:.0f} s, "
                            f"runs in trials/{t.dir.name}; {_fmt(t.params)})")
                else:
                    continue
                live.remove(t)
    finally:
        for t in live:  # an error or Ctrl-C: stop the runs; the trials stay RUNNING until found dead
            t.kill()
        if isinstance(ctx, RayTrials):
            ctx.close()
    return _finish(spec, study, write_profile, log)


def _finish(spec: TuneSpec, study: Any, write_profile: bool, log: Any) -> TuneResult:
    c = _counts(study)
    res = TuneResult(spec.name, spec.budget, c["complete"], c["pruned"], c["fail"])
    log(f"study {spec.name}: budget {spec.budget}, {c['complete']} complete, {c['pruned']} pruned, "
        f"{c['fail']} failed")
    if not c["complete"]:
        log("no complete trial: no profile written")
        return res
    best = study.best_trial
    res.best_number, res.best_value, res.best_params = best.number, float(best.value), dict(best.params)
    search = {"study": spec.name, "budget": spec.budget, "complete": c["complete"], "pruned": c["pruned"],
              "failed": c["fail"], "best_trial": best.number, "best_value": round(float(best.value), 4),
              "objective": f"held-out reward minus fixed K̂'s on the same episodes, mean over run seeds "
                           f"{','.join(map(str, spec.seeds))} of {spec.eval_episodes} tuning episodes each, "
                           f"on the worst of {spec.preset}",
              "date": datetime.now(timezone.utc).strftime("%Y-%m-%d"), "command": spec.command()}
    log(f"best: trial {best.number}, held-out reward {best.value:+.3f} over fixed K̂ on the tuning seeds "
        f"(worst of {spec.preset})")
    log(f"chosen: {_fmt(best.params)}")
    chosen = spec.hyper(dict(best.params))
    res.written.append(str(registry.write_profile(spec.algo, chosen, search, Path(spec.out) / "profile.toml")))
    if write_profile:
        res.written.append(str(registry.write_profile(spec.algo, chosen, search)))
    log(f"wrote {' and '.join(res.written)}")
    return res


def parse_seeds(text: str) -> tuple[int, ...]:
    """"100,101" → (100, 101); anything else is a ``ConfigError`` naming ``--seeds``."""
    try:
        return tuple(int(s) for s in text.split(","))
    except ValueError:
        raise ConfigError(f"--seeds {text!r}: needs comma-separated run seeds, e.g. 100,101") from None


__all__ = ["Choice", "IntRange", "LogUniform", "SPACES", "TuneResult", "TuneSpec", "Uniform", "fail_dead_trials",
           "open_study", "parse_seeds", "score_run", "suggest", "tune"]
