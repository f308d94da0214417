"""Issue 22's table: every trained group of one or more sweeps beside fixed K̂ and the best
constant 6-D action on the same held-out episodes, paired by seed (a run of seed s tests
episodes 10 000 + E·s + i; the constants run on exactly those), with the one-sided t-tests of
``pead.study.stats``.

    .venv/bin/python scripts/learners_table.py runs/learners [more sweep dirs]
    .venv/bin/python scripts/learners_table.py --diagnostics runs/anchor   # the learning diagnostics

The best constant actions are ``action_search``'s (docs/physics.md, CMA-ES, 6-D space).
``--diagnostics`` prints instead, per group and as means over its seeds, the diagnostics of
``pead.learn.diagnostics`` in the first 10-episode window after the extension (6-D and 3-D
runs: after updates start) and in the last window of the run."""

from __future__ import annotations

import collections
import csv
import json
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from pead import agents
from pead.learn.settings import held_out_seed
from pead.study.evaluation import constant_policy, fixed_k_hat, run_episodes
from pead.study.stats import paired

BEST_6D = {"paper": [-0.722, -0.327, -0.800, 0.506, 0.800, 0.800],
           "paper-edge": [0.236, 0.407, 0.800, 0.665, 0.800, -0.301],
           "hard": [0.300, 0.350, 0.300, 0.800, 0.800, -0.400]}


#: The paper's budget per learner; a run of another length says so in its group's label.
PAPER_EPISODES = {"ppo": 1200, "ars": 1200}


def groups_of(roots: list[str]) -> dict[tuple, list[dict]]:
    """(algo, profile, preset, group label) → the summaries of its runs, each with its directory."""
    groups: dict[tuple, list[dict]] = collections.defaultdict(list)
    for root in roots:
        for f in sorted(Path(root).glob("runs/*/summary.json")):
            d = json.loads(f.read_text())
            d["dir"] = f.parent
            t = d["train"]
            mode = t["mode"] if t["mode"] != "pead" else f"pead @{t['extend_at']}"
            # What the run changed on top of its profile names its group.
            base = asdict(agents.get(d["algo"]).profile(t.get("profile", "paper")))
            # The whole config (config.json), not summary.json's "hyper": that holds only what
            # differs from the dataclass's defaults, so a run that set a profile's key back to
            # its default would be labelled as the profile.
            # A key the run's config lacks (it predates the key) had the dataclass default.
            full = {**asdict(agents.get(d["algo"]).profile("paper")),
                    **json.loads((f.parent / "config.json").read_text()).get(d["algo"], d["hyper"])}
            extra = ", ".join(f"{k} {v}" for k, v in sorted(full.items()) if k in base and base[k] != v)
            if t["episodes"] != PAPER_EPISODES.get(d["algo"], 300):
                extra = ", ".join(filter(None, [f"{t['episodes']} episodes", extra]))
            groups[(d["algo"], t.get("profile", ""), t["preset"], mode + (f" ({extra})" if extra else ""))].append(d)
    return groups


def _window(rows: list[dict], after: int) -> dict[str, float]:
    """The first row at or after episode ``after`` whose diagnostics window has closed."""
    for r in rows:
        if int(r["episode"]) >= after and r.get("q_mean"):
            return {k: float(r[k]) if r.get(k) else float("nan")
                    for k in ("q_mean", "return_to_go_mean", "q_return_corr", "saturation_max", "unexpressed_grad")}
    return {}


def _mean(values: list[float]) -> str:
    finite = [v for v in values if np.isfinite(v)]
    return f"{np.mean(finite):.2f}" if finite else "–"


def diagnostics(groups: dict[tuple, list[dict]]) -> None:
    print("| learner (profile) | preset | group | first window: Q / return-to-go (corr), saturation, ∂Q/∂a outside F "
          "| last window: the same |")
    print("|---|---|---|---|---|")
    for (algo, profile, preset, mode), runs in sorted(groups.items()):
        cells = []
        for which in ("first", "last"):
            ws = []
            for d in runs:
                rows = list(csv.DictReader((d["dir"] / "progress.csv").open()))
                t = d["train"]
                hyper = {**asdict(agents.get(algo).profile(profile or "paper")), **d["hyper"]}
                start = int(t["extend_at"]) if t["mode"] == "pead" else hyper.get("learning_starts_episode", 0)
                # Rows repeat the last closed window: the first one wholly after `start` closes 10 later.
                ws.append(_window(rows, start + 10) if which == "first" else _window(rows[-1:], 0))
            m = {k: _mean([w[k] for w in ws]) for k in ws[0]} if all(ws) else {}
            cells.append(f"{m['q_mean']} / {m['return_to_go_mean']} ({m['q_return_corr']}), "
                         f"{m['saturation_max']}, {m['unexpressed_grad']}" if m else "–")
        print(f"| {algo} ({profile}) | `{preset}` | {mode} | {cells[0]} | {cells[1]} |")


