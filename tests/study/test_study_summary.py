"""Issue 25's summary across plants (``pead.study.report.study_summary``) on synthetic run
directories: per claim, where it holds, ties and fails over plants × learners, from two study
directories whose runs pool into one group, with the verdicts and intervals of
``pead.study.stats`` pinned against scipy."""

import csv
import json

import numpy as np
import pytest
import scipy.stats

from pead.agents import registry
from pead.study.records import Task
from pead.study.report import study_summary

SPREAD = np.array([0.0, 0.2, 0.4, 0.1, 0.3])  # per seed: every group has the same spread
TUNED = {"actor_lr": 4e-4, "noise_std": 0.3, "batch_size": 128}  # a tuned DDPG profile, as a search writes one
TUNED_TASK = ",".join(f"ddpg.{k}={v}" for k, v in sorted(TUNED.items()))  # as records.group_of spells it


@pytest.fixture(autouse=True)
def tuned_ddpg(tmp_path, monkeypatch):
    """A profiles file in which ddpg (only) has tuned values."""
    path = tmp_path / "profiles.toml"
    registry.write_profile("ddpg", TUNED, {"study": "s", "budget": 3, "complete": 3, "best_value": 1.5}, path)
    monkeypatch.setattr(registry, "PROFILES_FILE", path)


