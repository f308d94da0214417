"""Where `paper-edge`'s best constant 6-D action lies (docs/pead.md, "PPO on the edge plant"):
it, fixed K̂, it played with white noise of a few σ, and it with one gain moved, each on the
100 held-out episodes that the learners' seeds 0–4 test (10 000 … 10 099).

    .venv/bin/python scripts/edge_landscape.py      # about 2 min on 2 cores
"""

from __future__ import annotations

import numpy as np

from pead.study.evaluation import constant_policy, run_episodes

BEST = np.array([0.236, 0.407, 0.800, 0.665, 0.800, -0.301])  # scripts/learners_table.py's BEST_6D


def noisy(a: np.ndarray, sigma: float, seed: int = 0):
    rng = np.random.default_rng(seed)
    return lambda obs: np.clip(a + sigma * rng.standard_normal((len(obs), 6)), -0.8, 0.8)


def moved(j: int | slice, value: float) -> np.ndarray:
    a = BEST.copy()
    a[j] = value
    return a


def main() -> None:
    cases = [("best", constant_policy(BEST)), ("fixed K̂ (a = 0)", constant_policy(np.zeros(6)))]
    cases += [(f"best + white N(0, {s}²)", noisy(BEST, s)) for s in (0.1, 0.2, 0.37)]
    cases += [(f"best, a_yaw {g}", constant_policy(moved(5, g))) for g in (-0.6, -0.45, -0.15, 0.0, 0.15)]
    cases += [(f"best, a_{n} 0", constant_policy(moved(j, 0.0))) for j, n in enumerate("xyz")]
    cases += [("best, a_roll = a_pitch = 0.2", constant_policy(moved(slice(3, 5), 0.2)))]
    for name, pol in cases:
        r = run_episodes(pol, "paper-edge", 100, 10_000, 1)
        print(f"{name:30s} reward {r['reward']:7.2f}  success {r['success'] * 100:5.1f} %", flush=True)


if __name__ == "__main__":
    main()
