"""The study's held-out table, one row per plant × learner (profile): 3-D, 6-D and PEAD at the
paper's extension point, beside fixed K̂ on the plant's test episodes, condensed from the
report's "Training" table (docs/results.md).

    .venv/bin/python scripts/study_table.py [runs/study-v03/report/report.md]
    .venv/bin/python scripts/study_table.py --claims [runs/study-v03/report/summary.md]

With ``--claims``: one line per claim of the summary (``pead reproduce --summary``), the plants ×
learners where it holds and where it does not hold with each difference and its 90 % interval,
and the ties' count and range.

Without it, a cell is a group's pooled held-out reward and success. A mode with fewer seeds
than its row has them in brackets. Fixed K̂ is pooled over the plant's most-seeded episodes, and
a row with fewer seeds says so.
"""
from __future__ import annotations

import sys
from pathlib import Path

from pead import _native

#: The paper's extension points (issue 25: "at the paper's extension points").
PEAD = {"ddpg": "pead @150", "td3": "pead @150", "sac": "pead @150", "ppo": "pead @800", "ars": "pead @800"}
ALGOS = ("ddpg", "ppo", "td3", "sac", "ars")
CORE = ("paper", "paper-edge", "hard")


def training_rows(report: str) -> list[dict[str, str]]:
    """The report's "Training" table as dicts keyed by its header."""
    lines = report.split("## Training", 1)[1].split("\n## ", 1)[0].splitlines()
    table = [ln for ln in lines if ln.startswith("|")]
    head = [c.strip() for c in table[0].strip("|").split("|")]
    return [dict(zip(head, (c.strip() for c in ln.strip("|").split("|")))) for ln in table[2:]]


def claim_lines(summary: str) -> list[str]:
    """Per claim section of the summary: "claim: holds on n (cell diff [CI], …); tie on m (diffs
    lo … hi); does not hold on k (…)"."""
    out = []
    for block in summary.split("\n### ")[1:]:
        name, *lines = block.splitlines()
        by: dict[str, list[tuple[str, str, float]]] = {}
        for ln in lines:
            cols = [c.strip() for c in ln.strip("|").split("|")] if ln.startswith("| ") else []
            if len(cols) != 6 or cols[0] == "plant":
                continue
            diff = cols[4].split(";")[0]
            by.setdefault(cols[3], []).append((f"{cols[0]} {cols[1]}", diff, float(diff.split()[0].rstrip(","))))
        parts = []
        for verdict in ("holds", "does not hold"):
            cells = sorted(by.get(verdict, []), key=lambda c: -abs(c[2]))
            if cells:
                parts.append(f"**{verdict}** on {len(cells)}: " + ", ".join(f"{c} {d}" for c, d, _ in cells))
        ties = [v for verdict, cs in by.items() if verdict.startswith("tie") for _, _, v in cs]
        if ties:
            parts.append(f"tie on {len(ties)} ({min(ties):+.2f} … {max(ties):+.2f})")
        out.append(f"- *{name}*: " + "; ".join(parts) + ".")
    return out


def main(argv: list[str]) -> int:
    if argv[:1] == ["--claims"]:
        path = Path(argv[1] if len(argv) > 1 else "runs/study-v03/report/summary.md")
        print("\n".join(claim_lines(path.read_text())))
        return 0
    path = Path(argv[0] if argv else "runs/study-v03/report/report.md")
    rows = training_rows(path.read_text())
    fixed = {r["preset"]: r for r in rows if r["algo"] == "fixed K̂"}
    cells: dict[tuple[str, str, str], dict[str, dict[str, str]]] = {}
    for r in rows:
        plant, _, profile = r["preset"].partition(" [")
        if r["algo"] not in ALGOS or "+" in plant:
            continue
        if r["stages"] in ("3d", "6d", PEAD[r["algo"]]):
            mode = "pead" if r["stages"].startswith("pead") else r["stages"]
            cells.setdefault((plant, r["algo"], profile.rstrip("]") or "paper"), {})[mode] = r
    # The report's plant order (pead.study.report.PRESETS), the cited cell first.
    order = list(CORE) + [p for p in _native.preset_names() if p not in CORE]
    order += sorted({p for p, _, _ in cells} - set(order))
    print("| plant | learner (profile) | seeds | 3-D | 6-D | PEAD | fixed K̂ |")
    print("|---|---|---|---|---|---|---|")
    for (plant, algo, profile) in sorted(cells, key=lambda k: (order.index(k[0]), ALGOS.index(k[1]), k[2])):
        group = cells[(plant, algo, profile)]
        seeds = max(int(g["seeds"]) for g in group.values())
        most = max(int(g["seeds"]) for (p, _, _), gs in cells.items() if p == plant for g in gs.values())

        def cell(mode: str) -> str:
            g = group.get(mode)
            if g is None:
                return "–"
            n = f" ({g['seeds']})" if int(g["seeds"]) != seeds else ""
            return f"{float(g['test reward']):.2f}, {g['test success']}{n}"

        f = fixed.get(plant)
        fk = f"{float(f['test reward']):.2f}, {f['test success']}" if f else "–"
        note = "" if seeds == most else f" (seeds 0–{most - 1})"
        print(f"| `{plant}` | {algo.upper()} ({profile}) | {seeds} | {cell('3d')} | {cell('6d')} | "
              f"{cell('pead')} | {fk}{note} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
