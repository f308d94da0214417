"""Sweeps: a TOML spec expands into runs, each an ordinary trainer run directory under
``SWEEP_DIR/runs/NAME``, executed in worker processes on this machine (``engine="local"``)
or as Ray tasks (``engine="ray"``, local or an existing cluster). A run whose summary.json
exists is finished and skipped; an interrupted one resumes from its last checkpoint, so
re-launching an interrupted sweep loses at most one checkpoint interval per run. SWEEP_DIR may
be a storage URI (``pead.study.storage``: ``s3://``, ``file://`` …) that workers sync their runs
to, so no node needs to share a filesystem; on Ray a run whose worker or node is lost is
retried from its last synced checkpoint.

Spec (every key optional except ``grid``)::

    name = "fig6"
    [base]                    # settings shared by every run
    episodes = 300
    threads = 1               # Rust threads per run (torch: torch_threads, 1): workers = cores // threads
    ddpg.noise_std = 0.2      # algorithm hyperparameters as algo.field
    [[grid]]                  # each table: lists are crossed, scalars fixed
    algo = ["ddpg", "ppo"]
    mode = ["3d", "6d", "pead"]
    seed = [0, 1, 2, 3, 4]

Keys are ``algo``, ``eval_episodes``, the fields of ``TrainConfig`` (``out`` excepted) and
``ALGO.*`` hyperparameters of any learner in ``pead.agents.ALGOS``; anything else is an error
naming the key. ``profile = "paper"`` or ``"tuned"`` (a list to compare them) picks the values
that ``ALGO.*`` keys are set over; without it each learner gets its default (``tuned`` where a
search wrote one, else ``paper``: ``pead.agents.registry``). The paper's study and two more specs ship with pead (``SPECS``).

Issue 25's study (v0.3) is too long for one sitting on 2 cores, so it ships as *targets*
(``TARGETS``: the specs under ``experiments/study-v03/``), each a slice of the study that fits in
an hour there. Every target writes into one sweep directory (``STUDY_DIR``), so a group may take
its seeds from several targets, and the report over that directory is the whole study
(``pead reproduce --target NAME``). ``estimate_minutes`` says how long a list of runs takes.
Machines that come and go lose the study directory between sittings, so its finished runs are
also kept as a compact ``archive`` (``ARCHIVE_DIR``, committed): restored before a target, added to
after it (``pead reproduce --target NAME --archive results/study-v03``)."""

from __future__ import annotations

import itertools
import json
import multiprocessing
import os
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Iterable

from pead import _toml as tomllib
from pead.agents import ALGOS
from pead.config import flatten
from pead.errors import ConfigError
from pead.learn.rundir import RunDir, RunSettings, RunSummary, final_reward, non_default, run_name
from pead.learn.settings import TrainConfig, held_out_seed
from pead.rollout import physics_digest
from pead.study.evaluation import compare
from pead.study.storage import Storage, synced_run

TRAIN_FIELDS = {f.name: f for f in fields(TrainConfig) if f.name != "out"}
#: Where the specs that ship with pead live (package data; the repository's experiments/ links here).
EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
#: The specs that ship with pead: name → path, e.g. SPECS["paper"].
SPECS = {p.stem: p for p in sorted(EXPERIMENTS.glob("*.toml"))}
#: Issue 25's study as targets (package data): name → spec, e.g. TARGETS["paper-ddpg"].
TARGETS = {p.stem: p for p in sorted((EXPERIMENTS / "study-v03").glob("*.toml"))}
#: Where every target of the study writes its runs, unless told otherwise.
STUDY_DIR = "runs/study-v03"
#: The study's committed compact copy (``archive``), relative to a checkout.
ARCHIVE_DIR = "results/study-v03"
#: A run's minutes per training episode with one core to itself on the project's 2-core VM, from
#: whole runs' costs there: DDPG ≈ 1 min per 300 episodes, TD3 and SAC 2–4 (3 here), PPO 2–2.5
#: per 1200 (2.25 here), ARS 1–2 per 1200 (1.5 here). For estimates only; a learner missing here
#: counts as the slowest.
MINUTES_PER_EPISODE = {"ddpg": 1.0 / 300, "td3": 3.0 / 300, "sac": 3.0 / 300, "ppo": 2.25 / 1200,
                       "ars": 1.5 / 1200}


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep."""

    algo: str
    """A key of ``pead.agents.ALGOS``."""
    train: dict[str, Any]
    """``TrainConfig`` fields (without ``out``)."""
    hyper: dict[str, Any] = field(default_factory=dict)
    """Fields of the algorithm's config that differ from its defaults."""
    eval_episodes: int = 20
    """Held-out test episodes after training (seeds 10 000 + eval_episodes·seed + i)."""

    @property
    def name(self) -> str:
        """The run's name (``pead.learn.rundir.run_name``)."""
        return run_name(self.algo, TrainConfig(**self.train), self.hyper)

    def algo_config(self) -> Any:
        """The algorithm's hyperparameter dataclass."""
        return ALGOS[self.algo].config(self.hyper)

    def made(self, settings: RunSettings) -> bool:
        """Whether a run directory's settings are this run's as pead resolves it today
        (``RunSettings.same_run``): a run made under older defaults or another profile keeps
        its name but fails this, and so does one made on other physics (``physics_digest``)."""
        train = TrainConfig(**self.train)
        today = RunSettings(self.algo, train, asdict(self.algo_config()), physics_digest(train.env_config()))
        if settings.algo == self.algo:
            settings = settings.with_added_defaults(asdict(ALGOS[self.algo].config_cls()))
        return settings.same_run(today)


