"""The ``pead`` command: ``train`` (DDPG or PPO through 6d / 3d / pead or custom stages,
resumable), ``eval``, ``demo``, ``sweep``, ``report`` and ``reproduce``."""

from __future__ import annotations

import argparse
import ast
import inspect
import json
import os
import sys
import textwrap
import time
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from pead import _native
from pead.config import describe, parse_overrides
from pead.learn.settings import TrainConfig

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
        default = f.default
        p.add_argument(f"--{f.name.replace('_', '-')}", type=type(default), default=default,
                       choices=CHOICES.get(f.name), help=f"{docs.get(f.name, '')} (default: {default})")


def _train(args: argparse.Namespace) -> int:
    from pead.agents import ddpg, ppo

    if args.resume:
        # The run's own settings; only where and on what it continues may change.
        saved = json.loads((Path(args.resume) / "config.json").read_text())
        tc = TrainConfig(**{**saved["train"], "out": args.resume, "device": args.device})
        algo = saved.get("algo", "ddpg")
        algo_cfg = (ppo.PPOConfig if algo == "ppo" else ddpg.DDPGConfig)(**saved[algo])
    else:
        tc = TrainConfig(**{f.name: getattr(args, f.name) for f in fields(TrainConfig)})
        algo, algo_cfg = args.algo, None
    trainer = ppo.train if algo == "ppo" else ddpg.train
    rows = trainer(tc, algo_cfg, resume=bool(args.resume))  # type: ignore[arg-type, operator]
    _report(rows, tc.run_dir(algo))
    return 0


