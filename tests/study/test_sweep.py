"""Sweeps: spec parsing and validation, skip-finished resume, aggregation on synthetic run
directories, the report of a real tiny sweep, and a tiny sweep on a local Ray instance."""

import csv
import json
import textwrap

import numpy as np
import pytest

from pead.errors import ConfigError
from pead.study.report import aggregate, claims, paired, report, run_metrics, verdict, welch
from pead.study.records import GroupKey, Task
from pead.study.sweep import expand, load_spec, sweep

TINY = """
name = "tiny"
[base]
episodes = 4
extend_at = "2"
num_envs = 2
threads = 1
eval_episodes = 2
ddpg.learning_starts_episode = 1
ddpg.batch_size = 16
ppo.rollout_steps = 16
ppo.epochs = 1
[[grid]]
algo = {algos}
mode = ["3d", "pead"]
seed = [0, 1]
"""


def spec(tmp_path, text):
    path = tmp_path / "spec.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_grids_cross_lists_fix_scalars_and_give_stable_names(tmp_path):
    name, runs = load_spec(spec(tmp_path, """
        [base]
        episodes = 300
        [[grid]]
        algo = ["ddpg", "ppo"]
        mode = ["3d", "6d", "pead"]
        seed = [0, 1]
        [[grid]]
        algo = "ddpg"
        mode = "pead"
        extend_at = [75, "150"]     # ints are accepted for extension points
        seed = [0]
        "ddpg.noise_std" = 0.1
    """))
    assert name == "spec"
    names = [r.name for r in runs]
    assert len(runs) == 12 + 2 and len(set(names)) == len(names)
    assert "ddpg-3d-paper-s0" in names and "ppo-3d-6d-x150-paper-s1" in names
    tuned = [r for r in runs if r.hyper]
    assert {r.train["extend_at"] for r in tuned} == {"75", "150"} and all(r.hyper == {"noise_std": 0.1} for r in tuned)
    assert tuned[0].name.startswith("ddpg-3d-6d-x75-paper-s0-"), "other settings add a hash"


def test_overrides_replace_grid_and_base_values(tmp_path):
    _, runs = load_spec(spec(tmp_path, '[base]\npreset = "paper"\n[[grid]]\nmode = ["3d", "6d"]\n'), {"preset": "hard"})
    assert {r.train["preset"] for r in runs} == {"hard"}