def main() -> None:
    roots = [a for a in sys.argv[1:] if a != "--diagnostics"]
    groups = groups_of(roots)
    if "--diagnostics" in sys.argv[1:]:
        diagnostics(groups)
        return
    cache: dict[tuple, tuple[float, float]] = {}

    def baseline(name: str, preset: str, seed: int, episodes: int) -> tuple[float, float]:
        key = (name, preset, seed, episodes)
        if key not in cache:
            pol = fixed_k_hat if name == "fixed" else constant_policy(BEST_6D[preset])
            r = run_episodes(pol, preset, episodes, held_out_seed(seed, episodes), 1)
            cache[key] = (r["reward"], r["success"])
        return cache[key]

    print("| learner (profile) | preset | group | held-out reward (mean ± SE, seeds) | success | vs fixed K̂: diff [90 % CI], p | vs best constant 6-D: diff [90 % CI], p |")
    print("|---|---|---|---|---|---|---|")
    for (algo, profile, preset, mode), runs in sorted(groups.items()):
        runs.sort(key=lambda d: d["train"]["seed"])
        r = np.array([d["eval"]["held_out"]["trained"]["reward"] for d in runs])
        s = np.mean([d["eval"]["held_out"]["trained"]["success"] for d in runs])
        n_ep = runs[0]["eval"]["held_out"]["trained"]["episodes"]
        fixed = np.array([baseline("fixed", preset, d["train"]["seed"], n_ep)[0] for d in runs])
        # The best constant is known for the three named plants only (action_search's BEST_6D).
        best = (np.array([baseline("best", preset, d["train"]["seed"], n_ep)[0] for d in runs])
                if preset in BEST_6D else None)
        cells = ["–"] * 2
        for i, ref in enumerate((fixed, best)):
            if ref is not None:
                c = paired(r, ref)
                cells[i] = f"{c.diff:+.2f} [{c.ci[0]:+.2f}, {c.ci[1]:+.2f}], p {c.p:.3f}: {c.verdict}"
        se = r.std(ddof=1) / np.sqrt(len(r)) if len(r) > 1 else float("nan")
        print(f"| {algo} ({profile}) | `{preset}` | {mode} | {r.mean():.2f} ± {se:.2f} ({len(r)}) | {100 * s:.0f} % | {cells[0]} | {cells[1]} |")
    # The learners issue's bar "PEAD at least its own 3-D group": every other group against the
    # 3-D group of its learner, profile and plant, paired by seed.
    for (algo, profile, preset, mode), runs in sorted(groups.items()):
        own = {d["train"]["seed"]: d for d in groups.get((algo, profile, preset, "3d"), [])}
        common = sorted(d["train"]["seed"] for d in runs if d["train"]["seed"] in own) if mode != "3d" else []
        if len(common) >= 2:
            by_seed = {d["train"]["seed"]: d for d in runs}
            held = lambda d: d["eval"]["held_out"]["trained"]["reward"]  # noqa: E731
            c = paired([held(by_seed[sd]) for sd in common], [held(own[sd]) for sd in common])
            print(f"{algo} ({profile}) `{preset}` {mode} vs its 3d, seeds {common}: "
                  f"{c.diff:+.2f} [{c.ci[0]:+.2f}, {c.ci[1]:+.2f}], p {c.p:.3f}: {c.verdict}")
    for preset in sorted({k[2] for k in groups}):
        seeds = sorted({d["train"]["seed"] for k, v in groups.items() if k[2] == preset for d in v})
        for name in ("fixed", "best") if preset in BEST_6D else ("fixed",):
            vals = [baseline(name, preset, sd, 20) for sd in seeds]
            print(f"`{preset}` {'fixed K̂' if name == 'fixed' else 'best constant 6-D'}: "
                  f"{np.mean([v[0] for v in vals]):.2f}, success {100 * np.mean([v[1] for v in vals]):.0f} % (seeds {seeds})")


if __name__ == "__main__":
    main()
