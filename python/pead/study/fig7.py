"""The paper's test episode (initial error
[+0.2 mm ×3, +0.5° ×3], Fig. 7) under the fixed-K̂ compliance controller and under a constant
Δo = +0.8, plotted in the Fig. 7 layout, plus a 20-episode summary of both.

    python -m pead.study.fig7 --out runs/fig7 [--preset hard]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from pead import _native
from pead.config import PeadConfig
from pead.study import evaluation
from pead.study.evaluation import CORNERS
from pead.viz import plot_episode

POLICIES = {"fixed K̂": np.zeros(6), "Δo = +0.8": np.array([0, 0, 0, 0.8, 0.8, 0.8])}


def constant_episode(preset: str, action: np.ndarray, error: np.ndarray = CORNERS["fig7_positive"]) -> np.ndarray:
    """(T, 12) observations of one episode from a fixed initial error under a constant action."""
    return evaluation.corner_episode(evaluation.constant_policy(action), PeadConfig.preset(preset), error)[0]


def summary(preset: str, action: np.ndarray, episodes: int = 20) -> dict[str, float]:
    """``evaluation.run_episodes`` of the constant action on seeds 1000 + i."""
    return evaluation.run_episodes(evaluation.constant_policy(action), preset, episodes, seed=1000)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="runs/fig7", help="output directory")
    p.add_argument("--preset", default="paper", choices=_native.preset_names())
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    axes: Any = None
    results = {}
    for name, action in POLICIES.items():
        axes = plot_episode(constant_episode(args.preset, action), axes=axes, label=name)
        results[name] = summary(args.preset, action)
    fig = np.ravel(axes)[0].figure
    fig.suptitle(f"{args.preset}: initial error [+0.2 mm ×3, +0.5° ×3], fixed K̂ vs Δo = +0.8")
    fig.tight_layout()
    fig.savefig(out / "episode.png", dpi=100)
    (out / "summary.json").write_text(json.dumps(results, indent=2))
    for name, r in results.items():
        print(f"{name:10s} return {r['reward']:7.3f}  success {100 * r['success']:5.1f} %  peak |F| {r['peak_force_n']:6.2f} N")
    print(f"wrote {out / 'episode.png'} and {out / 'summary.json'}")


if __name__ == "__main__":
    main()
