"""DDPG update throughput, quiet and with another process keeping one core busy, and the
wall-clock of one default PEAD-DDPG run (300 episodes, extension at 150, 4 envs), ending with
one JSON line: ``ddpg_updates_per_s``, ``ddpg_updates_per_s_busy``, ``pead_ddpg_run_s``,
``pead_ddpg_opt_s``. Torch runs with the training default, ``TrainConfig.torch_threads``.

    .venv/bin/python benches/train_ddpg.py [--episodes 300] [--torch-threads N] [--updates-only]
    .venv/bin/python benches/train_ddpg.py --episodes 4 --updates 20     # the suite's tiny size
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch

from pead.agents.ddpg import DDPGAgent, DDPGConfig, train
from pead.learn.settings import TrainConfig


def updates_per_s(n: int = 2000) -> float:
    agent = DDPGAgent(12, 6, 0.8, DDPGConfig(buffer_size=10_000), seed=0)
    rng = np.random.default_rng(0)
    m = 5000
    agent.buffer.add(rng.normal(size=(m, 12)), rng.uniform(-0.8, 0.8, (m, 6)), rng.normal(size=m),
                     rng.normal(size=(m, 12)), np.zeros(m))
    for _ in range(50):
        agent.update(agent.buffer.sample(64))
    t = time.perf_counter()
    for _ in range(n):
        agent.update(agent.buffer.sample(64))
    return n / (time.perf_counter() - t)


def busy_updates_per_s(n: int = 2000) -> float:
    """Updates/s while a spinning process occupies one core, as on a shared machine."""
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.5)
        return updates_per_s(n)
    finally:
        spinner.kill()
        spinner.wait()


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--torch-threads", type=int, default=TrainConfig().torch_threads,
                   help="torch threads (default: the training default)")
    p.add_argument("--updates", type=int, default=2000, help="timed updates per measurement (default 2000)")
    p.add_argument("--updates-only", action="store_true", help="skip the PEAD-DDPG run")
    args = p.parse_args()
    torch.set_num_threads(args.torch_threads)
    ups = updates_per_s(args.updates)
    busy = busy_updates_per_s(args.updates)
    print(f"DDPG updates (batch 64, 32-unit nets, CPU, {torch.get_num_threads()} torch thread(s)): "
          f"{ups:.0f}/s quiet, {busy:.0f}/s with one core busy ({busy / ups:.2f}x)")
    if args.updates_only:
        print(json.dumps({"ddpg_updates_per_s": round(ups, 1), "ddpg_updates_per_s_busy": round(busy, 1),
                          "torch_threads": args.torch_threads}))
        return
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        rows = train(TrainConfig(mode="pead", episodes=args.episodes, extend_at=str(args.episodes // 2), out=d))
        wall = time.perf_counter() - t
    opt = rows[-1]["opt_time_s"]
    print(f"PEAD-DDPG, {args.episodes} episodes: {wall:.1f} s wall, {opt:.1f} s optimisation")
    print(json.dumps({"ddpg_updates_per_s": round(ups, 1), "ddpg_updates_per_s_busy": round(busy, 1),
                      "pead_ddpg_run_s": round(wall, 2),
                      "pead_ddpg_opt_s": round(opt, 2), "episodes": args.episodes}))


if __name__ == "__main__":
    main()