def _check_value(key: str, value: Any, default: Any, where: str) -> Any:
    kind = type(default)
    ok = isinstance(value, kind) and not (isinstance(value, bool) and kind is not bool)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind is str and isinstance(value, int) and not isinstance(value, bool) and key == "extend_at":
        return str(value)
    if not ok:
        raise ConfigError(f"invalid spec: {where}: `{key}` must be {kind.__name__}, got {value!r}")
    return value


def _build(settings: dict[str, Any], where: str) -> RunSpec:
    algo = settings.get("algo", "ddpg")
    if algo not in ALGOS:
        raise ConfigError(f"invalid spec: {where}: `algo` must be one of {sorted(ALGOS)}, got {algo!r}")
    algo_fields = {f.name: f for f in fields(ALGOS[algo].config_cls)}
    train: dict[str, Any] = {}
    hyper: dict[str, Any] = {}
    eval_episodes = 20
    for key, value in settings.items():
        if key == "algo":
            continue
        if key == "eval_episodes":
            eval_episodes = _check_value(key, value, 0, where)
        elif key in TRAIN_FIELDS:
            train[key] = _check_value(key, value, TRAIN_FIELDS[key].default, where)
        elif "." in key and key.split(".", 1)[0] in ALGOS:
            owner, name = key.split(".", 1)
            if owner != algo:
                continue  # the other algorithm's hyperparameters
            if name not in algo_fields:
                raise ConfigError(f"invalid spec: {where}: unknown {algo} hyperparameter `{name}`")
            hyper[name] = _check_value(name, value, algo_fields[name].default, where)
        else:
            raise ConfigError(f"invalid spec: {where}: unknown key `{key}`")
    try:
        train["profile"] = train.get("profile") or ALGOS[algo].default_profile()
        TrainConfig(**train).check()
        # The spec's hyperparameters over the profile's; the run keeps what differs from the defaults.
        run = RunSpec(algo, train, non_default(ALGOS[algo].profile(train["profile"], hyper)), eval_episodes)
    except (ConfigError, ValueError) as e:
        raise ConfigError(f"invalid spec: {where}: {e}") from None
    return run


def run_minutes(run: RunSpec) -> float:
    """A run's estimated minutes, by ``MINUTES_PER_EPISODE``."""
    per_episode = MINUTES_PER_EPISODE.get(run.algo, max(MINUTES_PER_EPISODE.values()))
    return per_episode * int(run.train.get("episodes", TRAIN_FIELDS["episodes"].default))


def estimate_minutes(runs: list[RunSpec], workers: int = 2) -> float:
    """Estimated wall minutes of a sweep of ``runs`` on ``workers`` workers: each run, in the
    spec's order, goes to the worker that is free first, as the local engine's pool hands them out."""
    if workers < 1:
        raise ConfigError(f"invalid config: workers must be at least 1, got {workers}")
    free = [0.0] * workers
    for run in runs:
        k = free.index(min(free))
        free[k] += run_minutes(run)
    return max(free)


@dataclass(frozen=True)
class Target:
    """One target of the study: a spec of ``TARGETS`` and its runs."""

    name: str
    path: Path
    runs: list[RunSpec]

    def minutes(self, workers: int = 2) -> float:
        """Estimated wall minutes on ``workers`` workers (``estimate_minutes``)."""
        return estimate_minutes(self.runs, workers)