def _run(root, algo, mode, preset, seed, reward, test_reward, hyper=None, env=""):
    """A finished run whose training reward is ``reward`` in every episode."""
    episodes, extend_at = (1200, "800") if algo == "ppo" else (300, "150")
    name = f"{algo}-{mode}-{preset}-{env}-{bool(hyper)}-s{seed}"
    d = root / "runs" / name
    d.mkdir(parents=True)
    with open(d / "progress.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["episode", "reward", "success", "wall_time_s"])
        w.writerows([[i + 1, reward, True, float(i)] for i in range(20)])
    stats = {"episodes": 10, "reward": test_reward, "success": 1.0, "peak_force_n": 5.0, "peak_moment_nm": 0.3,
             "mean_force_n": 2.0, "mean_moment_nm": 0.1, "steps": 50.0}
    corner = {"trained": stats, "fixed_k_hat": stats}
    train = {"mode": mode, "extend_at": extend_at, "episodes": episodes, "seed": seed, "preset": preset, "env": env}
    (d / "summary.json").write_text(json.dumps({
        "name": name, "algo": algo, "train": train, "hyper": hyper or {}, "opt_time_s": 1.0, "extension_time_s": 0.0,
        "wall_time_s": 10.0, "eval": {"preset": preset, "seed": 10_000 + 10 * seed, "held_out": {"trained": stats},
                                      "corners": {"fig7_positive": corner, "fig8_negative": corner}}}))


def _group(roots, algo, mode, preset, base, spread=SPREAD, hyper=None, env=""):
    """Seeds 0–2 in the first study directory, 3–4 in the last: the summary pools them."""
    for s, dv in enumerate(spread):
        _run(roots[0] if s < 3 else roots[-1], algo, mode, preset, s, base + dv, base + dv, hyper, env)


@pytest.fixture
def study(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    # paper, DDPG tuned: PEAD ends 2 above 3-D on every seed; 6-D between them.
    _group((a, b), "ddpg", "3d", "paper", 10.0, hyper=TUNED)
    _group((a, b), "ddpg", "6d", "paper", 11.0, hyper=TUNED)
    _group((a, b), "ddpg", "pead", "paper", 12.0, hyper=TUNED)
    # hard, PPO (paper profile): PEAD ends 2 below 3-D.
    _group((a, b), "ppo", "3d", "hard", -2.0)
    _group((a, b), "ppo", "pead", "hard", -4.0)
    # cell-tool-20, DDPG paper profile: the same mean give or take noise that flips between seeds.
    _group((a, b), "ddpg", "3d", "cell-tool-20", 5.0, spread=np.array([0.0, 1.0, -1.0, 0.5, -0.5]))
    _group((a, b), "ddpg", "pead", "cell-tool-20", 5.2, spread=np.array([-1.0, 0.5, 1.0, 0.0, -0.5]))
    # Beyond the plants: a re-priced overload is an env override, left out of the summary.
    _group((a,), "ddpg", "3d", "hard", 0.0, env="reward.overload_reward=-10")
    _group((a,), "ddpg", "pead", "hard", 9.0, env="reward.overload_reward=-10")
    return a, b


def _block(text, claim):
    """The summary's block of one claim: its where-line and its table rows."""
    part = text.split(f"### {claim}\n\n", 1)[1].split("\n### ", 1)[0]
    where, _, table = part.partition("\n\n")
    return where, {tuple(c.strip() for c in row.split("|")[1:3]): row for row in table.splitlines()[2:] if row}


def test_the_summary_gives_each_claim_where_it_holds_ties_and_fails(study):
    a, b = study
    # Fixed K̂ scores 11 on every test block on `paper`: the PEAD policy (12 + spread) beats it.
    paper_tuned = Task("paper", "", TUNED_TASK)
    fixed = {paper_tuned: {10_000 + 10 * s: {"reward": 11.0, "peak_force_n": 5.0, "peak_moment_nm": 0.3}
                           for s in range(5)}}
    text = study_summary([a, b], fixed)
    assert text.startswith("## Claims × plants × learners")
    # The claims in the report's order, though the first plant (cell-tool-20 sorts first) has only two groups.
    assert text.index("### 3-D converges faster than 6-D") < text.index("### PEAD reaches a higher final reward than 3-D")
    where, rows = _block(text, "PEAD reaches a higher final reward than 3-D")
    assert where == ("holds on 1 (paper DDPG tuned); tie (within noise) on 1 (cell-tool-20 DDPG paper); "
                     "does not hold on 1 (hard PPO paper).")
    assert set(rows) == {("paper", "DDPG tuned"), ("hard", "PPO paper"), ("cell-tool-20", "DDPG paper")}
    # The effect and its interval are scipy's Welch test of the pooled 5 + 5 seeds (two directories).
    pead, d3 = 12.0 + SPREAD, 10.0 + SPREAD
    ci = scipy.stats.ttest_ind(pead, d3, equal_var=False).confidence_interval(0.90)
    row = rows["paper", "DDPG tuned"]
    assert f"| 5 | holds | +2 [{ci.low:+.3g}, {ci.high:+.3g}]; t = " in row
    assert row.endswith("| 1.00 [1.00, 1.00] |"), "every PEAD seed beats every 3-D seed"
    assert "| 5 | does not hold | -2 [" in rows["hard", "PPO paper"]
    tie = rows["cell-tool-20", "DDPG paper"]
    p = scipy.stats.ttest_ind([4.2, 5.7, 6.2, 5.2, 4.7], [5.0, 6.0, 4.0, 5.5, 4.5], equal_var=False,
                              alternative="greater").pvalue
    assert "| tie (within noise) | +0.2 [" in tie and f"p = {p:.2g} |" in tie
    # A claim that pairs each seed's test episodes with fixed K̂ on them, on the one task given them.
    where, rows = _block(text, "the trained PEAD policy scores higher than fixed K̂ on the test episodes")
    assert where == "holds on 1 (paper DDPG tuned); tie (within noise) on 0; does not hold on 0."
    # Only the plants: the env-override task is in no block, and each claim names its cells.
    assert "overload" not in text
    where, _ = _block(text, "6-D reaches a higher final reward than 3-D")
    assert where == "holds on 1 (paper DDPG tuned); tie (within noise) on 0; does not hold on 0."
    assert "PEAD converges faster than 6-D" in text
    # Chance: every verdict of the summary counts (its env-override rows do not).
    assert text.rstrip().splitlines()[-1].startswith(f"Of {text.count('| 5 |')} verdicts with a test, ")


def test_profiles_are_named_and_other_hyperparameters_shown_as_they_are():
    assert Task("paper", "", TUNED_TASK).profile == "tuned"
    assert Task("paper").profile == "paper"
    assert Task("paper", "", "ddpg.noise_std=0.05").profile == "ddpg.noise_std=0.05"
    assert Task("paper", "", "ppo.clip=0.1").profile == "ppo.clip=0.1"  # PPO has no tuned profile in this file


def test_table_labels_name_the_tuned_profile_instead_of_listing_its_values():
    assert Task("paper-edge", "", TUNED_TASK).label == "paper-edge [tuned]"
    assert Task("paper-edge").label == "paper-edge"
    assert Task("hard", "torsion_scale=0.5", "ddpg.noise_std=0.05").label == "hard+torsion_scale=0.5 [ddpg.noise_std=0.05]"