def _report(rows: list[dict], out: str) -> None:
    last = rows[-max(1, len(rows) // 10):]
    print(f"{len(rows)} episodes in {rows[-1]['wall_time_s']:.1f} s (optimisation {rows[-1]['opt_time_s']:.1f} s, "
          f"extension {rows[-1]['extension_time_s'] * 1e3:.1f} ms); last 10 %: reward "
          f"{np.mean([r['reward'] for r in last]):.3f}, success {100 * np.mean([r['success'] for r in last]):.0f} %")
    print(f"wrote {out}/progress.csv, {out}/reward.png, TensorBoard events and {out}/checkpoint.pt")


def _eval(args: argparse.Namespace) -> int:
    from pead.study.evaluation import compare, load_policy, record, run_action_dim, summary_table

    res = compare(args.run_dir, args.preset, args.episodes)
    print(summary_table(res), end="")
    print(f"wrote {args.run_dir}/eval.json, eval.md, fig7_positive.png and fig8_negative.png")
    if args.rerun or args.video:
        saved = json.loads((Path(args.run_dir) / "config.json").read_text())["train"]
        config = TrainConfig(preset=args.preset or saved["preset"], env=saved.get("env", "")).env_config()
        files = record(load_policy(args.run_dir), config, args.rerun, args.video, CORNER_NAMES[args.corner],
                       run_action_dim(args.run_dir))
        print("wrote " + ", ".join(map(str, files)))
    return 0


def _record(args: argparse.Namespace) -> int:
    from pead.study.evaluation import record

    action = np.array([float(v) for v in args.action.split(",")])
    if action.shape != (6,):
        raise SystemExit(f"pead: --action needs 6 comma-separated factors, got {args.action!r}")
    config = TrainConfig(preset=args.preset, env=args.env).env_config()
    files = record(lambda obs: np.tile(action, (len(obs), 1)), config, args.rerun, args.video,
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
    from pead.agents import ddpg
    from pead.study.evaluation import compare, summary_table

    tc = TrainConfig(mode="pead", episodes=args.episodes, extend_at=str(args.extend_at), out=args.out)
    rows = ddpg.train(tc)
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


def _sweep(args: argparse.Namespace) -> int:
    from pead.study.sweep import sweep

    results = sweep(args.spec, args.out, args.engine, args.workers, args.address, _overrides(args.set))
    failed = [r["name"] for r in results if "error" in r]
    print(f"{len(results) - len(failed)} runs done, {len(failed)} failed; runs in {args.out}/runs")
    return 1 if failed else 0


def _report_cmd(args: argparse.Namespace) -> int:
    from pead.study.report import report

    out = report(args.sweep_dir)
    print((out / "report.md").read_text(), end="")
    print(f"wrote {out}/report.md, runs.csv, groups.csv and the figures")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from pead.study.report import report
    from pead.study.sweep import sweep

    spec = Path(args.spec)
    out = args.out or f"runs/reproduce-{args.preset}"
    t = time.perf_counter()
    results = sweep(spec, out, args.engine, args.workers, args.address, {"preset": args.preset})
    minutes = (time.perf_counter() - t) / 60
    # The study's own wall time, for the report: a re-launch that only resumes says so by `ran`.
    Path(out, "study.json").write_text(json.dumps(
        {"preset": args.preset, "spec": str(spec), "engine": args.engine, "cores": os.cpu_count(),
         "ran": len(results), "wall_min": round(minutes, 2)}, indent=2))
    rep = report(out)
    print(f"study on {args.preset}: {len(results)} runs in {minutes:.1f} min; report in {rep}/report.md")
    return 1 if any("error" in r for r in results) else 0


def _add_engine_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", default="local", choices=["local", "ray"],
                   help="local worker processes, or Ray tasks (pip install 'pead[ray]') (default: local)")
    p.add_argument("--workers", type=int, default=None, help="local workers (default: cores // threads per run)")
    p.add_argument("--address", default=None, help="Ray cluster address, e.g. ray://head:10001 (default: a local Ray)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pead", description="Simulate and train PEAD assembly policies.")
    sub = parser.add_subparsers(dest="cmd", required=True)
    tr = sub.add_parser("train", help="train DDPG or PPO (6d, 3d, pead or custom stages); resumable")
    tr.add_argument("--algo", default="ddpg", choices=["ddpg", "ppo"], help="algorithm (default: ddpg)")
    tr.add_argument("--resume", metavar="DIR", default="",
                    help="continue the run in DIR from its last checkpoint with its saved settings")
    _add_dataclass_args(tr, TrainConfig)
    tr.epilog = "--env takes key=value pairs of the task config: `pead config` lists every key."
    sub.add_parser("config", help="every task config key with its unit, bound, paper default and doc")
    demo = sub.add_parser("demo", help="a short PEAD-DDPG run on the paper task (about 25 s), then its evaluation")
    demo.add_argument("--out", default="runs/demo", help="run directory (default: runs/demo)")
    demo.add_argument("--episodes", type=int, default=80, help="episodes to train (default: 80)")
    demo.add_argument("--extend-at", type=int, default=40, help="extension episode (default: 40)")
    demo.add_argument("--eval-episodes", type=int, default=32, help="held-out test episodes (default: 32)")
    ev = sub.add_parser("eval", help="a run vs fixed K̂ and its untrained policy: held-out seeds and corner errors")
    ev.add_argument("run_dir", help="run directory holding config.json and checkpoint.pt")
    ev.add_argument("--preset", default=None, choices=PRESETS, help="task preset (default: the run's)")
    ev.add_argument("--episodes", type=int, default=100, help="held-out test episodes (default: 100)")
    _add_record_args(ev)
    rc = sub.add_parser("record", help="a constant action's (fixed K̂: 0) corner episodes as a Rerun recording or gifs")
    rc.add_argument("--action", default="0,0,0,0,0,0", help="six correction factors (default: fixed K̂)")
    rc.add_argument("--preset", default="paper", choices=PRESETS, help="task preset (default: paper)")
    rc.add_argument("--env", default="", help="env config overrides, key=value,... (see `pead config`)")
    _add_record_args(rc)
    sw = sub.add_parser("sweep", help="run a TOML sweep spec (grid over algo, mode, seeds, hyperparameters)")
    sw.add_argument("spec", help="TOML spec (see pead.sweep and experiments/)")
    sw.add_argument("--out", required=True, help="sweep directory; re-running skips finished runs")
    sw.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a setting in every run, e.g. --set preset=hard (repeatable)")
    _add_engine_args(sw)
    rp = sub.add_parser("report", help="tables, Fig. 6 curves, Table I times and claim verdicts of a sweep")
    rp.add_argument("sweep_dir", help="a directory written by pead sweep")
    default_spec = Path(__file__).resolve().parents[2] / "experiments" / "paper.toml"
    rr = sub.add_parser("reproduce", help="the paper's study (Fig. 6, Table I, Fig. 7/8) on one preset, then its report")
    rr.add_argument("--preset", default="paper", choices=PRESETS, help="task preset (default: paper)")
    rr.add_argument("--spec", default=str(default_spec), help=f"study spec (default: {default_spec.name})")
    rr.add_argument("--out", default="", help="sweep directory (default: runs/reproduce-PRESET)")
    _add_engine_args(rr)
    args = parser.parse_args(argv)
    commands = {"train": _train, "eval": _eval, "demo": _demo, "sweep": _sweep, "report": _report_cmd,
                "reproduce": _reproduce, "config": _config, "record": _record}
    return commands[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
