"""Fixed K̂ and the best constant actions of a preset on a sweep's held-out seeds, so trained
groups can be compared with them paired by seed. A sweep run of seed s with E eval episodes
tests seeds 10 000 + E·s + i (``pead.learn.settings.held_out_seed``): seeds 0-4 × 20 episodes
are 10 000 … 10 099, the episodes below.

    .venv/bin/python scripts/constant_baselines.py paper "-0.337,0.400,0.800" "-0.722,-0.327,-0.800,0.506,0.800,0.800"

The constant actions are `action_search`'s (docs/physics.md): a 3-D one (Δp, Δz, Δo, mapped
by the 3-D stage's extension) and a 6-D one."""

from __future__ import annotations

import json
import sys

import numpy as np

from pead._native import ActionMapping
from pead.learn.settings import held_out_seed
from pead.study.evaluation import fixed_k_hat, run_episodes


def constant(action_6d: np.ndarray):
    return lambda obs: np.tile(action_6d, (len(obs), 1))


def main() -> None:
    preset, a3, a6 = sys.argv[1], np.array(eval(f"[{sys.argv[2]}]")), np.array(eval(f"[{sys.argv[3]}]"))
    seeds, episodes = int(sys.argv[4]) if len(sys.argv) > 4 else 5, 20
    e = np.asarray(ActionMapping("3d").extension)  # 3×6: a_6d = a_3d · E (a_x = a_y, α = β = γ)
    policies = {"fixed_k_hat": fixed_k_hat, "best_3d": constant(a3 @ e), "best_6d": constant(a6)}
    out: dict[str, dict[str, float]] = {}
    for name, pol in policies.items():
        per = [run_episodes(pol, preset, episodes, held_out_seed(s, episodes), 1) for s in range(seeds)]
        r = np.array([p["reward"] for p in per])
        out[name] = {"reward": float(r.mean()), "se_over_seeds": float(r.std(ddof=1) / np.sqrt(len(r))),
                     "success": float(np.mean([p["success"] for p in per]))}
        print(f"{preset} {name}: held-out reward {r.mean():.3f} ± {out[name]['se_over_seeds']:.3f} (SE over "
              f"{seeds} seeds' means), success {100 * out[name]['success']:.1f} %")
    print(json.dumps({"preset": preset, **out}))


if __name__ == "__main__":
    main()