def load_target(name: str) -> Target:
    """A target by name; an unknown one is a ``ConfigError`` that lists them."""
    if name not in TARGETS:
        raise ConfigError(f"--target {name}: no such target (use all or one of {', '.join(TARGETS)})")
    return Target(name, TARGETS[name], load_spec(TARGETS[name])[1])


def target_table(targets: list[Target], workers: int = 2,
                 finished: Callable[[str], bool] = lambda name: False) -> str:
    """The targets as a table: runs, runs already finished (``finished(name)``) and estimated
    minutes on ``workers`` workers, with the totals."""
    lines = [f"{'target':<20} {'runs':>5} {'done':>5} {'est. min':>9}"]
    for t in targets:
        done = sum(bool(finished(r.name)) for r in t.runs)
        lines.append(f"{t.name:<20} {len(t.runs):>5} {done:>5} {t.minutes(workers):>9.1f}")
    runs = [r for t in targets for r in t.runs]
    total = sum(t.minutes(workers) for t in targets)
    done = sum(bool(finished(r.name)) for r in runs)
    lines.append(f"{'all':<20} {len(runs):>5} {done:>5} {total:>9.1f}  ({total / 60:.1f} h on {workers} workers)")
    return "\n".join(lines)


def profiles_used(runs: list[RunSpec]) -> str:
    """Which profile each learner's runs use, e.g. "ddpg tuned, ppo paper"."""
    used = sorted({(r.algo, r.train["profile"]) for r in runs})
    return ", ".join(f"{algo} {profile}" for algo, profile in used)


def expand(spec: dict[str, Any], overrides: dict[str, Any] | None = None) -> list[RunSpec]:
    """The runs of a parsed spec (``overrides`` replace base and grid values, e.g. a preset)."""
    unknown = set(spec) - {"name", "base", "grid"}
    if unknown:
        raise ConfigError(f"invalid spec: unknown top-level key `{sorted(unknown)[0]}` (use name, base, grid)")
    base = flatten(spec.get("base", {}))
    grids = spec.get("grid")
    if isinstance(grids, dict):
        grids = [grids]
    if not grids:
        raise ConfigError("invalid spec: no [[grid]] table: nothing to run")
    runs: dict[str, RunSpec] = {}
    for g, table in enumerate(grids):
        flat = {**flatten(table), **(overrides or {})}
        axes = {k: v if isinstance(v, list) else [v] for k, v in flat.items()}
        for k, v in axes.items():
            if not v:
                raise ConfigError(f"invalid spec: grid[{g}]: `{k}` is an empty list")
        for combo in itertools.product(*axes.values()):
            run = _build({**base, **dict(zip(axes, combo)), **(overrides or {})}, f"grid[{g}]")
            runs.setdefault(run.name, run)
    return list(runs.values())


def load_spec(path: str | Path, overrides: dict[str, Any] | None = None) -> tuple[str, list[RunSpec]]:
    """Parses and validates a TOML spec (a file, or the name of one in ``SPECS``); returns its
    name and runs. Any error is a ``ConfigError`` naming the file."""
    path = Path(path)
    if not path.exists() and str(path) in SPECS:
        path = SPECS[str(path)]
    try:
        spec = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"invalid spec {path}: {e}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"sweep spec {path}: {getattr(e, 'strerror', None) or e}") from None
    try:
        return str(spec.get("name", path.stem)), expand(spec, overrides)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None


def run_one(run: RunSpec, sweep_dir: str) -> dict[str, Any]:
    """Trains (resuming if interrupted) and evaluates one run; returns its summary
    (``RunSummary.to_dict``). Runs in a worker process or a Ray task, so it takes and returns
    plain values. ``sweep_dir`` is a path or a storage URI (``pead.study.storage``: then the run
    trains in a local scratch copy, synced at every checkpoint and at the end)."""
    with synced_run(Storage(sweep_dir), f"runs/{run.name}") as path:
        rd = RunDir(path)
        if rd.is_finished():
            return rd.summary().to_dict()
        tc = TrainConfig(**run.train, out=str(rd.path))
        rows = ALGOS[run.algo].train(tc, run.algo_config(), True)
        res = compare(rd.path, episodes=run.eval_episodes, seed=held_out_seed(tc.seed, run.eval_episodes),
                      baselines=False, threads=tc.threads)
        summary = RunSummary(run.name, run.algo, dict(tc.__dict__), run.hyper, len(rows),
                             final_reward([r["reward"] for r in rows]), rows[-1]["wall_time_s"],
                             rows[-1]["opt_time_s"], rows[-1]["extension_time_s"], res)
        rd.write_summary(summary)
        return summary.to_dict()


