"""Soak benchmark: many control steps over many envs with random actions (autoreset), checking
that nothing goes non-finite, penetration stays bounded and memory stays flat. A benchmark,
not a test; ends with one JSON line.

    .venv/bin/python benches/soak.py [--steps 1000000 --envs 64 --threads 2]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from pead import AssemblyVecEnv


def rss_mb() -> float:
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * 4096 / 2**20


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=1_000_000, help="control steps in all (envs × batch steps)")
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    env = AssemblyVecEnv(num_envs=args.envs, threads=args.threads)
    rng = np.random.default_rng(args.seed)
    obs, _ = env.reset(seed=args.seed)
    batches = max(1, args.steps // args.envs)
    rss = [rss_mb()]
    nan = overloads = episodes = 0
    worst_pen = 0.0
    t = time.perf_counter()
    for k in range(batches):
        actions = rng.uniform(-0.8, 0.8, (args.envs, 6)).astype(np.float32)
        obs, reward, term, trunc, info = env.step(actions)
        nan += int((~np.isfinite(obs)).any(axis=1).sum() + (~np.isfinite(reward)).sum())
        live = ~info["autoreset"]
        worst_pen = max(worst_pen, float(info["max_penetration_um"][live].max(initial=0.0)))
        done = live & (term | trunc)
        episodes += int(done.sum())
        overloads += int((done & info["overload"]).sum())
        if (k + 1) % max(1, batches // 10) == 0:
            rss.append(rss_mb())
    wall = time.perf_counter() - t
    env.close()
    steps = batches * args.envs
    out = {"steps": steps, "envs": args.envs, "threads": args.threads, "wall_s": round(wall, 1),
           "ctrl_steps_per_s": round(steps / wall, 1), "episodes": episodes, "nan_count": nan,
           "worst_penetration_um": round(worst_pen, 3), "overloads": overloads,
           "rss_start_mb": round(rss[0], 1), "rss_first_tenth_mb": round(rss[1 if len(rss) > 1 else 0], 1),
           "rss_end_mb": round(rss[-1], 1),
           "rss_mb_by_decile": [round(r, 1) for r in rss]}
    print(f"{steps} control steps in {wall:.0f} s, {episodes} episodes, {nan} NaN, worst penetration "
          f"{worst_pen:.2f} µm, {overloads} overloads, RSS {out['rss_start_mb']} → "
          f"{out['rss_first_tenth_mb']} (first tenth) → {out['rss_end_mb']} MB")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
