"""Control steps/s of AssemblyVecEnv.step beside the pure-Rust VecSim for the same work.

    cargo build --release -p pead-sim --example throughput
    .venv/bin/python benches/vec_throughput.py [--envs 1,8,32,128] [--rounds 3] [--steps N]

Same seeds (env i: seed i), zero actions, NEXT_STEP autoreset steps included. Ends with one
JSON line: ``vec_ctrl_steps_per_s`` (32 envs, 2 threads), ``python_overhead_pct`` (32 envs,
2 threads), and every measured pair.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import time
from pathlib import Path

import numpy as np

from pead import AssemblyVecEnv

RUST = Path(__file__).resolve().parents[1] / "target" / "release" / "examples" / "throughput"


def batch_steps(n: int) -> int:
    """Enough batch steps for ~1 s of work at ~250 control steps/s per thread."""
    return max(3, 250 // n)


def python_rate(n: int, threads: int, steps: int) -> float:
    env = AssemblyVecEnv(num_envs=n, threads=threads)
    env.reset(seed=list(range(n)))
    zeros = np.zeros((n, 6), np.float32)
    t = time.perf_counter()
    for _ in range(steps):
        env.step(zeros)
    rate = steps * n / (time.perf_counter() - t)
    env.close()
    return rate


def rust_rate(n: int, threads: int, steps: int) -> float:
    out = subprocess.run(
        [str(RUST), "--vec-only", "--envs", str(n), "--threads", str(threads), "--steps", str(steps)],
        capture_output=True, text=True, check=True,
    ).stdout
    return float(json.loads(out.strip().splitlines()[-1])["ctrl_steps_per_s"])


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--envs", default="1,8,32,128", help="batch sizes (default 1,8,32,128; the headline is 32's)")
    p.add_argument("--rounds", type=int, default=3, help="interleaved rounds, best kept (default 3)")
    p.add_argument("--steps", type=int, default=0, help="batch steps per measurement (default: ~1 s of work)")
    args = p.parse_args()
    sizes = [int(n) for n in args.envs.split(",")]
    rows = []
    print(f"{'envs':>5} {'threads':>7} {'python/s':>10} {'rust/s':>10} {'overhead %':>10}")
    for n in sizes:
        for threads in (1, 2):
            steps = args.steps or batch_steps(n)
            # Best of three, interleaved, so machine noise hits both sides alike.
            py = rs = 0.0
            for _ in range(args.rounds):
                py = max(py, python_rate(n, threads, steps))
                rs = max(rs, rust_rate(n, threads, steps))
            over = 100.0 * (rs - py) / rs
            rows.append({"envs": n, "threads": threads, "python": round(py, 1), "rust": round(rs, 1), "overhead_pct": round(over, 2)})
            print(f"{n:>5} {threads:>7} {py:>10.1f} {rs:>10.1f} {over:>10.2f}")
    head = 32 if 32 in sizes else max(sizes)  # the headline batch
    r32 = {r["threads"]: r for r in rows if r["envs"] == head}
    print(json.dumps({
        "envs": head,
        "vec_ctrl_steps_per_s": r32[2]["python"],
        "python_overhead_pct": r32[2]["overhead_pct"],
        "speedup_2t_32envs": round(r32[2]["python"] / r32[1]["python"], 3),
        "rows": rows,
    }))


if __name__ == "__main__":
    main()