def _safe_run(run: RunSpec, sweep_dir: str) -> dict[str, Any]:
    try:
        return run_one(run, sweep_dir)
    except Exception:  # one failed run must not sink the sweep
        return {"name": run.name, "error": traceback.format_exc()}


def sweep(spec_path: str | Path, sweep_dir: str | Path, engine: str = "local", workers: int | None = None,
          address: str | None = None, overrides: dict[str, Any] | None = None,
          log: Any = print, max_retries: int = 3) -> list[dict[str, Any]]:
    """Runs every unfinished run of the spec; returns their summaries (errors included as
    {"name", "error"}). ``sweep_dir`` is a path or a storage URI
    (``pead.study.storage``). ``workers`` defaults to cores // threads per run. On Ray, a run
    whose worker or node is lost is started again, up to ``max_retries`` times, from its last
    synced checkpoint; sweep.json's ``outcomes`` then says, per run, how many attempts it took
    and what stopped the others."""
    name, runs = load_spec(spec_path, overrides)
    if max_retries < 0:
        raise ConfigError(f"invalid config: max_retries (--max-retries) must be at least 0, got {max_retries}")
    store = Storage(sweep_dir)
    if store.local is not None:
        (store.local / "runs").mkdir(parents=True, exist_ok=True)
    else:
        store.check_shared(f"{engine} workers")
    location = str(store.local) if store.local is not None else store.location
    head: dict[str, Any] = {"name": name, "spec": str(spec_path), "overrides": overrides or {},
            "runs": [{"name": r.name, "algo": r.algo, "train": r.train, "hyper": r.hyper} for r in runs]}
    head["outcomes"] = _outcomes(store)  # earlier launches': what this one runs again is replaced
    store.write_text("sweep.json", json.dumps(head, indent=2))
    todo = [r for r in runs if not store.finished(r.name)]
    # A finished run keeps its name when defaults or a profile change under it: never take it
    # for this spec's run.
    waiting = {r.name for r in todo}
    stale = [r.name for r in runs if r.name not in waiting and not r.made(store.run_settings(r.name))]
    if stale:
        raise ConfigError(f"invalid sweep: {len(stale)} finished run(s) in {store} were made with other settings "
                          f"than the spec asks for today (older defaults, profile or physics?), e.g. {stale[0]}: remove them "
                          "or sweep into another directory")
    threads = max(int(r.train.get("threads", TRAIN_FIELDS["threads"].default)) for r in runs)
    workers = workers or max(1, (os.cpu_count() or 1) // threads)
    log(f"sweep {name}: {len(runs)} runs, {len(runs) - len(todo)} finished, {len(todo)} to run "
        f"on {engine} ({workers if engine == 'local' else 'ray'} workers × {threads} threads); profiles "
        f"{profiles_used(runs)}")
    if engine == "local":
        outcomes = list(_local(todo, location, workers, log))
    elif engine == "ray":
        where = os.path.abspath(location) if store.local is not None else location  # the same on every node
        outcomes = list(_ray(todo, where, threads, address, max_retries, log))
    else:
        raise ConfigError(f"invalid config: engine `{engine}` (use local or ray)")
    results = [res for res, _ in outcomes]
    for res, outcome in outcomes:
        if "error" in res:
            log(f"run {res['name']} failed after {outcome['attempts']} attempt(s):\n{res['error']}")
        elif outcome["lost"]:
            log(f"run {res['name']} done after {outcome['attempts']} attempts (lost: {'; '.join(outcome['lost'])})")
    head["outcomes"] |= {res["name"]: {"status": "failed" if "error" in res else "done", **outcome,
                                      **({"cause": res["error"]} if "error" in res else {})}
                        for res, outcome in outcomes}
    store.write_text("sweep.json", json.dumps(head, indent=2))
    return results


def _outcomes(store: Storage) -> dict[str, Any]:
    """The per-run outcomes an earlier launch wrote to sweep.json (none if it wrote none)."""
    try:
        return dict(json.loads(store.read_text("sweep.json")).get("outcomes", {}))
    except (OSError, ValueError, AttributeError, TypeError):  # none yet, or not ours: start afresh
        return {}


def _line(res: dict[str, Any]) -> str:
    return f"{res['name']}: " + ("FAILED" if "error" in res else
                                 f"final reward {res['final_reward']:.3f}, {res['wall_time_s']:.0f} s")


def _cause(e: BaseException) -> str:
    """A lost worker's error in a line: its type and first two sentences (what died, and where)."""
    text = " ".join(str(e).split())
    return f"{type(e).__name__}: {'. '.join(text.split('. ')[:2])[:240]}"


def _local(todo: list[RunSpec], sweep_dir: str, workers: int, log: Any) -> Iterable[tuple[dict[str, Any], dict]]:
    # spawn: a fresh interpreter per worker, no forked torch or rayon state.
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(_safe_run, r, sweep_dir) for r in todo]
        for k, fut in enumerate(as_completed(futures), 1):
            res = fut.result()
            log(f"[{k}/{len(todo)}] {_line(res)}")
            yield res, {"attempts": 1, "lost": []}


