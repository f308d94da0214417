"""The ``pead`` command: ``train`` (any learner of ``pead.agents.ALGOS`` through 6d / 3d / pead
or custom stages, resumable), ``eval``, ``record``, ``demo``, ``sweep``, ``report``,
``reproduce``, ``tune`` (an Optuna search that writes a ``tuned`` profile) and ``config``.

A user's mistake (a ``PeadError``, a missing, unreadable or corrupt file, an invalid argument)
ends in one line on stderr, ``pead COMMAND: error: …`` naming the argument or file, and exit
code 2, argparse's convention; ``--debug`` or ``PEAD_DEBUG=1`` shows the traceback instead.
Settings that cannot work are checked before any training starts."""

from __future__ import annotations

import argparse
import ast
import inspect
import json
import os
import sys
import textwrap
import time
from dataclasses import fields, replace
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from pead import _native
from pead.config import describe, parse_overrides
from pead.errors import ConfigError, PeadError
from pead.learn.rundir import RunDir, final_reward, non_default
from pead.learn.settings import PROFILES, TrainConfig

# The commands below import their layer when run: the study and agent layers need torch, and
# ``pead --help`` or ``pead config`` must work without it.


def _field_docs(cls: type) -> dict[str, str]:
    """The docstring under each dataclass field (Python keeps none at runtime)."""
    body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body  # type: ignore[attr-defined]
    docs = {}
    for stmt, nxt in zip(body, body[1:]):
        if isinstance(stmt, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant):
            docs[stmt.target.id] = str(nxt.value.value)  # type: ignore[union-attr]
    return docs


PRESETS = _native.preset_names()
CHOICES = {"mode": ["6d", "3d", "pead"], "preset": PRESETS, "device": ["cpu", "cuda", "auto"]}


def _add_dataclass_args(p: argparse.ArgumentParser, cls: type) -> None:
    docs = _field_docs(cls)
    for f in fields(cls):
        if f.name == "profile":
            _add_profile_arg(p, "the learner's")
            continue
        default = f.default
        p.add_argument(f"--{f.name.replace('_', '-')}", type=type(default), default=default,
                       choices=CHOICES.get(f.name), help=f"{docs.get(f.name, '')} (default: {default})")


def _add_profile_arg(p: argparse.ArgumentParser, whose: str) -> None:
    p.add_argument("--profile", default=None, choices=PROFILES,
                   help=f"{whose} hyperparameters: the paper's, or those of the committed search (pead tune; "
                        "pead/agents/profiles.toml) (default: tuned where a search has written them, else paper)")


def _profile(algo: Any, requested: str | None) -> str:
    """The profile a command uses (``requested``, else the learner's default), said on stdout."""
    name = requested or algo.default_profile()
    algo.profile(name)  # tuned before a search has written it: a ConfigError, never paper in disguise
    if name == "tuned":
        search = algo.profiles()["tuned"].search
        why = f"study {search.get('study', '?')}, {search.get('complete', '?')} trials, best {search.get('best_value', '?')}"
    else:
        # TD3, SAC and ARS are not in the paper: their defaults are the paper's values only where it has them.
        why = "its defaults, the paper's values where it gives them" + (
            "" if requested else f"; {algo.name} has no tuned profile yet")
    print(f"profile: {name} ({algo.name}: {why})")
    return name


