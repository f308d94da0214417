"""``pead report SWEEP_DIR``: aggregates a sweep's runs into tables (CSV + Markdown), the
paper's Fig. 6 reward curves (mean over seeds with the min–max band), Table I times, the
Fig. 7/8 corner episodes and a verdict per claim of the paper.

Metrics, per run and then mean ± std over seeds:
- final reward: mean episode reward over the last 10 % of episodes;
- mean reward: mean episode reward over all episodes, the area under the curve. The claims use
  it for data-efficiency: it rewards a curve that rises early and stays up, and stays defined
  when a curve starts high and dips, as DDPG's do once updates start;
- episodes to 90 % of final: first episode where the 10-episode moving mean reaches 0.9 × the
  final reward (degenerate when the first episodes already score 90 % of the final);
- episodes to 90 % of gain: where the moving mean first covers 90 % of the way from its first
  value to the final reward (undefined when the curve ends no higher than it started);
- times: optimisation + extension (the paper's Table I) and wall-clock;
- test episodes: success, peak |F| and |M| pooled over the seeds' held-out episodes.

Per group the report also gives the IQM of the final, mean and test reward with stratified-
bootstrap 95 % intervals, and per claim a verdict by one rule (a one-sided t-test at α = 0.05)
with the probability of improvement: both are ``pead.study.stats``, which defines them.

Last comes issue 25's summary across plants (``plants_summary``, also report/summary.md): per
claim, where it holds, ties and fails over plants × learners. ``study_summary`` gives it alone,
over one sweep directory or several (``pead reproduce --summary``).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from pead._native import preset_names
from pead.agents import ALGOS
from pead.errors import ConfigError
from pead.learn.rundir import RunDir, final_reward
from pead.study.evaluation import CORNERS, corner_episode, fixed_k_hat, load_policy, run_episodes
from pead.study.records import Group, GroupKey, RunRecord, Task, group_of
from pead.study.stats import ALPHA, FAILS, HOLDS, NA, REPS, SEED, TIE, Comparison, Interval, expected_by_chance, iqm, \
    paired, probability_of_improvement, welch
from pead.study.sweep import run_summaries
from pead.viz import plot_episode

SMOOTH = 10
PRESETS = preset_names()


def _smooth(x: np.ndarray) -> np.ndarray:
    if len(x) < SMOOTH:
        return x.copy()
    return np.convolve(x, np.ones(SMOOTH) / SMOOTH, mode="valid")


def run_metrics(reward: np.ndarray) -> dict[str, float]:
    """Final reward and the two data-efficiency measures of one run's reward curve."""
    final = final_reward(reward)
    m = _smooth(reward)
    offset = SMOOTH - 1 if len(reward) >= SMOOTH else 0  # m[j] averages episodes j+1 … j+SMOOTH
    reach = np.flatnonzero(m >= 0.9 * final) if final > 0 else np.array([], int)
    # No gain (the curve ends at or below where it started) leaves the measure undefined, not 0.
    gain = np.flatnonzero(m >= m[0] + 0.9 * (final - m[0])) if final > m[0] else np.array([], int)
    return {"final_reward": final, "mean_reward": float(reward.mean()),
            "episodes_to_90pct_final": float(reach[0] + offset + 1) if len(reach) else float("nan"),
            "episodes_to_90pct_gain": float(gain[0] + offset + 1) if len(gain) else float("nan")}


