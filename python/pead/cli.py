"""The ``pead`` command: ``pead train`` (DDPG in 6d / 3d / pead mode) and ``pead demo``."""

from __future__ import annotations

import argparse
import sys
from dataclasses import fields

import numpy as np


def _field_docs(cls: type) -> dict[str, str]:
    """The docstring under each dataclass field (Python keeps none at runtime)."""
    import ast
    import inspect
    import textwrap

    body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body  # type: ignore[attr-defined]
    docs = {}
    for stmt, nxt in zip(body, body[1:]):
        if isinstance(stmt, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant):
            docs[stmt.target.id] = str(nxt.value.value)  # type: ignore[union-attr]
    return docs


CHOICES = {"mode": ["6d", "3d", "pead"], "preset": ["paper", "hard"], "device": ["cpu", "cuda", "auto"]}


def _add_dataclass_args(p: argparse.ArgumentParser, cls: type) -> None:
    docs = _field_docs(cls)
    for f in fields(cls):
        default = f.default
        p.add_argument(f"--{f.name.replace('_', '-')}", type=type(default), default=default,
                       choices=CHOICES.get(f.name), help=f"{docs.get(f.name, '')} (default: {default})")


def main(argv: list[str] | None = None) -> int:
    from pead.agents import ddpg, ppo
    from pead.agents.ddpg import TrainConfig

    parser = argparse.ArgumentParser(prog="pead", description="Simulate and train PEAD assembly policies.")
    sub = parser.add_subparsers(dest="cmd", required=True)
    tr = sub.add_parser("train", help="train DDPG in 6d, 3d or pead mode; writes progress.csv and reward.png")
    tr.add_argument("--algo", default="ddpg", choices=["ddpg", "ppo"], help="algorithm")
    _add_dataclass_args(tr, TrainConfig)
    demo = sub.add_parser("demo", help="a short PEAD-DDPG run on the paper task (about a minute)")
    demo.add_argument("--out", default="runs/demo")
    demo.add_argument("--episodes", type=int, default=80)
    demo.add_argument("--extend-at", type=int, default=40)
    ev = sub.add_parser("eval", help="a DDPG run vs fixed K̂ and an untrained actor on held-out seeds")
    ev.add_argument("run_dir", help="run directory holding checkpoint.pt")
    ev.add_argument("--preset", default="paper", choices=["paper", "hard"])
    ev.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args(argv)

    if args.cmd == "eval":
        from pead.evaluation import compare

        res = compare(args.run_dir, args.preset, args.episodes)
        print(f"{'policy':12s} {'reward':>8s} {'success':>8s} {'peak|F| N':>10s} {'peak|M| N·m':>12s} {'steps':>6s}")
        for name, r in res.items():
            print(f"{name:12s} {r['reward']:8.3f} {100 * r['success']:7.1f}% {r['peak_force_n']:10.2f} "
                  f"{r['peak_moment_nm']:12.3f} {r['steps']:6.1f}")
        return 0

    if args.cmd == "train":
        tc = TrainConfig(**{f.name: getattr(args, f.name) for f in fields(TrainConfig)})
    else:
        tc = TrainConfig(mode="pead", episodes=args.episodes, extend_at=args.extend_at, out=args.out)
    trainer = ppo.train if getattr(args, "algo", "ddpg") == "ppo" else ddpg.train
    rows = trainer(tc)
    last = rows[-max(1, len(rows) // 10):]
    print(f"{len(rows)} episodes in {rows[-1]['wall_time_s']:.1f} s "
          f"(optimisation {rows[-1]['opt_time_s']:.1f} s); last 10 %: reward "
          f"{np.mean([r['reward'] for r in last]):.3f}, success {100 * np.mean([r['success'] for r in last]):.0f} %")
    print(f"wrote {tc.out}/progress.csv and {tc.out}/reward.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
