"""The report on synthetic run directories: run metrics, groups as typed records, claims and
their verdicts (the rule itself is pinned in test_stats.py)."""

import csv
import json

import numpy as np
import pytest

from pead.study.records import GroupKey, Task
from pead.study.report import _markdown, aggregate, aggregate_scores, chance_summary, claims, run_metrics
from pead.study.stats import Interval, paired


def _fake_run(root, name, algo, mode, seed, rewards, extend_at="150", peak_f=10.0, opt_s=1.0, hyper=None):
    d = root / "runs" / name
    d.mkdir(parents=True)
    with open(d / "progress.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["episode", "reward", "success", "wall_time_s"])
        w.writerows([[i + 1, r, True, float(i)] for i, r in enumerate(rewards)])
    stats = {"episodes": 10, "reward": 1.0, "success": 1.0, "peak_force_n": peak_f, "peak_moment_nm": 0.3,
             "mean_force_n": 2.0, "mean_moment_nm": 0.1, "steps": 50.0}
    corner = {"trained": {**stats, "peak_force_n": peak_f}, "fixed_k_hat": {**stats, "peak_force_n": 12.0}}
    summary = {"name": name, "algo": algo, "train": {"mode": mode, "extend_at": extend_at, "seed": seed, "preset": "paper"},
               "hyper": hyper or {},
               "opt_time_s": opt_s, "extension_time_s": 0.01, "wall_time_s": 10.0,
               "eval": {"preset": "paper", "seed": 10_000 + 10 * seed, "held_out": {"trained": stats},
                        "corners": {"fig7_positive": corner, "fig8_negative": corner}}}
    (d / "summary.json").write_text(json.dumps(summary))

def test_run_metrics_final_reward_and_data_efficiency():
    r = np.concatenate([np.linspace(0, 10, 50), np.full(50, 10.0)])
    m = run_metrics(r)
    assert m["final_reward"] == pytest.approx(10.0)
    # The 10-episode mean first reaches 9 (90 % of the final, and of the gain from ~0.9) near episode 50.
    assert 45 <= m["episodes_to_90pct_final"] <= 55 and 45 <= m["episodes_to_90pct_gain"] <= 55

def test_a_curve_that_ends_below_its_start_has_no_time_to_gain_but_a_mean_reward():
    # DDPG on `paper` starts near fixed K̂, dips once updates start and may end lower: 0.1 called
    # that "90 % of the gain at episode 10", which made a collapsing run look fastest.
    r = np.concatenate([np.full(30, 10.0), np.full(100, 3.0), np.full(170, 8.0)])
    m = run_metrics(r)
    assert np.isnan(m["episodes_to_90pct_gain"])
    assert m["mean_reward"] == pytest.approx(r.mean())

def test_runs_that_differ_in_a_hyperparameter_are_separate_groups(tmp_path):
    # A noise sweep (experiments/ddpg_noise.toml) must not pool σ = 0.05 and σ = 0.1 as seeds.
    for s in range(2):
        for sigma in (0.05, 0.1):
            _fake_run(tmp_path, f"d6-{sigma}-{s}", "ddpg", "6d", s, np.full(20, sigma), hyper={"noise_std": sigma})
    groups = aggregate(tmp_path)
    assert {k.task for k in groups} == {Task("paper", "", "ddpg.noise_std=0.05"), Task("paper", "", "ddpg.noise_std=0.1")}
    assert all(g.seeds == 2 for g in groups.values())
    assert Task("paper", "", "ddpg.noise_std=0.1").label == "paper [ddpg.noise_std=0.1]"


def test_fixed_k_hat_is_one_row_per_plant_whatever_the_learners_hyperparameters(tmp_path):
    # Two tasks on one plant (a noise sweep, or TD3 and SAC tuned): fixed K̂ has no
    # hyperparameters, so the table gives it once, pooled over both tasks' held-out seeds.
    for s in range(2):
        for sigma in (0.05, 0.1):
            _fake_run(tmp_path, f"d6-{sigma}-{s}", "ddpg", "6d", s, np.full(20, sigma), hyper={"noise_std": sigma})
    groups = aggregate(tmp_path)
    stats = {"episodes": 10, "reward": 0.9, "success": 1.0, "peak_force_n": 12.0, "peak_moment_nm": 0.3}
    fixed = {task: {10_000 + 10 * s: stats for s in range(2)} for task in {k.task for k in groups}}
    rows = [line for line in _markdown(tmp_path, groups, fixed, [], {}).splitlines() if line.startswith("| fixed K̂ |")]
    assert rows == ["| fixed K̂ | paper | — | — | — | — | — | — | — | — | 0.900 | 100.0 % | 12.00 | 0.300 |"]

def test_aggregation_and_claims_on_synthetic_runs(tmp_path):
    slow = np.concatenate([np.linspace(0, 12, 200), np.full(100, 12.0)])
    fast = np.concatenate([np.linspace(0, 10, 40), np.full(260, 10.0)])
    both = np.concatenate([np.linspace(0, 12, 40), np.full(260, 12.0)])  # 3-D's speed, 6-D's reward
    for s in range(3):
        _fake_run(tmp_path, f"d3-{s}", "ddpg", "3d", s, fast + 0.1 * s, opt_s=5.0)
        _fake_run(tmp_path, f"d6-{s}", "ddpg", "6d", s, slow + 0.1 * s, opt_s=5.0)
        _fake_run(tmp_path, f"dp-{s}", "ddpg", "pead", s, both + 0.1 * s, peak_f=8.0, opt_s=4.0)
    groups = aggregate(tmp_path)
    paper = Task("paper")
    assert set(groups) == {GroupKey("ddpg", "3d", "", paper), GroupKey("ddpg", "6d", "", paper),
                           GroupKey("ddpg", "pead", "150", paper)}
    g6 = groups[GroupKey("ddpg", "6d", "", paper)]
    assert g6.seeds == 3 and g6.metrics["final_reward"][0] == pytest.approx(12.1)
    assert g6.metrics["final_reward"][1] == pytest.approx(0.1)
    assert g6.test["episodes"] == 30
    # Fixed K̂ per test-seed block: 10 N, so PEAD's 8 N is lower on every seed; moments equal.
    fixed = {paper: {10_000 + 10 * s: {"peak_force_n": 10.0 + 0.01 * s, "peak_moment_nm": 0.3, "reward": 0.9 - 0.01 * s}
                     for s in range(3)}}
    table = claims(groups, fixed)
    verdicts = {c["claim"].split(": ", 1)[1]: c["verdict"] for c in table}
    assert verdicts["3-D converges faster than 6-D"] == "holds"
    assert verdicts["6-D reaches a higher final reward than 3-D"] == "holds"
    assert verdicts["PEAD converges faster than 6-D"] == "holds"
    assert verdicts["PEAD reaches a higher final reward than 6-D"] == "tie (within noise)"
    assert verdicts["PEAD reaches a higher final reward than 3-D"] == "holds"
    assert verdicts["PEAD costs less optimisation time than 6-D (Table I)"] == "holds"
    assert verdicts["the trained policy has a lower peak |F| than fixed K̂"] == "holds"
    assert verdicts["the trained policy has a lower peak |M| than fixed K̂"] == "tie (within noise)"
    # Every group's policy scores 1.0 on its test episodes: ties between groups, above fixed K̂'s 0.9.
    assert verdicts["PEAD's policy scores higher than 3-D's on the test episodes"] == "tie (within noise)"
    assert verdicts["the trained PEAD policy scores higher than fixed K̂ on the test episodes"] == "holds"
    # Both succeed at the corner: no difference, so the robustness claim cannot hold.
    assert verdicts["succeeds at the negative corner error, where fixed K̂ fails (Fig. 8)"] == "tie (within noise)"
    # Every 3-D seed beats every 6-D seed on mean reward; 6-D and PEAD end equal seed by seed.
    poi = {c["claim"].split(": ", 1)[1]: c["p_improvement"] for c in table}
    assert poi["3-D converges faster than 6-D"] == "1.00 [1.00, 1.00]"
    assert poi["PEAD reaches a higher final reward than 6-D"].startswith("0.50 ")
    assert chance_summary(table).startswith("Of 13 verdicts with a test, 7 hold and 0 do not hold. With no real difference "
                                     "behind any of them, 13 × 0.05 = 0.65 would hold by chance and as many would not hold: 1.3 clear verdicts in all.")
    # IQM of 3 seeds cuts none: 6-D's final rewards 12.0, 12.1, 12.2 average 12.1.
    scores = aggregate_scores(groups)[GroupKey("ddpg", "6d", "", paper)]
    assert scores["final reward"].value == pytest.approx(12.1)
    assert 12.0 <= scores["final reward"].lo < 12.1 < scores["final reward"].hi <= 12.2
    assert scores["test reward"] == Interval(1.0, 1.0, 1.0)

def test_a_three_percent_force_drop_within_seed_noise_is_a_tie_not_holds():
    # 0.1's report called any drop "holds"; a 3 % drop that flips sign between seeds is noise.
    trained, fixed = [11.0, 11.6, 10.9, 11.5, 10.7], [11.46] * 5
    test = paired(trained, fixed, -1)
    assert test.diff > 0 and test.verdict == "tie (within noise)"


def test_a_task_labelled_by_many_hyperparameters_gets_a_short_unique_file_name():
    # A study holding a profile since retuned labels its runs by every hyperparameter: the
    # corner plot's file name must still be writable (it was over 255 bytes) and tell them apart.
    many = ",".join(f"ddpg.knob_{i}=0.{i}23456789012345" for i in range(12))
    a, b = Task("cell-rigid-grasp", "", many), Task("cell-rigid-grasp", "", many + ",ddpg.tau=0.01")
    assert len(a.slug) <= 80 and len(b.slug) <= 80 and a.slug != b.slug
    assert a.slug.startswith("cell-rigid-grasp_ddpg.knob_0")
    assert Task("paper", "", "ddpg.noise_std=0.1").slug == "paper_ddpg.noise_std_0.1_"