class _Parser(argparse.ArgumentParser):
    """argparse's parser, but an error is the one line ``prog: error: message`` (no usage block)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _writable(path: str | Path, option: str, directory: bool = False) -> None:
    """Checks, before any work, that ``path`` (a file, or with ``directory`` a directory) can be
    written: its directory exists or can be made, and is writable."""
    p = Path(path)
    d = p if directory else p.parent
    if p.exists() and p.is_dir() != directory:
        raise ConfigError(f"{option} {path}: is {'not ' if directory else ''}a directory")
    existing = next(a for a in (d, *d.parents) if a.exists())
    if not existing.is_dir():
        raise ConfigError(f"{option} {path}: cannot be written ({existing} is a file, not a directory)")
    if not os.access(existing, os.W_OK):
        raise ConfigError(f"{option} {path}: cannot be written (no permission in {existing})")


def _train(args: argparse.Namespace) -> int:
    from pead import agents

    if args.resume:
        # The run's own settings; only where and on what it continues may change.
        settings = RunDir(args.resume).settings()
        if args.profile not in (None, settings.profile):
            raise ConfigError(f"--profile {args.profile}: --resume continues with the run's own profile "
                              f"({settings.profile})")
        tc = replace(settings.train, out=args.resume, device=args.device)
        algo = agents.get(settings.algo)
        algo_cfg = algo.config(settings.algo_config)
    else:
        algo = agents.get(args.algo)
        profile = _profile(algo, args.profile)
        tc = TrainConfig(**{f.name: getattr(args, f.name) for f in fields(TrainConfig) if f.name != "profile"},
                         profile=profile)
        algo_cfg = algo.profile(profile)
    tc.check()
    out = RunDir.of(algo.name, tc, non_default(algo_cfg)).path
    _writable(out, "--resume" if args.resume else "--out", directory=True)
    rows = algo.train(tc, algo_cfg, bool(args.resume))
    _report(rows, str(out))
    return 0


def _report(rows: list[dict], out: str) -> None:
    last = rows[-max(1, len(rows) // 10):]
    print(f"{len(rows)} episodes in {rows[-1]['wall_time_s']:.1f} s (optimisation {rows[-1]['opt_time_s']:.1f} s, "
          f"extension {rows[-1]['extension_time_s'] * 1e3:.1f} ms); last 10 %: reward "
          f"{final_reward([r['reward'] for r in rows]):.3f}, success {100 * np.mean([r['success'] for r in last]):.0f} %")
    print(f"wrote {out}/progress.csv, {out}/reward.png, TensorBoard events and {out}/checkpoint.pt")


def _check_record_paths(args: argparse.Namespace) -> None:
    if args.rerun:
        _writable(args.rerun, "--rerun")
    if args.video:
        _writable(args.video, "--video", directory=True)


def _eval(args: argparse.Namespace) -> int:
    from pead.study.evaluation import compare, load_policy, record, summary_table

    rd = RunDir(args.run_dir)
    settings = rd.settings()  # a missing or corrupt run fails here, before any episode runs
    mapping = rd.stage_mapping()
    _check_record_paths(args)
    _positive(args.episodes, "--episodes")
    res = compare(args.run_dir, args.preset, args.episodes)
    print(summary_table(res), end="")
    print(f"wrote {args.run_dir}/eval.json, eval.md, fig7_positive.png and fig8_negative.png")
    if args.rerun or args.video:
        config = replace(settings.train, preset=args.preset or settings.train.preset).env_config()
        files = record(load_policy(args.run_dir), config, args.rerun, args.video, CORNER_NAMES[args.corner],
                       mapping.dim)
        print("wrote " + ", ".join(map(str, files)))
    return 0


def _positive(value: int, option: str) -> None:
    if value < 1:
        raise ConfigError(f"{option} {value}: must be at least 1")


def _record(args: argparse.Namespace) -> int:
    from pead.study.evaluation import constant_policy, record

    try:
        action = np.array([float(v) for v in args.action.split(",")])
    except ValueError:
        action = np.zeros(0)
    if action.shape != (6,):
        raise ConfigError(f"--action {args.action!r}: needs 6 comma-separated factors")
    _check_record_paths(args)
    config = TrainConfig(preset=args.preset, env=args.env).env_config()
    files = record(constant_policy(action), config, args.rerun, args.video,
                   CORNER_NAMES[args.corner])
    print("wrote " + ", ".join(map(str, files)))
    return 0


CORNER_NAMES = {"negative": "fig8_negative", "positive": "fig7_positive"}


def _add_record_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rerun", metavar="FILE.rrd", default="",
                   help="write the corner episode as a Rerun recording (pip install 'pead[viz]'; open with `rerun FILE`)")
    p.add_argument("--video", metavar="DIR", default="", help="write a gif per corner episode into DIR")
    p.add_argument("--corner", default="negative", choices=sorted(CORNER_NAMES),
                   help="initial error of the --rerun episode: the paper's Fig. 8 (negative) or Fig. 7 corner")


def _demo(args: argparse.Namespace) -> int:
    from pead import agents
    from pead.study.evaluation import compare, summary_table

    algo = agents.get(args.algo)
    profile = _profile(algo, args.profile)
    tc = TrainConfig(mode="pead", episodes=args.episodes, extend_at=str(args.extend_at), out=args.out,
                     profile=profile).check()
    _positive(args.eval_episodes, "--eval-episodes")
    _writable(args.out, "--out", directory=True)
    rows = algo.train(tc, algo.profile(profile), False)
    _report(rows, args.out)
    res = compare(args.out, episodes=args.eval_episodes)
    print(summary_table(res), end="")
    print(f"wrote {args.out}/eval.md and the corner plots")
    return 0


def _overrides(pairs: list[str]) -> dict[str, Any]:
    """``--set`` pairs for a sweep: strings are bare words only for string settings."""
    kinds = {f.name: type(f.default) for f in fields(TrainConfig)}
    return parse_overrides(pairs, kinds)


def _config(args: argparse.Namespace) -> int:
    print(describe(), end="")
    return 0


def _with_profile(overrides: dict[str, Any], profile: str | None) -> dict[str, Any]:
    """A sweep's overrides with ``--profile`` (which wins over ``--set profile=``)."""
    return {**overrides, "profile": profile} if profile else overrides


