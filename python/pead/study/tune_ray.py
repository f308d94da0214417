"""``pead tune --engine ray``: a trial's runs as Ray tasks on any node of a cluster, living at a
trial storage (a path or a URI, ``pead.study.storage``).

The search (``pead.study.tune``) starts its trial runs through an engine with the face of a
``multiprocessing`` context: ``Process(target, args, name)`` makes a run with ``start``,
``exitcode``, ``terminate``, ``kill`` and ``join``, where ``target`` is the trial run
(``pead.study.tune.score_run``) and ``args`` its plain values ``(algo, train, hyper,
eval_episodes, parent)``, ``train["out"]`` the run's directory under the search directory.
``RayTrials`` is that engine on Ray; the search also calls ``RayRun.refresh`` before it reads a
run's progress, and ``RayTrials.close`` when it stops. This module knows nothing of the search
itself (the study, the spaces, pruning): it runs ``target`` where Ray puts it and brings the
run's progress and summary back to where the search reads them."""

from __future__ import annotations

import signal
import time
from pathlib import Path
from typing import Any, Callable

from pead.errors import ConfigError
from pead.learn.rundir import RunDir
from pead.study.storage import Storage, synced_run


def score_stored(target: Callable[..., None], location: str, rel: str, algo: str, train: dict[str, Any],
                 hyper: dict[str, Any], eval_episodes: int) -> None:
    """The trial run ``target`` as a Ray task: the run ``rel`` of the trial storage ``location``
    trains in a scratch copy synced there (``pead.study.storage.synced_run``), from its last
    synced checkpoint; ``parent`` None, as Ray stops the task and keeps its output."""
    with synced_run(Storage(location), rel) as path:
        target(algo, {**train, "out": str(path)}, hyper, eval_episodes, None)


class RayRun:
    """A trial run as a Ray task, with the face of the ``multiprocessing.Process`` that the
    search drives (start, exitcode, terminate, kill, join). Its progress.csv and summary.json are
    copied from the trial storage into its local run directory, which the driver reads. A run
    lost with its worker or node is submitted again, up to ``max_retries`` times: it continues
    from its last synced checkpoint."""

    def __init__(self, trials: RayTrials, target: Callable[..., None], args: tuple[Any, ...]) -> None:
        algo, train, hyper, eval_episodes, _ = args
        self.trials, self.local = trials, Path(train["out"])
        self.rel = self.local.relative_to(trials.out).as_posix()
        self.args = (target, trials.store.location, self.rel, algo, train, hyper, eval_episodes)
        self.ref: Any = None
        self.lost = 0
        self._exit: int | None = None
        self._copied = 0.0

    def start(self) -> None:
        self.ref = self.trials.task.remote(*self.args)

    def refresh(self, every_s: float = 2.0) -> None:
        """Copies the run's progress and summary from a URI storage (at most every ``every_s``)."""
        if self.trials.store.local is None and time.time() - self._copied >= every_s:
            self._copied = time.time()
            self.local.mkdir(parents=True, exist_ok=True)
            for name in (RunDir.PROGRESS, RunDir.SUMMARY):
                self.trials.store.get(f"{self.rel}/{name}", self.local / name)

    @property
    def exitcode(self) -> int | None:
        if self._exit is None and self.ref is not None:
            ray = self.trials.ray
            done, _ = ray.wait([self.ref], timeout=0)
            if done:
                try:
                    ray.get(self.ref)
                    self._exit = 0
                except ray.exceptions.RayTaskError:  # the run failed in Python: it would again
                    self._exit = 1
                except ray.exceptions.RayError:  # its worker or node was lost
                    self.lost += 1
                    if self.lost > self.trials.max_retries:
                        self._exit = 1
                    else:
                        self.start()
                if self._exit is not None:
                    self.refresh(0.0)
        return self._exit

    def terminate(self) -> None:
        if self.ref is not None and self._exit is None:
            self.trials.ray.cancel(self.ref, force=True)
            self._exit = -signal.SIGTERM  # stopped (pruned): never taken for lost

    kill = terminate

    def join(self, timeout: float | None = None) -> None:
        pass


class RayTrials:
    """Where trial runs start with ``--engine ray``: ``Process`` makes a ``RayRun``, a task
    reserving ``threads`` CPUs on any node of the cluster at ``address`` (default: a local Ray,
    or the cluster this process runs on); runs live at ``trial_storage`` (default: ``out``, the
    search directory, whose ``trials/N/sSEED`` layout they keep)."""

    def __init__(self, out: str, trial_storage: str, address: str, threads: int, max_retries: int) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError("--engine ray needs Ray: pip install 'pead[ray]'") from None
        self.ray, self.out, self.max_retries = ray, Path(out), max_retries
        self.store = Storage(trial_storage or str(Path(out).resolve()))
        self.started = not ray.is_initialized()
        if self.started:
            ray.init(address=address or None, include_dashboard=False, log_to_driver=False)
        self.task = ray.remote(num_cpus=threads, max_retries=0)(score_stored)

    def Process(self, target: Callable[..., None], args: tuple[Any, ...], name: str = "") -> RayRun:  # noqa: N802
        return RayRun(self, target, args)

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()


__all__ = ["RayRun", "RayTrials", "score_stored"]