def _ray(todo: list[RunSpec], sweep_dir: str, threads: int, address: str | None, max_retries: int,
         log: Any) -> Iterable[tuple[dict[str, Any], dict]]:
    try:
        import ray
    except ImportError:
        raise ConfigError("engine `ray` needs Ray: pip install 'pead[ray]'") from None
    started = not ray.is_initialized()
    if started:
        # An existing cluster when given an address; otherwise a local instance. Workers see the
        # sweep through its storage: a shared path, or a URI every node reaches.
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        # Ray's own retries are off: the driver retries, so it knows each run's attempts and causes.
        task = ray.remote(num_cpus=threads, max_retries=0)(_safe_run)
        pending = {task.remote(r, sweep_dir): r for r in todo}
        lost: dict[str, list[str]] = {r.name: [] for r in todo}
        k = 0
        while pending:
            done, _ = ray.wait(list(pending))
            for ref in done:
                run = pending.pop(ref)
                try:
                    res = ray.get(ref)
                except ray.exceptions.RayTaskError as e:  # _safe_run itself broke: no retry
                    res = {"name": run.name, "error": str(e)}
                except ray.exceptions.RayError as e:  # the worker or its node was lost
                    cause = _cause(e)
                    lost[run.name].append(cause)
                    if len(lost[run.name]) <= max_retries:
                        log(f"run {run.name}: lost ({cause}); retry {len(lost[run.name])}/{max_retries} "
                            "from its last synced checkpoint")
                        pending[task.remote(run, sweep_dir)] = run
                        continue
                    res = {"name": run.name, "error": f"lost {len(lost[run.name])} times, last: {cause}"}
                k += 1
                log(f"[{k}/{len(todo)}] {_line(res)}")
                yield res, {"attempts": len(lost[run.name]) + 1, "lost": lost[run.name]}
    finally:
        if started:
            ray.shutdown()


def run_summaries(sweep_dir: str | Path) -> list[RunSummary]:
    """The summary of every finished run under a sweep directory."""
    return [RunDir(p.parent).summary() for p in sorted(Path(sweep_dir).glob(f"runs/*/{RunDir.SUMMARY}"))]



def archive(src: str | Path, dest: str | Path, runs: Iterable[RunSpec] | None = None) -> int:
    """Copies every finished run of sweep directory ``src`` that ``dest`` lacks, or holds with
    other settings, compactly (``RunDir.compact_to``), and merges ``src``'s study.json target
    times into ``dest``'s. Both ways round: into a committed archive after a target, and from it
    into a fresh study directory before one, whose sweep then skips those runs as finished. With
    ``runs``, only those, and only where ``src``'s copy is what the run asks for today
    (``RunSpec.made``), so no run made under older defaults is restored as finished. Returns
    the count copied."""
    src, dest = Path(src), Path(dest)
    wanted = None if runs is None else {r.name: r for r in runs}
    copied = 0
    for s in run_summaries(src):
        have, there = RunDir(src / "runs" / s.name), RunDir(dest / "runs" / s.name)
        if wanted is not None and (s.name not in wanted or not wanted[s.name].made(have.settings())):
            continue
        if not there.is_finished() or not there.settings().same_run(have.settings()):
            have.compact_to(there.path)
            copied += 1
    if (src / "study.json").is_file():
        targets = json.loads((src / "study.json").read_text()).get("targets", {})
        old = json.loads((dest / "study.json").read_text()).get("targets", {}) if (dest / "study.json").is_file() else {}
        dest.mkdir(parents=True, exist_ok=True)
        (dest / "study.json").write_text(json.dumps({"targets": old | targets}, indent=2) + "\n")
    return copied