def _sweep(args: argparse.Namespace) -> int:
    from pead.study.storage import is_uri
    from pead.study.sweep import load_spec, sweep

    overrides = _with_profile(_overrides(args.set), args.profile)
    load_spec(args.spec, overrides)  # a bad spec fails before any directory is made
    if bool(args.out) == bool(args.storage):
        raise ConfigError("invalid arguments: give the sweep's place as --out DIR or --storage URI (one of them)")
    where = args.out or args.storage
    if not is_uri(where):
        _writable(where, "--storage" if args.storage else "--out", directory=True)
    results = sweep(args.spec, where, args.engine, args.workers, args.address, overrides, max_retries=args.max_retries)
    failed = [r["name"] for r in results if "error" in r]
    print(f"{len(results) - len(failed)} runs done, {len(failed)} failed; runs in {where}/runs")
    return 1 if failed else 0


def _report_cmd(args: argparse.Namespace) -> int:
    from pead.study.report import report
    from pead.study.storage import Storage

    out = report(Storage(args.sweep_dir).mirror())  # a URI: a local copy of its runs
    print((out / "report.md").read_text(), end="")
    print(f"wrote {out}/report.md, runs.csv, groups.csv and the figures")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from pead.study.report import report, study_summary
    from pead.study.storage import Storage
    from pead.study.sweep import SPECS, STUDY_DIR, load_spec, profiles_used

    if args.out and args.storage:
        raise ConfigError("invalid arguments: give the study's place as --out DIR or --storage URI (one of them)")
    if args.summary is not None:  # no training: the summary of what the study directories hold
        dirs = args.summary or [args.storage or args.out or STUDY_DIR]
        print(study_summary([Storage(d).mirror() for d in dirs]), end="")
        return 0
    if args.target:
        return _reproduce_targets(args)
    if args.archive:
        raise ConfigError("invalid arguments: --archive needs --target (it holds study v0.3's runs)")
    preset = args.preset or "paper"
    spec = Path(args.spec or SPECS["paper"])
    where = args.storage or args.out or f"runs/reproduce-{preset}"
    overrides = _with_profile({"preset": preset}, args.profile)
    if args.dry_run:
        name, runs = load_spec(spec, overrides)
        for r in runs:
            print(r.name)
        print(f"study {name} on {preset}: {len(runs)} runs from {spec} into {where}/runs, profiles "
              f"{profiles_used(runs)} (dry run: nothing trained)")
        return 0
    store = _study_store(args, where)
    results, entry = _timed_sweep(args, spec, where, overrides)
    store.write_text("study.json", json.dumps({"preset": preset, **entry}, indent=2))
    rep = report(store.mirror())
    print(f"study on {preset}: {len(results)} runs in {entry['wall_min']:.1f} min; report in {rep}/report.md")
    return 1 if any("error" in r for r in results) else 0