@pytest.mark.parametrize("body, message", [
    ('[[grid]]\nmodee = ["3d"]\n', "unknown key `modee`"),
    ('[[grid]]\nepisodes = "many"\n', "`episodes` must be int"),
    ('[[grid]]\nepisodes = true\n', "`episodes` must be int"),
    ('[[grid]]\nseed = []\n', "`seed` is an empty list"),
    ('[[grid]]\nmode = "9d"\n', "mode must be"),
    ('[[grid]]\nstages = "1d,6d"\nextend_at = "1,2"\n', "1 increasing"),
    ('[[grid]]\nalgo = "sac"\n', "`algo` must be one of"),
    ('[[grid]]\n"ddpg.lr" = 1.0\n', "unknown ddpg hyperparameter `lr`"),
    ('[base]\nepisodes = 3\n', "no [[grid]]"),
    ('[grid]\nmode = [\n', "invalid spec"),
    ('runs = 3\n[[grid]]\nmode = "3d"\n', "unknown top-level key `runs`"),
])
def test_bad_specs_get_clear_errors(tmp_path, body, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_spec(spec(tmp_path, body))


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
    assert all(g["seeds"] == 2 for g in groups.values())
    assert Task("paper", "", "ddpg.noise_std=0.1").label == "paper [ddpg.noise_std=0.1]"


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
    assert g6["seeds"] == 3 and g6["metrics"]["final_reward"][0] == pytest.approx(12.1)
    assert g6["metrics"]["final_reward"][1] == pytest.approx(0.1)
    assert g6["test"]["episodes"] == 30
    # Fixed K̂ per test-seed block: 10 N, so PEAD's 8 N is lower on every seed; moments equal.
    fixed = {paper: {10_000 + 10 * s: {"peak_force_n": 10.0 + 0.01 * s, "peak_moment_nm": 0.3, "reward": 0.9 - 0.01 * s}
                     for s in range(3)}}
    verdicts = {c["claim"].split(": ", 1)[1]: c["verdict"] for c in claims(groups, fixed)}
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


def test_verdict_is_two_standard_errors_in_the_claimed_direction():
    assert verdict(0.21, 0.1) == "holds"
    assert verdict(0.19, 0.1) == "tie (within noise)"
    assert verdict(-0.21, 0.1) == "does not hold"
    assert verdict(float("nan"), 0.1) == "n/a"


def test_a_three_percent_force_drop_within_seed_noise_is_a_tie_not_holds():
    # 0.1's report called any drop "holds"; a 3 % drop that flips sign between seeds is noise.
    trained, fixed = [11.0, 11.6, 10.9, 11.5, 10.7], [11.46] * 5
    d, se = paired(trained, fixed)
    assert d < 0 and verdict(-d, se) == "tie (within noise)"
    assert welch([1.0, 1.1, 0.9], [0.0, 0.1, -0.1]) == pytest.approx((1.0, np.sqrt(2 * 0.01 / 3)))


def _run_tiny(tmp_path, engine, algos='["ddpg", "ppo"]', **kw):
    path = spec(tmp_path, TINY.format(algos=algos))
    logs = []
    results = sweep(path, tmp_path / "sweep", engine=engine, log=logs.append, **kw)
    return results, logs


def test_a_local_sweep_runs_skips_finished_runs_and_resumes_an_interrupted_one(tmp_path):
    results, _ = _run_tiny(tmp_path, "local", workers=2)
    assert len(results) == 8 and not [r for r in results if "error" in r]
    runs = tmp_path / "sweep" / "runs"
    assert all((runs / r["name"] / "eval.json").exists() for r in results)
    done = runs / "ddpg-3d-paper-s0-00d535"
    before = (done / "progress.csv").read_text()
    (done / "summary.json").unlink()  # as if killed after training, before the summary
    results, logs = _run_tiny(tmp_path, "local", workers=1)
    assert "7 finished, 1 to run" in logs[0] and [r["name"] for r in results] == [done.name]
    assert (done / "progress.csv").read_text().splitlines()[1:] == before.splitlines()[1:]
    out = report(tmp_path / "sweep")
    md = (out / "report.md").read_text()
    # The tiny spec sets DDPG hyperparameters, so its task label names them.
    assert "| ddpg | paper [ddpg.batch_size=16,ddpg.learning_starts_episode=1] | pead @2 | 2 |" in md and "fixed K̂" in md and "## Claims" in md
    for name in ("runs.csv", "groups.csv"):
        assert (out / name).stat().st_size > 100
    # One Fig. 6 and one corner figure per task: here DDPG's and PPO's hyperparameters differ.
    for kind in ("fig6", "corners"):
        figures = sorted(out.glob(f"{kind}_paper_*.png"))
        assert len(figures) == 2 and all(f.stat().st_size > 100 for f in figures)


def test_a_tiny_sweep_runs_on_a_local_ray_instance(tmp_path):
    pytest.importorskip("ray", reason="the Ray engine is an optional extra: pip install 'pead[ray]'")
    results, logs = _run_tiny(tmp_path, "ray", algos='["ddpg"]')
    assert "on ray" in logs[0]
    assert len(results) == 4 and not [r for r in results if "error" in r], results
    assert all(np.isfinite(r["final_reward"]) for r in results)


def test_expand_rejects_an_unknown_engine(tmp_path):
    with pytest.raises(ConfigError, match="engine"):
        sweep(spec(tmp_path, '[[grid]]\nmode = "3d"\nepisodes = 1\n'), tmp_path / "s", engine="slurm", log=lambda *_: None)
    assert expand({"grid": {"mode": "3d"}})[0].name == "ddpg-3d-paper-s0"