def aggregate(sweep_dir: str | Path, *more: str | Path) -> dict[GroupKey, Group]:
    """Per group: the runs' curves, metrics and evaluations, over one sweep directory or several
    (``more``: a group takes its seeds from all of them; a run found twice, by name, counts once,
    from the first directory that has it)."""
    groups: dict[GroupKey, Group] = {}
    seen: set[str] = set()
    physics: dict[GroupKey, dict[str, str]] = {}
    for where, s in ((Path(d), s) for d in (sweep_dir, *more) for s in run_summaries(d)):
        if s.name in seen:
            continue
        seen.add(s.name)
        rd = RunDir(where / "runs" / s.name)
        made_on = physics.setdefault(group_of(s), {})
        made_on.setdefault(rd.physics() or "unrecorded", s.name)
        if len(made_on) > 1:  # one statistic over two simulators is no statistic
            (a, ra), (b, rb) = list(made_on.items())[:2]
            raise ConfigError(f"{ra} and {rb} differ only in their seed but were made on different physics "
                              f"({a}, {b}): rerun the older ones, or report them apart")
        reward = rd.progress()["reward"]
        m = run_metrics(reward)
        m.update(opt_ext_time_s=s.opt_time_s + s.extension_time_s, wall_time_s=s.wall_time_s,
                 extension_time_s=s.extension_time_s)
        seed = int(s.train["seed"])
        groups.setdefault(group_of(s), Group([])).runs.append(RunRecord(s.name, seed, reward, m, s.eval))
    for g in groups.values():
        g.runs.sort(key=lambda r: r.seed)
        g.metrics = {k: _mean_std([r.metrics[k] for r in g.runs]) for k in
                     ("final_reward", "mean_reward", "episodes_to_90pct_final", "episodes_to_90pct_gain", "opt_ext_time_s",
                      "wall_time_s", "extension_time_s")}
        ev = [r.eval["held_out"]["trained"] for r in g.runs]
        n = sum(e["episodes"] for e in ev)
        g.test = {k: sum(e[k] * e["episodes"] for e in ev) / n for k in
                  ("success", "peak_force_n", "peak_moment_nm", "mean_force_n", "reward")}
        g.test["episodes"] = n
    return groups


def _mean_std(v: list[float]) -> tuple[float, float]:
    a = np.asarray(v, float)
    a = a[np.isfinite(a)]
    return (float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else 0.0) if len(a) else (float("nan"), 0.0)


def _pm(ms: tuple[float, float], fmt: str = ".2f") -> str:
    return f"{ms[0]:{fmt}} ± {ms[1]:{fmt}}" if np.isfinite(ms[0]) else "—"


def _peads(groups: dict[GroupKey, Group], algo: str, task: Task) -> list[GroupKey]:
    """The PEAD groups of one algorithm and task, by extension point."""
    return sorted((k for k in groups if k.algo == algo and k.stages == "pead" and k.task == task),
                  key=lambda k: k.first_extension)