def _reproduce_targets(args: argparse.Namespace) -> int:
    """``pead reproduce --target NAME|all``: each target's runs into the one study directory,
    then the report over all of it, whose summary is printed."""
    from pead.study.report import report
    from pead.study.storage import Storage
    from pead.learn.rundir import RunDir
    from pead.study.storage import is_uri
    from pead.study.sweep import STUDY_DIR, TARGETS, archive, load_target, profiles_used, target_table

    given = [f for f, v in (("--preset", args.preset), ("--spec", args.spec), ("--profile", args.profile)) if v]
    if given:
        raise ConfigError(f"invalid arguments: {' and '.join(given)} with --target: a target's spec names its "
                          "plants and profiles (use --spec SPEC for another study)")
    targets = [load_target(n) for n in (TARGETS if args.target == "all" else [args.target])]
    where = args.storage or args.out or STUDY_DIR
    if args.archive and is_uri(where):
        raise ConfigError("invalid arguments: --archive with --storage: the archive is copied to and from a "
                          "local study directory (use --out)")
    if args.dry_run:
        store = Storage(where)

        def finished(name: str) -> bool:  # the archive's runs count, as they will once restored
            return store.finished(name) or bool(args.archive) and RunDir(Path(args.archive) / "runs" / name).is_finished()

        if len(targets) > 1:
            print(target_table(targets, _workers(args, [r for t in targets for r in t.runs]), finished))
            print(f"study v0.3: {len(targets)} targets into {where}/runs (dry run: nothing trained)")
            return 0
        t = targets[0]
        for r in t.runs:
            print(r.name)
        print(f"target {t.name}: {len(t.runs)} runs ({sum(finished(r.name) for r in t.runs)} finished) from "
              f"{t.path} into {where}/runs, est. {t.minutes(_workers(args, t.runs)):.0f} min on "
              f"{_workers(args, t.runs)} workers, profiles {profiles_used(t.runs)} (dry run: nothing trained)")
        return 0
    store = _study_store(args, where)
    if args.archive:
        wanted = [r for t in targets for r in t.runs]
        print(f"archive {args.archive}: {archive(args.archive, where, wanted)} finished runs restored into {where}")
    failed = 0
    for t in targets:
        results, entry = _timed_sweep(args, t.path, where, None)
        failed += sum("error" in r for r in results)
        # Each target's own wall time, for the report, beside the others'. A re-launch that trains
        # nothing (every run finished, e.g. restored from --archive to rebuild the report) keeps
        # the time of the launch that trained them.
        study = json.loads(store.read_text("study.json")) if store.exists("study.json") else {}
        workers = _workers(args, t.runs)
        kept = study.get("targets", {})
        if entry["ran"] or t.name not in kept:
            kept = kept | {t.name: {**entry, "workers": workers, "est_min": round(t.minutes(workers), 1)}}
        store.write_text("study.json", json.dumps({"targets": kept}, indent=2))
        print(f"target {t.name}: {len(results)} runs in {entry['wall_min']:.1f} min")
        if args.archive:
            print(f"archive {args.archive}: {archive(where, args.archive)} runs added")
    rep = report(store.mirror())
    print((rep / "summary.md").read_text(), end="")
    print(f"report in {rep}/report.md, summary in {rep}/summary.md")
    return 1 if failed else 0


def _study_store(args: argparse.Namespace, where: str) -> Any:
    """The study's storage (``pead.study.storage.Storage``), checked writable when it is a path."""
    from pead.study.storage import Storage, is_uri

    if not is_uri(where):
        _writable(where, "--storage" if args.storage else "--out", directory=True)
    return Storage(where)


def _timed_sweep(args: argparse.Namespace, spec: Path, where: str,
                 overrides: dict[str, Any] | None) -> tuple[list, dict]:
    """Runs a study's sweep; returns its results and what study.json keeps of it: a re-launch that
    only resumes says so by `ran`."""
    from pead.study.sweep import sweep

    t = time.perf_counter()
    results = sweep(spec, where, args.engine, args.workers, args.address, overrides)
    return results, {"spec": _portable(spec), "engine": args.engine, "cores": os.cpu_count(),
                     "ran": len(results),
                     "wall_min": round((time.perf_counter() - t) / 60, 2)}


