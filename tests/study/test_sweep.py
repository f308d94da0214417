"""Sweeps: spec parsing and validation, the specs that ship with pead, skip-finished resume, a
real tiny sweep reported end to end, its compact archive, a tiny sweep on a local Ray instance, and
a sweep killed by SIGKILL and relaunched ending as an uninterrupted one."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import replace

import numpy as np
import pytest

from pead.errors import ConfigError
from pead.learn.rundir import RunDir
from pead.study.report import aggregate, report
from pead.study.sweep import SPECS, TARGETS, archive, expand, load_spec, sweep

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
    ('[[grid]]\nalgo = "a2c"\n', "`algo` must be one of"),
    ('[[grid]]\n"ddpg.lr" = 1.0\n', "unknown ddpg hyperparameter `lr`"),
    ('[base]\nepisodes = 3\n', "no [[grid]]"),
    ('[grid]\nmode = [\n', "invalid spec"),
    ('runs = 3\n[[grid]]\nmode = "3d"\n', "unknown top-level key `runs`"),
])
def test_bad_specs_get_clear_errors(tmp_path, body, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_spec(spec(tmp_path, body))


def _run_tiny(tmp_path, engine, algos='["ddpg", "ppo"]', **kw):
    path = spec(tmp_path, TINY.format(algos=algos))
    logs = []
    results = sweep(path, tmp_path / "sweep", engine=engine, log=logs.append, **kw)
    return results, logs


@pytest.mark.slow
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
    # A finished run made with other settings (say older defaults) keeps its name: refused, not reused.
    rd = RunDir(done)
    made = rd.settings()
    rd.write_settings(replace(made, algo_config={**made.algo_config, "actor_lr": 0.5}))
    with pytest.raises(ConfigError, match=f"other settings .* e.g. {done.name}"):
        _run_tiny(tmp_path, "local", workers=1)
    # One made before a hyperparameter was added lacks its key: absent reads as the default
    # (a new hyperparameter's default trains as before), so it is reused; at another value it
    # would not be.
    older = {k: v for k, v in made.algo_config.items() if k != "invert_gradients"}
    assert len(older) == len(made.algo_config) - 1
    rd.write_settings(replace(made, algo_config=older))
    results, logs = _run_tiny(tmp_path, "local", workers=1)
    assert "8 finished, 0 to run" in logs[0] and not results
    # So is one made on other physics, or on physics it did not record.
    for physics in ("0" * 16, ""):
        rd.write_settings(replace(made, physics=physics))
        with pytest.raises(ConfigError, match=f"physics.* e.g. {done.name}"):
            _run_tiny(tmp_path, "local", workers=1)
    rd.write_settings(made)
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


def _entry(minutes):
    return {"spec": "t.toml", "engine": "local", "cores": 2, "ran": 4, "wall_min": minutes}


@pytest.mark.slow
def test_an_archive_holds_finished_runs_compactly_restores_them_as_finished_and_reports_alike(tmp_path):
    results, _ = _run_tiny(tmp_path, "local", algos='["ars"]', workers=1)
    src, arch, fresh = tmp_path / "sweep", tmp_path / "archive", tmp_path / "fresh"
    (src / "study.json").write_text(json.dumps({"targets": {"a": _entry(1.0)}}))
    unfinished = src / "runs" / results[0]["name"]
    (unfinished / "summary.json").rename(unfinished / "held.json")
    assert archive(src, arch) == 3 and archive(src, arch) == 0  # the unfinished run waits; nothing twice
    (unfinished / "held.json").rename(unfinished / "summary.json")
    assert archive(src, arch) == 1
    assert not list(arch.glob("runs/*/checkpoint.pt")) and not list(arch.glob("runs/*/events.*"))
    (fresh / "study.json").parent.mkdir()
    (fresh / "study.json").write_text(json.dumps({"targets": {"b": _entry(2.0)}}))
    assert archive(arch, fresh) == 4
    assert set(json.loads((fresh / "study.json").read_text())["targets"]) == {"a", "b"}
    # Restored runs are finished: the same sweep into the fresh directory trains nothing.
    assert sweep(spec(tmp_path, TINY.format(algos='["ars"]')), fresh, engine="local", workers=1, log=lambda _: None) == []
    a, b = aggregate(src), aggregate(fresh)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].test == b[k].test
        assert a[k].metrics["final_reward"][0] == pytest.approx(b[k].metrics["final_reward"][0], abs=1e-4)
    assert (report(fresh) / "report.md").read_text().count("| ars |") >= 2
    # A group's runs from two simulators would make one statistic of two: refused.
    pair = next(g for g in aggregate(fresh).values() if len(g.runs) > 1).runs
    odd = RunDir(fresh / "runs" / pair[0].name)
    odd.write_settings(replace(odd.settings(), physics="0" * 16))
    with pytest.raises(ConfigError, match=f"{pair[0].name} and {pair[1].name} .* different physics"):
        aggregate(fresh)
    # A run archived under other hyperparameters keeps its name, and is not restored as this spec's.
    stale = RunDir(arch / "runs" / results[1]["name"])
    old = stale.settings()
    stale.write_settings(replace(old, algo_config={**old.algo_config, "step": 0.5}))
    runs = load_spec(spec(tmp_path, TINY.format(algos='["ars"]')))[1]
    assert archive(arch, tmp_path / "other", runs) == 3
    assert not (tmp_path / "other" / "runs" / results[1]["name"]).exists()
    # Nor one made on other physics.
    stale.write_settings(replace(old, physics="0" * 16))
    assert archive(arch, tmp_path / "third", runs) == 3
    assert not (tmp_path / "third" / "runs" / results[1]["name"]).exists()
    # Archiving anew replaces a copy made with other settings.
    assert archive(src, arch) == 1 and RunDir(arch / "runs" / results[1]["name"]).settings().same_run(old)


@pytest.mark.slow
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


def test_the_specs_that_ship_with_pead_load_by_name():
    assert {"paper", "extension", "ddpg_noise"} <= set(SPECS)
    name, runs = load_spec("paper", {"preset": "hard"})
    # Per algorithm: 3-D and 6-D, and PEAD at three extension points, 5 seeds each.
    assert name == "paper" and len(runs) == 2 * (2 + 3) * 5 and {r.train["preset"] for r in runs} == {"hard"}


@pytest.mark.slow
def test_every_spec_and_study_target_that_ships_with_pead_loads(shipped_profiles):
    # A shipped spec that names a profile or key the code no longer has fails here, not at a user's run.
    for name in SPECS:
        assert load_spec(name)[1], name
    for name, path in TARGETS.items():
        assert load_spec(str(path))[1], name


def test_a_spec_error_names_the_file(tmp_path):
    path = spec(tmp_path, '[[grid]]\nmodee = ["3d"]\n')
    with pytest.raises(ConfigError, match=f"{path}: invalid spec"):
        load_spec(path)
    with pytest.raises(ConfigError, match="nope.toml"):
        load_spec(tmp_path / "nope.toml")


#: One run of DDPG's default profile, killed after its first updates (episode 30) and after
#: its extension.
RESUMABLE = """
name = "resumable"
[base]
episodes = 36
extend_at = "32"
num_envs = 2
eval_episodes = 2
[[grid]]
algo = "ddpg"
mode = "pead"
seed = 3
"""


@pytest.mark.slow
@pytest.mark.timeout(400)
def test_a_sweep_killed_by_sigkill_and_relaunched_ends_as_an_uninterrupted_one(tmp_path):
    path = spec(tmp_path, RESUMABLE)
    cmd = [sys.executable, "-m", "pead.cli", "sweep", str(path), "--out"]
    # The uninterrupted sweep runs beside the killed one: the kill follows progress.csv, not time.
    whole = subprocess.Popen([*cmd, str(tmp_path / "ref")], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    # Its own process group: the kill takes the sweep and its workers, as kill -9 of a job does.
    proc = subprocess.Popen([*cmd, str(tmp_path / "cut")], stdout=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 200
    while proc.poll() is None and time.monotonic() < deadline:
        # The one run's directory (named by the profile the sweep's process resolves).
        progress = list((tmp_path / "cut" / "runs").glob("*/progress.csv"))
        if progress and len(progress[0].read_text().splitlines()) > 33:  # header + 33 rows
            break
        time.sleep(0.01)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    name = progress[0].parent.name
    assert not (tmp_path / "cut" / "runs" / name / "summary.json").exists()
    subprocess.run([*cmd, str(tmp_path / "cut")], check=True, capture_output=True)
    assert whole.wait(timeout=200) == 0, whole.stderr.read().decode()[-2000:]
    ref, cut = (RunDir(tmp_path / d / "runs" / name) for d in ("ref", "cut"))
    assert cut.progress()["reward"].tolist() == ref.progress()["reward"].tolist()
    evals = [json.loads((d.path / "eval.json").read_text()) for d in (ref, cut)]
    assert evals[1] == evals[0]