def main_pead(groups: dict[GroupKey, Group], algo: str, task: Task) -> GroupKey | None:
    """The PEAD group of the main comparison: most seeds, then the middle extension point."""
    keys = _peads(groups, algo, task)
    if not keys:
        return None
    most = max(groups[k].seeds for k in keys)
    best = [k for k in keys if groups[k].seeds == most]
    return best[len(best) // 2]


def _metric(g: Group, key: str) -> list[float]:
    return [r.metrics[key] for r in g.runs]


def claims(groups: dict[GroupKey, Group], fixed: dict[Task, dict[int, dict[str, float]]]) -> list[dict[str, Any]]:
    """The paper's claims, each comparing the groups it names, with values, a verdict by the one
    rule (``pead.study.stats``: Welch's t-test between groups of seeds, the paired one where seeds
    share test episodes) and the probability of improvement. ``fixed`` holds fixed K̂'s held-out
    statistics per task and test seed, so the force claims pair each trained run with fixed K̂ on
    that run's own test episodes. Each row is the table's text (``claim`` … ``verdict``) and, for
    the summary across plants, ``name`` (the claim without its algorithm and task), ``algo``,
    ``task``, ``test`` (the ``Comparison``) and ``poi`` (the ``Interval``)."""
    out = []
    for algo, task in sorted({(k.algo, k.task) for k in groups}):
        g3, g6 = groups.get(GroupKey(algo, "3d", "", task)), groups.get(GroupKey(algo, "6d", "", task))
        pk = main_pead(groups, algo, task)
        gp = groups.get(pk) if pk else None
        tag = f"{algo.upper()} ({task.label})"

        def add(claim: str, metric: str, values: str, a: list[float], b: list[float], sign: float,
                is_paired: bool = False) -> None:
            """One claim that a's seeds beat b's (``sign`` −1: lower is better)."""
            test: Comparison = (paired if is_paired else welch)(a, b, sign)
            poi: Interval = probability_of_improvement(a, b, sign)
            out.append({"claim": f"{tag}: {claim}", "metric": metric, "values": values,
                        "difference": test.describe(), "p_improvement": poi.describe(".2f"),
                        "verdict": test.verdict, "name": claim, "algo": algo, "task": task, "test": test,
                        "poi": poi})

        def between(claim: str, a: Group | None, b: Group | None, names: str, key: str, sign: float,
                    label: str, unit: str = "", fmt: str = ".2f") -> None:
            if a is None or b is None:
                return
            (ma, sa), (mb, sb) = a.metrics[key], b.metrics[key]
            add(claim, f"{label}, {names}", f"{ma:{fmt}} ± {sa:{fmt}} vs {mb:{fmt}} ± {sb:{fmt}}{unit}",
                _metric(a, key), _metric(b, key), sign)

        speed, final = "mean training reward over all episodes (area under the curve)", "final reward"
        between("3-D converges faster than 6-D", g3, g6, "3-D vs 6-D", "mean_reward", 1, speed)
        between("6-D reaches a higher final reward than 3-D", g6, g3, "6-D vs 3-D", "final_reward", 1, final)
        between("PEAD converges faster than 6-D", gp, g6, "PEAD vs 6-D", "mean_reward", 1, speed)
        between("PEAD reaches a higher final reward than 6-D", gp, g6, "PEAD vs 6-D", "final_reward", 1, final)
        between("PEAD reaches a higher final reward than 3-D", gp, g3, "PEAD vs 3-D", "final_reward", 1, final)
        between("PEAD costs less optimisation time than 6-D (Table I)", gp, g6, "PEAD vs 6-D", "opt_ext_time_s", -1,
                "optimisation + extension time", " s", ".1f")
        # The same claims on the deterministic policies: groups of one seed share test episodes.
        def tested(claim: str, a: Group | None, b: Group | None, names: str) -> None:
            if a is None or b is None:
                return
            ra, rb = ({r.eval["seed"]: r.eval["held_out"]["trained"]["reward"] for r in g.runs} for g in (a, b))
            common = sorted(set(ra) & set(rb))
            add(claim, f"test reward, {names}, paired by seed ({len(common)} seeds)",
                f"{np.mean([ra[k] for k in common]):.2f} vs {np.mean([rb[k] for k in common]):.2f}",
                [ra[k] for k in common], [rb[k] for k in common], 1, is_paired=True)

        tested("6-D's policy scores higher than 3-D's on the test episodes", g6, g3, "6-D vs 3-D")
        tested("PEAD's policy scores higher than 6-D's on the test episodes", gp, g6, "PEAD vs 6-D")
        tested("PEAD's policy scores higher than 3-D's on the test episodes", gp, g3, "PEAD vs 3-D")
        if gp is None or task not in fixed:
            continue
        tr = [r.eval["held_out"]["trained"]["reward"] for r in gp.runs]
        fk = [fixed[task][r.eval["seed"]]["reward"] for r in gp.runs]
        add("the trained PEAD policy scores higher than fixed K̂ on the test episodes",
            "test reward, PEAD vs fixed K̂ on the same episodes (paired)", f"{np.mean(tr):.2f} vs {np.mean(fk):.2f}",
            tr, fk, 1, is_paired=True)
        runs = gp.runs
        base = [fixed[task][r.eval["seed"]] for r in runs]
        for key, what, unit, fmt in (("peak_force_n", "peak |F|", "N", ".2f"), ("peak_moment_nm", "peak |M|", "N·m", ".3f")):
            tr = [r.eval["held_out"]["trained"][key] for r in runs]
            fk = [b[key] for b in base]
            add(f"the trained policy has a lower {what} than fixed K̂",
                f"{what} {unit}, mean of each seed's {runs[0].eval['held_out']['trained']['episodes']} test "
                f"episodes, PEAD vs fixed K̂ on the same episodes (paired)",
                f"{np.mean(tr):{fmt}} vs {np.mean(fk):{fmt}} {unit}", tr, fk, -1, is_paired=True)
        neg = [r.eval["corners"]["fig8_negative"] for r in runs]
        ok = [float(c["trained"]["success"]) for c in neg]
        fixed_ok = float(neg[0]["fixed_k_hat"]["success"])
        pf = np.mean([c["trained"]["peak_force_n"] for c in neg])
        add("succeeds at the negative corner error, where fixed K̂ fails (Fig. 8)",
            "success at [−0.2 mm ×3, −0.5° ×3], PEAD (fraction of seeds) vs fixed K̂; peak |F|",
            f"{100 * np.mean(ok):.0f} % vs {100 * fixed_ok:.0f} %; {pf:.2f} vs {neg[0]['fixed_k_hat']['peak_force_n']:.2f} N",
            ok, [fixed_ok] * len(ok), 1, is_paired=True)
    return out


def report(sweep_dir: str | Path, fixed_episodes: int = 100) -> Path:
    """Writes SWEEP_DIR/report/: runs.csv, groups.csv, report.md, fig6_PRESET.png,
    corners_PRESET.png; returns the report directory."""
    sweep_dir = Path(sweep_dir)
    out = sweep_dir / "report"
    out.mkdir(exist_ok=True)
    groups = aggregate(sweep_dir)
    if not groups:
        raise ConfigError(f"{sweep_dir}: no finished runs under {sweep_dir}/runs (is it a sweep directory?)")
    tasks = sorted({k.task for k in groups})
    # Fixed K̂ on the same held-out episodes each run was tested on (``held_out_seed``).
    fixed = fixed_k_hat_by_task(groups)
    _write_csv(out, groups)
    for task in tasks:
        _plot_fig6(groups, task, out / f"fig6_{task.slug}.png")
        _plot_corners(sweep_dir, groups, task, out / f"corners_{task.slug}.png")
    factors = {k: v for task in tasks for k, v in learned_factors(sweep_dir, groups, task).items()}
    verdicts = claims(groups, fixed)
    across = plants_summary(verdicts)
    (out / "summary.md").write_text(across)
    (out / "report.md").write_text(_markdown(sweep_dir, groups, fixed, verdicts, factors) + "\n" + across)
    return out


def fixed_k_hat_by_seed(groups: dict[GroupKey, Group], task: Task) -> dict[int, dict[str, float]]:
    """Fixed K̂ on each test-seed block the task's runs were evaluated on, keyed by first seed."""
    ev = [r.eval for k, g in groups.items() if k.task == task for r in g.runs]
    n = ev[0]["held_out"]["trained"]["episodes"]
    config = task.config()
    return {s: run_episodes(fixed_k_hat, task.preset, n, s, config=config) for s in sorted({e["seed"] for e in ev})}


def fixed_k_hat_by_task(groups: dict[GroupKey, Group]) -> dict[Task, dict[int, dict[str, float]]]:
    """``fixed_k_hat_by_seed`` for every task, each test-seed block run once per plant (preset
    and env overrides): tasks that differ only in their learners' hyperparameters (DDPG's two
    profiles on `paper`) share fixed K̂'s episodes."""
    done: dict[tuple[str, str, int, int], dict[str, float]] = {}
    out: dict[Task, dict[int, dict[str, float]]] = {}
    for task in sorted({k.task for k in groups}):
        blocks = sorted({(r.eval["seed"], r.eval["held_out"]["trained"]["episodes"])
                         for k, g in groups.items() if k.task == task for r in g.runs})
        config = task.config()
        for seed, n in blocks:
            if (task.preset, task.env, seed, n) not in done:
                done[task.preset, task.env, seed, n] = run_episodes(fixed_k_hat, task.preset, n, seed, config=config)
        out[task] = {seed: done[task.preset, task.env, seed, n] for seed, n in blocks}
    return out


def learned_factors(sweep_dir: Path, groups: dict[GroupKey, Group], task: Task) -> dict[GroupKey, np.ndarray]:
    """Per main group (3-D, 6-D, main PEAD), each seed's six correction factors averaged over its
    held-out test episodes: what the policies learned to do, as a (seeds, 6) array."""
    config, out = task.config(), {}

    def factors(run: RunRecord) -> list[float]:
        held = run.eval["held_out"]["trained"]
        if "mean_action" in held:  # evaluated by this version's sweep: no need to run it again
            return held["mean_action"]
        return run_episodes(load_policy(sweep_dir / "runs" / run.name), task.preset, held["episodes"],
                            run.eval["seed"], config=config)["mean_action"]

    for algo in sorted({k.algo for k in groups if k.task == task}):
        for key in (GroupKey(algo, "3d", "", task), GroupKey(algo, "6d", "", task), main_pead(groups, algo, task)):
            if key in groups:
                out[key] = np.array([factors(r) for r in groups[key].runs])
    return out


SCORES = {"final reward": lambda r: r.metrics["final_reward"], "mean reward": lambda r: r.metrics["mean_reward"],
          "test reward": lambda r: r.eval["held_out"]["trained"]["reward"]}
"""The per-seed scores whose IQM the report gives per group."""


def aggregate_scores(groups: dict[GroupKey, Group]) -> dict[GroupKey, dict[str, Interval]]:
    """Per group and score of ``SCORES``: the IQM over seeds with its bootstrap 95 % interval."""
    return {key: {name: iqm([score(r) for r in g.runs]) for name, score in SCORES.items()} for key, g in groups.items()}


def chance_summary(verdicts: list[dict[str, Any]]) -> str:
    """How many clear verdicts the table has, next to how many chance alone would give."""
    tested = [c["verdict"] for c in verdicts if c["verdict"] != NA]
    held, failed, chance = tested.count(HOLDS), tested.count(FAILS), expected_by_chance(len(tested))
    return (f"Of {len(tested)} verdicts with a test, {held} hold and {failed} do not hold. With no real difference "
            f"behind any of them, {len(tested)} × {ALPHA} = {chance:.3g} would hold by chance and as many would not "
            f"hold: {2 * chance:.3g} clear verdicts in all.")


def _cell_order(c: dict[str, Any]) -> tuple[int, int, str]:
    presets, algos = list(PRESETS), list(ALGOS)
    preset, algo = c["task"].preset, c["algo"]
    return (presets.index(preset) if preset in presets else len(presets),
            algos.index(algo) if algo in algos else len(algos), c["task"].profile)


def plants_summary(verdicts: list[dict[str, Any]]) -> str:
    """Issue 25's summary: per claim of the paper (in ``claims``' order), where it holds, where it
    is a tie and where it does not hold, then one line per plant × learner (and profile) with its
    verdict, the difference of means with its 90 % interval and t-test, and the probability of
    improvement with its 95 % interval. Plants are presets as they are: rows of tasks with env
    overrides (extension.toml's re-priced overload) are left out."""
    rows = [c for c in verdicts if not c["task"].env]
    lines = ["## Claims × plants × learners", "",
             "Per claim: where it holds, is a tie or does not hold, then one line per plant and learner "
             "(with its profile). Seeds: per side (pairs, for the paired tests). The difference is signed so "
             "that + is the claimed direction; the verdict rule is the Claims table's.", ""]
    # Claims in ``claims``' order: that of the (algo, task) with the most of them, then the rest.
    blocks: dict[tuple[str, Task], list[str]] = {}
    for c in rows:
        blocks.setdefault((c["algo"], c["task"]), []).append(c["name"])
    fullest = max(blocks.values(), key=len, default=[])
    names = sorted(dict.fromkeys(c["name"] for c in rows),
                   key=lambda n: fullest.index(n) if n in fullest else len(fullest))
    for name in names:
        cells = sorted((c for c in rows if c["name"] == name), key=_cell_order)
        label = {id(c): f"{c['task'].preset} {c['algo'].upper()} {c['task'].profile}" for c in cells}
        where = []
        for verdict in (HOLDS, TIE, FAILS, NA):
            these = [label[id(c)] for c in cells if c["verdict"] == verdict]
            if these or verdict != NA:
                where.append(f"{verdict} on {len(these)}" + (f" ({', '.join(these)})" if these else ""))
        lines += [f"### {name}", "", "; ".join(where) + ".", "",
                  "| plant | learner | seeds | verdict | difference [90 % CI]; t-test | P(improvement) [95 % CI] |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| {c['task'].preset} | {c['algo'].upper()} {c['task'].profile} | {c['test'].n} | "
                  f"{c['verdict']} | {c['difference']} | {c['p_improvement']} |" for c in cells]
        lines.append("")
    lines += [chance_summary(rows), ""]
    return "\n".join(lines)


def study_summary(sweep_dirs: list[str | Path], fixed: dict[Task, dict[int, dict[str, float]]] | None = None) -> str:
    """``plants_summary`` over one or more sweep directories (the study's, or its targets' if they
    ran apart), their runs pooled by group (``aggregate``). ``fixed``: fixed K̂'s statistics per
    task and test seed, run on the plants when not given (``fixed_k_hat_by_task``)."""
    groups = {k: g for k, g in aggregate(*sweep_dirs).items() if not k.task.env}
    if not groups:
        raise ConfigError(f"{', '.join(map(str, sweep_dirs))}: no finished runs on a plant "
                          "(is it the study's directory?)")
    return plants_summary(claims(groups, fixed_k_hat_by_task(groups) if fixed is None else fixed))


def _pooled(by_seed: dict[int, dict[str, float]]) -> dict[str, float]:
    parts = list(by_seed.values())
    return {k: float(np.mean([p[k] for p in parts])) for k in parts[0] if np.isscalar(parts[0][k])} | \
        {"episodes": sum(p["episodes"] for p in parts)}


def _write_csv(out: Path, groups: dict[GroupKey, Group]) -> None:
    with open(out / "runs.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["algo", "stages", "extend_at", "preset", "run", "seed", "final_reward", "mean_reward", "episodes_to_90pct_final",
                    "episodes_to_90pct_gain", "opt_ext_time_s", "wall_time_s", "test_success", "test_peak_force_n",
                    "test_peak_moment_nm"])
        for key, g in sorted(groups.items()):
            for r in g.runs:
                m, t = r.metrics, r.eval["held_out"]["trained"]
                w.writerow([key.algo, key.stages, key.extend_at, key.task.label, r.name, r.seed, m["final_reward"], m["mean_reward"], m["episodes_to_90pct_final"],
                            m["episodes_to_90pct_gain"], m["opt_ext_time_s"], m["wall_time_s"], t["success"],
                            t["peak_force_n"], t["peak_moment_nm"]])
    with open(out / "groups.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        cols = ["final_reward", "mean_reward", "episodes_to_90pct_final", "episodes_to_90pct_gain", "opt_ext_time_s", "wall_time_s"]
        w.writerow(["algo", "stages", "extend_at", "preset", "seeds"] + [f"{c}_{s}" for c in cols for s in ("mean", "std")]
                   + ["test_episodes", "test_success", "test_peak_force_n", "test_peak_moment_nm"])
        for key, g in sorted(groups.items()):
            w.writerow([key.algo, key.stages, key.extend_at, key.task.label, g.seeds] + [v for c in cols for v in g.metrics[c]]
                       + [g.test["episodes"], g.test["success"], g.test["peak_force_n"], g.test["peak_moment_nm"]])


def _plot_fig6(groups: dict[GroupKey, Group], task: Task, path: Path) -> None:
    algos = sorted({k.algo for k in groups if k.task == task})
    fig, axes = plt.subplots(len(algos), 3, figsize=(15, 4 * len(algos)), squeeze=False)
    for row, algo in zip(axes, algos):
        pk = main_pead(groups, algo, task)
        # One colour per curve across the three panels.
        peads = _peads(groups, algo, task)
        g3, g6 = GroupKey(algo, "3d", "", task), GroupKey(algo, "6d", "", task)
        colors = {g3: "C0", g6: "C1"}
        colors.update({k: f"C{2 + i}" for i, k in enumerate(peads)})
        panels = [("3-D vs 6-D", [g3, g6]), ("6-D vs PEAD", [g6] + ([pk] if pk else [])),
                  ("extension scales", peads)]
        for ax, (title, keys) in zip(row, panels):
            for key in keys:
                if key not in groups:
                    continue
                curves = [_smooth(r.reward) for r in groups[key].runs]
                n = min(len(c) for c in curves)
                c = np.stack([c[:n] for c in curves])
                ep = np.arange(n) + (SMOOTH if len(groups[key].runs[0].reward) >= SMOOTH else 1)
                line, = ax.plot(ep, c.mean(0), color=colors.get(key), label=f"{key.label} ({len(curves)} seeds)")
                ax.fill_between(ep, c.min(0), c.max(0), color=line.get_color(), alpha=0.2)
                if key.extend_at and np.isfinite(key.first_extension):
                    ax.axvline(key.first_extension, color=line.get_color(), ls="--", lw=1)
            ax.set_title(f"{algo.upper()} {task.label}: {title}")
            ax.set_xlabel("episode")
            ax.set_ylabel(f"reward ({SMOOTH}-episode mean)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=65)
    plt.close(fig)


def _plot_corners(sweep_dir: Path, groups: dict[GroupKey, Group], task: Task, path: Path) -> None:
    """Fig. 7/8: seed 0's trained PEAD policy per algorithm vs fixed K̂ at both corner errors."""
    algos = sorted({k.algo for k in groups if k.task == task})
    # Four stacked panels (position, orientation, force, moment) per corner, side by side.
    fig, axes = plt.subplots(4, 2, figsize=(12, 13), squeeze=False)
    for col, (corner, error) in enumerate(CORNERS.items()):
        sub = axes[:, col].reshape(2, 2)
        policies: list[tuple[str, Any]] = [("fixed K̂", fixed_k_hat)]
        for algo in algos:
            pk = main_pead(groups, algo, task) or next((k for k in groups if k.algo == algo and k.task == task), None)
            if not pk:
                continue
            run_dir = sweep_dir / "runs" / groups[pk].runs[0].name
            # A compact copy (``pead reproduce --archive``) has no policy to replay: fixed K̂ only.
            if RunDir(run_dir).has_checkpoint():
                policies.append((f"{algo.upper()} {pk.label}", load_policy(run_dir)))
        config = task.config()
        for name, pol in policies:
            plot_episode(corner_episode(pol, config, error)[0], axes=sub, label=name)
        sub[0, 0].set_title(f"{corner.replace('_', ' ')}: {'+' if 'positive' in corner else '−'}[0.2 mm, 0.5°]")
    fig.suptitle(f"{task.label}: test episodes at the corner errors (Fig. 7 left, Fig. 8 right)")
    fig.tight_layout()
    fig.savefig(path, dpi=65)
    plt.close(fig)


def _markdown(sweep_dir: Path, groups: dict[GroupKey, Group], fixed: dict[Task, dict[int, dict[str, float]]], verdicts: list[dict[str, str]],
              factors: dict[GroupKey, np.ndarray]) -> str:
    lines = [f"# Report: {sweep_dir.name}", "",
             "## Training (mean ± std over seeds)", "",
             "| algo | preset | stages | seeds | final reward | mean reward | ep → 90 % final | ep → 90 % gain | opt + ext s "
             "| wall s | test reward | test success | test peak \\|F\\| N | test peak \\|M\\| N·m |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for key, g in sorted(groups.items(), key=lambda kv: (kv[0].task, kv[0].algo, kv[0].stages, kv[0].extend_at)):
        m, t = g.metrics, g.test
        lines.append(f"| {key.algo} | {key.task.label} | {key.label} | {g.seeds} | {_pm(m['final_reward'], '.3f')} | {_pm(m['mean_reward'], '.3f')} | "
                     f"{_pm(m['episodes_to_90pct_final'], '.0f')} | {_pm(m['episodes_to_90pct_gain'], '.0f')} | "
                     f"{_pm(m['opt_ext_time_s'], '.1f')} | {_pm(m['wall_time_s'], '.0f')} | {t['reward']:.3f} | "
                     f"{100 * t['success']:.1f} % | "
                     f"{t['peak_force_n']:.2f} | {t['peak_moment_nm']:.3f} |")
    # Fixed K̂ has no hyperparameters: one row per plant, its held-out episodes pooled over every
    # task on that plant (a seed's episodes are the same whichever learner's run named them).
    plants: dict[Task, dict[int, dict[str, float]]] = {}
    for task, by_seed in fixed.items():
        plants.setdefault(Task(task.preset, task.env), {}).update(by_seed)
    for plant, by_seed in plants.items():
        f = _pooled(by_seed)
        lines.append(f"| fixed K̂ | {plant.label} | — | — | — | — | — | — | — | — | {f['reward']:.3f} | "
                     f"{100 * f['success']:.1f} % | {f['peak_force_n']:.2f} | {f['peak_moment_nm']:.3f} |")
    lines += ["", "## Table I: optimisation + extension time, s (mean ± std over seeds)", "",
              "| algo | preset | 3-D | 6-D | PEAD |", "|---|---|---|---|---|"]
    for algo, task in sorted({(k.algo, k.task) for k in groups}):
        pk = main_pead(groups, algo, task)
        cells = [groups.get(k) if k else None for k in (GroupKey(algo, "3d", "", task), GroupKey(algo, "6d", "", task), pk)]
        row = [_pm(g.metrics["opt_ext_time_s"], ".1f") if g else "—" for g in cells]
        if pk:
            row[2] += f" (@{pk.extend_at})"
        lines.append(f"| {algo} | {task.label} | " + " | ".join(row) + " |")
    lines += ["", "## Learned correction factors a (eq. 10), per gain: each seed's mean over its test steps, "
              "mean ± std over seeds", "",
              "| algo | preset | stages | k_x | k_y | k_z | k_α | k_β | k_γ |", "|---|---|---|---|---|---|---|---|---|"]
    for key, per_seed in factors.items():
        sds = per_seed.std(0, ddof=1) if len(per_seed) > 1 else np.zeros(6)
        lines.append(f"| {key.algo} | {key.task.label} | {key.label} | " + " | ".join(
            f"{m:+.2f} ± {sd:.2f}" for m, sd in zip(per_seed.mean(0), sds)) + " |")
    study = sweep_dir / "study.json"
    if study.exists():
        st = json.loads(study.read_text())
        for name, t in st.get("targets", {"": st}).items():  # pead reproduce --target: one entry each
            lines += ["", f"{'Target ' + name if name else 'Study'}: {t['ran']} runs in {t['wall_min']:.1f} min wall "
                      f"on {t['cores']} cores ({t['engine']} engine"
                      + (f", {t['workers']} workers)" if t.get("workers") else ")")
                      + (f", estimated {t['est_min']:.0f} min." if "est_min" in t else ".")]
    lines += ["", "Test columns pool each group's held-out episodes (every seed's run on its own seeds); fixed K̂ "
              "ran on the same episodes."]
    lines += ["", "## Aggregate scores: IQM over seeds [stratified-bootstrap 95 % interval] (rliable)", "",
              "| algo | preset | stages | seeds | " + " | ".join(SCORES) + " |", "|---|---|---|---|" + "---|" * len(SCORES)]
    for key, scores in sorted(aggregate_scores(groups).items(),
                              key=lambda kv: (kv[0].task, kv[0].algo, kv[0].stages, kv[0].extend_at)):
        lines.append(f"| {key.algo} | {key.task.label} | {key.label} | {groups[key].seeds} | "
                     + " | ".join(v.describe() for v in scores.values()) + " |")
    lines += ["", "## Claims", "",
              "| claim | metric | values | difference [90 % CI]; t-test | P(improvement) [95 % CI] | verdict |",
              "|---|---|---|---|---|---|"]
    cell = lambda text: text.replace("|", "\\|")  # noqa: E731
    lines += [f"| {cell(c['claim'])} | {cell(c['metric'])} | {cell(c['values'])} | {c['difference']} | "
              f"{c['p_improvement']} | {c['verdict']} |" for c in verdicts]
    lines += ["", chance_summary(verdicts), "",
              f"Verdicts, one rule for every claim: a one-sided t-test at α = {ALPHA} (scipy). A claim *holds* when "
              f"the test in the claimed direction gives p < {ALPHA}, *does not hold* when the test the other way "
              "does, and is a *tie* otherwise; p is the claimed direction's. Training metrics compare two groups of "
              "seeds (Welch's t-test, Welch–Satterthwaite df); the test-episode claims pair seeds that share test "
              "episodes, and the force and corner claims pair each seed's run with fixed K̂ on that run's own test "
              "episodes (paired t-test). Differences are means, signed so that + is the claimed direction; their "
              "90 % interval is two-sided, its end on the claimed side the one-sided test's 95 % bound: a claim holds exactly "
              "when its interval lies above 0. "
              "P(improvement) is the chance that a seed of the group claimed better beats a seed of the other "
              f"(rliable; ties count half), with a stratified-bootstrap interval ({REPS} draws, seed {SEED}).", ""]
    return "\n".join(lines)

