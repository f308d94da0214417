"""The ``pead`` command: ``pead train`` (DDPG or PPO through 6d / 3d / pead or custom stages,
resumable), ``pead eval`` and ``pead demo``."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import fields
from pathlib import Path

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


def _train(args: argparse.Namespace) -> int:
    from pead.agents import ddpg, ppo
    from pead.agents.ddpg import TrainConfig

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
    from pead.evaluation import compare, summary_table

    res = compare(args.run_dir, args.preset, args.episodes)
    print(summary_table(res), end="")
    print(f"wrote {args.run_dir}/eval.json, eval.md, fig7_positive.png and fig8_negative.png")
    return 0


def _demo(args: argparse.Namespace) -> int:
    from pead.agents import ddpg
    from pead.agents.ddpg import TrainConfig
    from pead.evaluation import compare, summary_table

    tc = TrainConfig(mode="pead", episodes=args.episodes, extend_at=str(args.extend_at), out=args.out)
    rows = ddpg.train(tc)
    _report(rows, args.out)
    res = compare(args.out, episodes=args.eval_episodes)
    print(summary_table(res), end="")
    print(f"wrote {args.out}/eval.md and the corner plots")
    return 0


def main(argv: list[str] | None = None) -> int:
    from pead.agents.ddpg import TrainConfig

    parser = argparse.ArgumentParser(prog="pead", description="Simulate and train PEAD assembly policies.")
    sub = parser.add_subparsers(dest="cmd", required=True)
    tr = sub.add_parser("train", help="train DDPG or PPO (6d, 3d, pead or custom stages); resumable")
    tr.add_argument("--algo", default="ddpg", choices=["ddpg", "ppo"], help="algorithm (default: ddpg)")
    tr.add_argument("--resume", metavar="DIR", default="",
                    help="continue the run in DIR from its last checkpoint with its saved settings")
    _add_dataclass_args(tr, TrainConfig)
    demo = sub.add_parser("demo", help="a short PEAD-DDPG run on the paper task, then its evaluation")
    demo.add_argument("--out", default="runs/demo", help="run directory (default: runs/demo)")
    demo.add_argument("--episodes", type=int, default=80, help="episodes to train (default: 80)")
    demo.add_argument("--extend-at", type=int, default=40, help="extension episode (default: 40)")
    demo.add_argument("--eval-episodes", type=int, default=32, help="held-out test episodes (default: 32)")
    ev = sub.add_parser("eval", help="a run vs fixed K̂ and its untrained policy: held-out seeds and corner errors")
    ev.add_argument("run_dir", help="run directory holding config.json and checkpoint.pt")
    ev.add_argument("--preset", default=None, choices=["paper", "hard"], help="task preset (default: the run's)")
    ev.add_argument("--episodes", type=int, default=100, help="held-out test episodes (default: 100)")
    args = parser.parse_args(argv)
    return {"train": _train, "eval": _eval, "demo": _demo}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