def _portable(spec: Path) -> str:
    """A spec's path as study.json keeps it: a spec shipped with pead as ``pead/experiments/…``,
    so a committed archive names no directory of the machine that ran it; any other as given."""
    import pead

    try:
        return str(Path("pead") / Path(spec).resolve().relative_to(Path(pead.__file__).resolve().parent))
    except ValueError:
        return str(spec)


def _workers(args: argparse.Namespace, runs: list[Any]) -> int:
    """The local workers a sweep of ``runs`` gets (``pead.study.sweep.sweep``'s default)."""
    threads = max([int(r.train.get("threads", 1)) for r in runs] or [1])
    return args.workers or max(1, (os.cpu_count() or 1) // threads)


def _presets(text: str) -> str:
    """``--preset`` of ``pead tune``: one preset or several, comma-separated, each a known one."""
    for p in text.split(","):
        if p.strip() not in PRESETS:
            raise argparse.ArgumentTypeError(f"{p.strip()!r} is not a preset (use {', '.join(PRESETS)})")
    return text


def _tune(args: argparse.Namespace) -> int:
    from pead.study.tune import TuneSpec, parse_seeds, tune

    seeds = parse_seeds(args.seeds)
    out = args.out or f"runs/tune-{args.algo}"
    runs = len(seeds) * len(args.preset.split(","))
    workers = args.workers or max(1, (os.cpu_count() or 1) // (runs * max(1, args.threads)))
    spec = TuneSpec(args.algo, out, args.budget, args.episodes, args.mode, args.extend_at, args.preset, args.env,
                    seeds, args.eval_episodes, args.num_envs, args.threads, args.report_every, args.storage,
                    args.study_name, workers, args.seed, args.engine, args.address or "", args.trial_storage,
                    args.start_from, tuple(args.also_try)).check()
    _writable(out, "--out", directory=True)
    res = tune(spec, args.write_profile)
    return 0 if res.best_number is not None else 1


def _add_engine_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", default="local", choices=["local", "ray"],
                   help="local worker processes, or Ray tasks (pip install 'pead[ray]') (default: local)")
    p.add_argument("--workers", type=int, default=None, help="local workers (default: cores // threads per run)")
    p.add_argument("--address", default=None, help="Ray cluster address, e.g. ray://head:10001 (default: a local Ray)")


def main(argv: list[str] | None = None) -> int:
    parser = _Parser(prog="pead", description="Simulate and train PEAD assembly policies.")
    common = _Parser(add_help=False)
    common.add_argument("--debug", action="store_true",
                        help="show the traceback of an error (or set PEAD_DEBUG=1)")
    sub = parser.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    def command(name: str, help: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=help, parents=[common])

    tr = command("train", "train a learner (6d, 3d, pead or custom stages); resumable")
    tr.add_argument("--algo", default="ddpg", help="learner: a key of pead.agents.ALGOS (default: ddpg)")
    tr.add_argument("--resume", metavar="DIR", default="",
                    help="continue the run in DIR from its last checkpoint with its saved settings")
    _add_dataclass_args(tr, TrainConfig)
    tr.epilog = "--env takes key=value pairs of the task config: `pead config` lists every key."
    command("config", "every task config key with its unit, bound, paper default and doc")
    # DDPG with its tuned profile at the paper's schedule: over 5 seeds the group furthest above
    # fixed K̂ on `paper` in the learners study (docs/pead.md, "The learners at the paper's budget").
    demo = command("demo", "a short PEAD-DDPG run on the paper task (about a minute), then its evaluation")
    demo.add_argument("--algo", default="ddpg", help="learner: a key of pead.agents.ALGOS (default: ddpg)")
    demo.add_argument("--out", default="runs/demo", help="run directory (default: runs/demo)")
    demo.add_argument("--episodes", type=int, default=300, help="episodes to train (default: 300, the paper's)")
    demo.add_argument("--extend-at", type=int, default=150, help="extension episode (default: 150, the paper's)")
    demo.add_argument("--eval-episodes", type=int, default=32, help="held-out test episodes (default: 32)")
    _add_profile_arg(demo, "the learner's")
    ev = command("eval", "a run vs fixed K̂ and its untrained policy: held-out seeds and corner errors")
    ev.add_argument("run_dir", help="a run directory (its settings and checkpoint.pt)")
    ev.add_argument("--preset", default=None, choices=PRESETS, help="task preset (default: the run's)")
    ev.add_argument("--episodes", type=int, default=100, help="held-out test episodes (default: 100)")
    _add_record_args(ev)
    rc = command("record", "a constant action's (fixed K̂: 0) corner episodes as a Rerun recording or gifs")
    rc.add_argument("--action", default="0,0,0,0,0,0", help="six correction factors (default: fixed K̂)")
    rc.add_argument("--preset", default="paper", choices=PRESETS, help="task preset (default: paper)")
    rc.add_argument("--env", default="", help="env config overrides, key=value,... (see `pead config`)")
    _add_record_args(rc)
    sw = command("sweep", "run a TOML sweep spec (grid over algo, mode, seeds, hyperparameters)")
    sw.add_argument("spec", help="TOML spec, or the name of one that ships with pead: "
                                 "paper, extension, ddpg_noise (see pead.study.sweep)")
    sw.add_argument("--out", default="", help="sweep directory; re-running skips finished runs")
    sw.add_argument("--storage", default="", metavar="URI",
                    help="instead of --out: where the sweep lives for workers that share no filesystem, a path "
                         "or an fsspec/pyarrow URI (s3://bucket/sweep, gs://…, file:///…); each run trains in "
                         "local scratch and syncs there at every checkpoint (docs/scaling.md)")
    sw.add_argument("--max-retries", type=int, default=3,
                    help="Ray: times a run whose worker or node is lost starts again from its last synced "
                         "checkpoint (default: 3)")
    sw.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a setting in every run, e.g. --set preset=hard (repeatable)")
    _add_profile_arg(sw, "every run's (a spec's `profile` key too; this flag wins)")
    _add_engine_args(sw)
    rp = command("report", "tables, Fig. 6 curves, Table I times and claim verdicts of a sweep")
    rp.add_argument("sweep_dir", help="a directory written by pead sweep, or its --storage URI")
    rr = command("reproduce", "the paper's study (Fig. 6, Table I, Fig. 7/8) on one preset, or a target of "
                              "study v0.3 (issue 25), then its report")
    rr.add_argument("--preset", default=None, choices=PRESETS, help="task preset (default: paper)")
    rr.add_argument("--spec", default="", help="study spec (default: paper.toml, shipped with pead)")
    rr.add_argument("--target", default="", metavar="NAME",
                    help="instead of --preset/--spec: one target of study v0.3 (pead/experiments/study-v03/NAME.toml), "
                         "or all of them; every target writes into one directory (default: runs/study-v03), whose "
                         "report is the whole study so far. `--target all --dry-run` lists them with their "
                         "run counts and estimated minutes")
    rr.add_argument("--out", default="", help="sweep directory (default: runs/reproduce-PRESET, or runs/study-v03 "
                                              "with --target)")
    rr.add_argument("--storage", default="", metavar="URI",
                    help="instead of --out: where the study lives for workers that share no filesystem, a path "
                         "or an fsspec/pyarrow URI (s3://bucket/study, file:///…), as for pead sweep (docs/scaling.md)")
    rr.add_argument("--summary", nargs="*", default=None, metavar="DIR",
                    help="train nothing: print the claims × plants × learners summary of the study directories "
                         "DIR (paths or storage URIs; their runs pooled), default --out/--storage or runs/study-v03")
    rr.add_argument("--dry-run", action="store_true", help="list the study's runs and stop, training nothing")
    rr.add_argument("--archive", default="", metavar="DIR",
                    help="with --target: a compact copy of the study (settings, summaries, reward curves; no "
                         "checkpoints), e.g. the committed results/study-v03: its runs are restored into --out "
                         "first, so they are skipped as finished, and each target's finished runs are added after it")
    _add_profile_arg(rr, "every run's")
    _add_engine_args(rr)
    tu = command("tune", "an Optuna search of a learner's hyperparameters; its best trial is the tuned profile")
    tu.add_argument("--algo", required=True, help="learner with a search space (pead.study.tune.SPACES)")
    tu.add_argument("--budget", type=int, default=50,
                    help="finished (complete or pruned) trials to reach; a resumed study counts its old ones (default: 50)")
    tu.add_argument("--episodes", type=int, default=300, help="training episodes per trial run (default: 300)")
    tu.add_argument("--mode", default="pead", choices=CHOICES["mode"], help="action space schedule (default: pead)")
    tu.add_argument("--extend-at", default="", help="PEAD extension episode (default: half the episodes)")
    tu.add_argument("--preset", default="paper", type=_presets,
                    help="task preset, or several comma-separated (e.g. paper,paper-edge): a trial trains each, "
                         "and is scored on the one where it gains least over fixed K̂ (default: paper)")
    tu.add_argument("--start-from", default="", choices=["", "paper", "tuned"],
                    help="a new study's first trial is this profile of the learner: paper (its paper values, "
                         "a baseline trial) or tuned (its committed tuned profile); every trial keeps the "
                         "profile's values outside the search space")
    tu.add_argument("--also-try", action="append", default=[], metavar="KEY=VALUE,...",
                    help="a new study then queues this variant of that profile (of the paper profile without "
                         "--start-from), e.g. invert_gradients=true; repeat for several")
    tu.add_argument("--env", default="", help="env config overrides, key=value,... (see `pead config`)")
    tu.add_argument("--seeds", default="100,101", help="run seeds of each trial, one run each (default: 100,101)")
    tu.add_argument("--eval-episodes", type=int, default=20,
                    help="held-out episodes per seed, on tuning seeds disjoint from the report's (default: 20)")
    tu.add_argument("--num-envs", type=int, default=4, help="envs per run (default: 4)")
    tu.add_argument("--threads", type=int, default=1, help="Rust threads per run, plus one torch thread (default: 1)")
    tu.add_argument("--report-every", type=int, default=0,
                    help="episodes between the training rewards the pruner sees (default: a tenth of them)")
    tu.add_argument("--storage", default="", help="Optuna storage URL shared by every worker (default: sqlite:///OUT/tune.db)")
    tu.add_argument("--study-name", default="", help="study name (default: ALGO-PRESET-MODE-EPISODESep)")
    tu.add_argument("--workers", type=int, default=None,
                    help="trials run at once by this process (default: cores // (seeds × threads)); "
                         "more processes or machines may share the study through --storage")
    tu.add_argument("--seed", type=int, default=0, help="sampler seed (default: 0)")
    tu.add_argument("--engine", default="local", choices=["local", "ray"],
                    help="trial runs as local processes, or as Ray tasks on any node (default: local)")
    tu.add_argument("--address", default="", help="Ray cluster address (default: a local Ray)")
    tu.add_argument("--trial-storage", default="", metavar="URI",
                    help="Ray: where trial runs live, a path or a storage URI such as s3://bucket/tune "
                         "(default: OUT; docs/scaling.md)")
    tu.add_argument("--out", default="", help="search directory: tune.db, trials/N/sSEED, profile.toml "
                                              "(default: runs/tune-ALGO)")
    tu.add_argument("--write-profile", action="store_true",
                    help="also write the chosen values into pead's profiles file (pead/agents/profiles.toml)")
    args = parser.parse_args(argv)
    commands = {"train": _train, "eval": _eval, "demo": _demo, "sweep": _sweep, "report": _report_cmd,
                "reproduce": _reproduce, "config": _config, "record": _record, "tune": _tune}
    try:
        return commands[args.cmd](args)
    except (PeadError, OSError) as e:
        if args.debug or os.environ.get("PEAD_DEBUG") == "1":
            raise
        _fail(args.cmd, e)


def _fail(cmd: str, e: BaseException) -> NoReturn:
    if isinstance(e, OSError) and e.filename is not None:
        text = f"{e.filename}: {e.strerror or e}"
    else:
        text = str(e)
    # One line: messages that quote a parser's report may span several.
    print(f"pead {cmd}: error: {' '.join(text.split())}", file=sys.stderr)
    sys.exit(2)


if __name__ == "__main__":
    sys.exit(main())
