"""``pead tune``: a tiny search writes a profile that ``pead train`` then uses, survives a SIGKILL
without losing or re-running a finished trial, scores on tuning seeds that no training run
and no report test uses, and searches only real hyperparameters."""

import contextlib
import dataclasses
import json
import os
import signal
import socket
import subprocess
import sys
import time

import optuna
import pytest

from pead.agents import ALGOS, registry
from pead.cli import main
from pead.errors import ConfigError
from pead.learn.rundir import RunDir
from pead.learn.settings import (TRAIN_SEED_STRIDE, TUNE_SEED_STRIDE, held_out_seed, train_env_seeds,
                                 tuning_seeds)
from pead.study import tune as tune_module
from pead.study.tune import STALE_S, SPACES, Choice, IntRange, LogUniform, TuneSpec, fail_dead_trials, open_study

#: Tiny trials: 2 episodes on 2 envs, one thread, one seed, 2 held-out episodes (about 5 s each).
TINY = ["--algo", "ddpg", "--episodes", "2", "--mode", "3d", "--num-envs", "2", "--threads", "1", "--seeds", "0",
        "--eval-episodes", "2", "--workers", "1"]
STUDY = "ddpg-paper-3d-2ep"


def _study(out):
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.load_study(study_name=STUDY, storage=f"sqlite:///{out / 'tune.db'}")


@pytest.mark.slow
def test_tune_writes_a_profile_that_train_profile_tuned_then_uses(tmp_path, monkeypatch, capsys):
    out = tmp_path / "tune"
    assert main(["tune", *TINY, "--budget", "2", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "budget 2, 2 complete, 0 pruned, 0 failed" in text and "chosen: actor_lr=" in text
    table = registry.read_profiles(out / "profile.toml")["ddpg"]
    search = table.pop("search")
    assert search["study"] == STUDY and search["budget"] == 2 and search["complete"] == 2
    assert search["command"].startswith("pead tune --algo ddpg --budget 2 --episodes 2")
    assert set(table) == set(SPACES["ddpg"])
    best = _study(out).best_trial
    assert table == best.params and search["best_value"] == round(best.value, 4)
    # Each trial is an ordinary run directory, scored on its tuning seeds.
    summary = json.loads((out / "trials" / str(best.number) / "s0" / "summary.json").read_text())
    assert summary["eval"]["seed"] == tuning_seeds(0, 2).start and summary["eval"]["seeds"] == "tuning"

    monkeypatch.setattr(registry, "PROFILES_FILE", out / "profile.toml")
    run = tmp_path / "run"
    assert main(["train", "--mode", "3d", "--episodes", "2", "--num-envs", "2", "--threads", "1",
                 "--out", str(run)]) == 0  # the default, now that ddpg has a tuned profile
    assert f"profile: tuned (ddpg: study {STUDY}" in capsys.readouterr().out
    config = json.loads((run / "config.json").read_text())
    assert config["profile"] == "tuned" and config["train"]["profile"] == "tuned"
    assert {k: config["ddpg"][k] for k in table} == table
    # The best trial's run is this very run: trials train through the normal trainer.
    trial_run = RunDir(out / "trials" / str(best.number) / "s0").progress()
    assert trial_run["reward"].tolist() == RunDir(run).progress()["reward"].tolist()

    # A resumed study must keep its objective, and a search directory holds one study.
    with pytest.raises(SystemExit) as e:
        main(["tune", *TINY, "--budget", "3", "--eval-episodes", "3", "--out", str(out)])
    assert e.value.code == 2
    assert "eval_episodes = 2, not 3" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["tune", *TINY, "--budget", "3", "--study-name", "other", "--out", str(out)])
    assert f"holds the trials of study '{STUDY}'" in capsys.readouterr().err


def _finished(out):
    state = optuna.trial.TrialState
    return [(t.params, t.value) for t in _study(out).trials if t.state == state.COMPLETE]


@pytest.mark.slow
def test_a_search_killed_by_sigkill_resumes_without_losing_or_rerunning_a_finished_trial(tmp_path):
    # From DDPG's default profile (the tuned one), as a user's search starts.
    out, whole = tmp_path / "tune", tmp_path / "uninterrupted"
    cmd = [sys.executable, "-m", "pead.cli", "tune", *TINY, "--budget", "4", "--start-from", "tuned", "--out"]
    subprocess.run([*cmd, str(whole)], check=True, capture_output=True, timeout=120)
    cmd = [*cmd, str(out)]
    # Its own process group: the kill takes the search and its trial processes, as kill -9 of a job does.
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.time() + 90
    finished = None
    try:
        while time.time() < deadline and proc.poll() is None:
            time.sleep(0.05)
            # tune.json is written once the study exists; reading tune.db earlier would race the
            # search for its schema (it did: "table study_directions already exists").
            if not (out / "tune.json").exists():
                continue
            try:
                trials = _study(out).trials
            except Exception:  # the study is being created
                continue
            done = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
            if done and any(t.state == optuna.trial.TrialState.RUNNING for t in trials):
                finished = done[0]  # killed while the next trial runs
                break
    finally:
        # A search that ended by itself has left no group to kill: say how it ended instead.
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert finished is not None, (f"the search ended before a trial finished while another ran "
                                  f"(exit {proc.returncode}):\n" + proc.stderr.read().decode()[-2000:])
    killed = [t.number for t in _study(out).trials if t.state == optuna.trial.TrialState.RUNNING]
    assert killed
    summary = out / "trials" / str(finished.number) / "s0" / "summary.json"
    stamp = summary.stat().st_mtime_ns

    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    study = _study(out)
    again = study.trials[finished.number]
    assert (again.state, again.value, again.params) == (finished.state, finished.value, finished.params)
    assert summary.stat().st_mtime_ns == stamp  # never trained or scored again
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    states = [(t.number, t.state.name, t.user_attrs.get("run_of")) for t in study.trials]
    assert len(complete) == 4 and "RUNNING" not in [s for _, s, _ in states], (states, res.stdout)
    for n in killed:  # the trial cut off by the kill is failed, and run again with its values in its run dirs
        assert study.trials[n].state == optuna.trial.TrialState.FAIL
        retry = [t for t in complete if t.user_attrs.get("run_of") == n]
        # Killed while its values were being drawn it may hold only some: those are kept and the
        # rest drawn anew (none of its runs had started).
        dead = study.trials[n].params
        assert len(retry) == 1 and {k: retry[0].params[k] for k in dead} == dead
        assert retry[0].user_attrs["run_dir"] == str(out / "trials" / str(n))
        assert f"trial {n}: its search was killed; marked failed" in res.stdout
    # And it ends as the uninterrupted search: the same trials, values and chosen profile.
    assert _finished(out) == _finished(whole)
    chosen = [{k: v for k, v in registry.read_profiles(d / "profile.toml")["ddpg"].items() if k != "search"}
              for d in (out, whole)]
    assert chosen[0] and chosen[0] == chosen[1]


def test_a_study_whose_schema_another_process_created_first_is_opened_again(tmp_path, monkeypatch):
    calls = []

    class Raced(optuna.storages.RDBStorage):
        def __init__(self, *args, **kwargs):
            calls.append(1)
            if len(calls) == 1:  # what SQLAlchemy raises when the other process's CREATE TABLE won
                raise RuntimeError("(sqlite3.OperationalError) table study_directions already exists")
            super().__init__(*args, **kwargs)

    class Broken(optuna.storages.RDBStorage):
        def __init__(self, *args, **kwargs):
            raise RuntimeError("disk I/O error")

    monkeypatch.setattr(optuna.storages, "RDBStorage", Raced)
    study = tune_module._create_study(optuna, f"sqlite:///{tmp_path / 'tune.db'}", "raced")
    assert len(calls) == 2 and study.study_name == "raced"
    monkeypatch.setattr(optuna.storages, "RDBStorage", Broken)  # any other failure is not retried
    with pytest.raises(RuntimeError, match="disk I/O"):
        tune_module._create_study(optuna, f"sqlite:///{tmp_path / 'other.db'}", "other")


def test_tuning_seeds_are_disjoint_from_training_env_seeds_and_held_out_test_seeds():
    tune = [s for run in range(100) for s in tuning_seeds(run, 1000)]
    assert len(set(tune)) == len(tune)
    train = {s for run in range(100) for s in train_env_seeds(run, 64)}
    test = {held_out_seed(run, n) + i for run in range(100) for n in (20, 100) for i in range(n)}
    assert not set(tune) & train and not set(tune) & test
    # Over the whole ranges: every tuning seed lies above the last training and test seed.
    last_train = train_env_seeds(TRAIN_SEED_STRIDE - 1, TRAIN_SEED_STRIDE)[-1]
    last_test = held_out_seed(2**16 - 1, 2**16) + 2**16
    assert tuning_seeds(0, 1).start > max(last_train, last_test)
    assert tuning_seeds(TUNE_SEED_STRIDE - 1, TUNE_SEED_STRIDE)[-1] < 2**64


@pytest.mark.parametrize("algo", sorted(SPACES))
def test_search_spaces_range_over_real_hyperparameters_and_contain_the_paper_values(algo):
    assert algo in ALGOS
    defaults = {f.name: f.default for f in dataclasses.fields(ALGOS[algo].config_cls)}
    for name, p in SPACES[algo].items():
        assert name in defaults, f"{algo}.{name} is not a hyperparameter"
        paper = defaults[name]
        if isinstance(p, Choice):
            assert paper in p.options and all(type(o) is type(paper) for o in p.options), name
        else:
            assert isinstance(p.low, type(paper)) and p.low <= paper <= p.high, name
            if isinstance(p, LogUniform):
                assert p.low > 0
            if isinstance(p, IntRange):
                assert isinstance(paper, int)


def test_tune_refuses_an_algo_without_a_search_space_or_a_bad_seed_list(capsys):
    for argv, culprit in ((["--algo", "nope"], "nope"), (["--algo", "ddpg", "--seeds", "a,b"], "--seeds"),
                          (["--algo", "ddpg", "--seeds", "1,1"], "--seeds"),
                          (["--algo", "ddpg", "--budget", "0"], "--budget")):
        with pytest.raises(SystemExit) as e:
            main(["tune", *argv])
        err = capsys.readouterr().err
        assert e.value.code == 2 and err.count("\n") == 1 and culprit in err, err


def test_only_trials_whose_driver_is_gone_are_failed_and_queued_again(tmp_path, monkeypatch):
    spec = TuneSpec("ddpg", str(tmp_path), budget=9, episodes=2, mode="3d", seeds=(0,))
    study = open_study(spec)
    gone = subprocess.Popen(["true"])
    gone.wait()
    now = time.time()
    drivers = {"live here": ("me", os.getpid(), now), "dead here": ("me", gone.pid, now),
               "beating elsewhere": ("them", 1, now), "silent elsewhere": ("them", 1, now - STALE_S - 1)}
    monkeypatch.setattr(socket, "gethostname", lambda: "me")
    for case, (host, pid, beat) in drivers.items():
        t = study.ask()
        t.suggest_float("actor_lr", 1e-5, 1e-2, log=True)
        for k, v in {"case": case, "host": host, "pid": pid, "heartbeat": beat}.items():
            t.set_user_attr(k, v)
    study.ask().set_user_attr("case", "asked, driver killed before it said who it is")
    monkeypatch.setattr(tune_module, "ASK_GRACE_S", -1.0)
    assert fail_dead_trials(study, log=lambda _: None) == 3
    state = {t.user_attrs["case"]: t.state.name for t in study.trials if "case" in t.user_attrs}
    assert state == {"live here": "RUNNING", "dead here": "FAIL", "beating elsewhere": "RUNNING",
                     "silent elsewhere": "FAIL", "asked, driver killed before it said who it is": "FAIL"}
    queued = [t for t in study.trials if t.state.name == "WAITING"]
    failed = [t for t in study.trials if t.state.name == "FAIL"]
    assert [t.user_attrs["run_of"] for t in queued] == [t.number for t in failed]
    for dead in failed:  # asked again, each retry draws the dead trial's values
        retry = study.ask()
        assert retry.user_attrs["run_of"] == dead.number
        assert {k: retry.suggest_float(k, 1e-5, 1e-2, log=True) for k in dead.params} == dead.params


@pytest.mark.slow
def test_a_trial_below_the_median_training_reward_is_pruned_and_its_runs_stopped(tmp_path, capsys):
    out = tmp_path / "tune"
    # On paper-edge, whose early rewards spread widely between hyperparameters: some trial falls
    # below the median at a report well before its last episode (pinned by the seeded sampler:
    # trial 8 at episode 4 of 12, so its run still has most of its episodes to go when the
    # driver stops it; with 8 episodes the prune came at 6 of 8, and a driver that polled late
    # found the run done).
    budget = 9
    argv = ["tune", *TINY, "--episodes", "12", "--mode", "pead", "--report-every", "2", "--budget", str(budget),
            "--preset", "paper-edge"]
    assert main([*argv, "--out", str(out)]) == 0
    study = optuna.load_study(study_name="ddpg-paper-edge-pead-12ep", storage=f"sqlite:///{out / 'tune.db'}")
    pruned = [t for t in study.trials if t.state == optuna.trial.TrialState.PRUNED]
    assert pruned and len(study.trials) == budget
    assert f"{budget - len(pruned)} complete, {len(pruned)} pruned" in capsys.readouterr().out
    for t in pruned:  # pruned at least 4 episodes before its run's end
        assert max(t.intermediate_values) <= 8
    # A run still training at the prune is stopped there, never finished or scored. One that
    # ended between two polls (0.5 s; these runs are short, and on a loaded machine the driver
    # polls late) keeps its summary: which of the two happens is timing, so both are pinned.
    stopped = [t for t in pruned if t.user_attrs["stopped_runs"] == 1]
    assert stopped, [t.user_attrs for t in pruned]
    for t in pruned:
        assert RunDir(out / "trials" / str(t.number) / "s0").is_finished() == (t not in stopped)


def test_every_learner_has_a_search_space():
    assert set(SPACES) == set(ALGOS)


@pytest.mark.slow
def test_a_search_over_two_plants_scores_a_trial_by_its_least_gain_over_fixed_k_hat(tmp_path, monkeypatch, capsys):
    # The committed profile as a new study's first trial: a search that continues from it.
    profiles = tmp_path / "profiles.toml"
    start = {"actor_lr": 4e-4, "hidden": 32, "action_l2": 0.1}
    registry.write_profile("ddpg", start, {"study": "earlier"}, profiles)
    monkeypatch.setattr(registry, "PROFILES_FILE", profiles)
    out = tmp_path / "tune"
    assert main(["tune", *TINY, "--budget", "2", "--preset", "paper,paper-edge", "--start-from", "tuned",
                 "--out", str(out)]) == 0
    assert "over fixed K̂ on the tuning seeds (worst of paper,paper-edge)" in capsys.readouterr().out
    study = optuna.load_study(study_name="ddpg-paper+paper-edge-3d-2ep", storage=f"sqlite:///{out / 'tune.db'}")
    first = study.trials[0]
    tuned = ALGOS["ddpg"].profile("tuned")
    assert first.params == {k: getattr(tuned, k) for k in SPACES["ddpg"]} and first.params["action_l2"] == 0.1
    assert first.user_attrs["start_from"] == "tuned"
    for t in study.trials:
        gains = {}
        for preset in ("paper", "paper-edge"):
            held = RunDir(out / "trials" / str(t.number) / f"{preset}-s0").summary().eval["held_out"]
            # Fixed K̂ ran the very episodes the trained policy ran.
            assert held["fixed"]["episodes"] == held["trained"]["episodes"] == 2
            gains[preset] = held["trained"]["reward"] - held["fixed"]["reward"]
            assert t.user_attrs[f"{preset}-s0"]["fixed"] == held["fixed"]["reward"]
        assert t.value == pytest.approx(min(gains.values()), abs=1e-12)


@pytest.mark.slow
def test_a_search_started_from_the_paper_profile_tries_the_papers_values_first(tmp_path):
    out = tmp_path / "tune"
    assert main(["tune", *TINY, "--budget", "1", "--start-from", "paper", "--out", str(out)]) == 0
    study = optuna.load_study(study_name="ddpg-paper-3d-2ep", storage=f"sqlite:///{out / 'tune.db'}")
    paper = ALGOS["ddpg"].profile("paper")
    assert study.trials[0].params == {k: getattr(paper, k) for k in SPACES["ddpg"]}
    assert study.trials[0].user_attrs["start_from"] == "paper"


@pytest.mark.slow
def test_a_search_queues_its_also_try_variants_right_after_the_start_profile(tmp_path):
    out = tmp_path / "tune"
    variant = "invert_gradients=true,noise_std=0.1"
    assert main(["tune", *TINY, "--budget", "2", "--start-from", "paper", "--also-try", variant,
                 "--out", str(out)]) == 0
    trials = _study(out).trials
    paper = {k: getattr(ALGOS["ddpg"].profile("paper"), k) for k in SPACES["ddpg"]}
    assert trials[0].params == paper
    assert trials[1].params == {**paper, "invert_gradients": True, "noise_std": 0.1}
    assert trials[1].user_attrs["also_try"] == variant
    assert json.loads((out / "tune.json").read_text())["study"] == STUDY
    # Resumed without the variant, it is another search: refused by name, not re-queued.
    with pytest.raises(ConfigError, match="started with also_try"):
        open_study(TuneSpec("ddpg", str(out), 2, 2, "3d", "", "paper", "", (0,), 2, 2, 1, start_from="paper"))


@pytest.mark.parametrize("variant, culprit", [
    ("no_such_knob=1", "`no_such_knob` is not a hyperparameter"),
    ("batch_size=48", "batch_size = 48 is outside the search space (32, 64, 128, 256)"),
    ("noise_std=5", "noise_std = 5 is outside the search space (0.02 to 0.4)"),
    ("invert_gradients=maybe", "invert_gradients = maybe is outside"),
])
def test_also_try_refuses_a_key_outside_the_space_or_a_value_outside_its_range(capsys, variant, culprit):
    with pytest.raises(SystemExit) as e:
        main(["tune", "--algo", "ddpg", "--also-try", variant])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and culprit in err, err


def test_tune_refuses_an_unknown_plant_a_repeated_one_or_a_start_without_a_profile(capsys):
    for argv, culprit in ((["--preset", "paper,nope"], "nope"), (["--preset", "paper,paper"], "--preset"),
                          (["--start-from", "tuned"], "no tuned profile")):
        with pytest.raises(SystemExit) as e:
            main(["tune", "--algo", "ddpg", *argv])
        err = capsys.readouterr().err
        assert e.value.code == 2 and err.count("\n") == 1 and culprit in err, err


@pytest.mark.slow
def test_a_search_from_tuned_trains_every_trial_and_writes_its_choice_with_the_profiles_values_outside_the_space(
        tmp_path, monkeypatch):
    # extend_noise is no dimension of DDPG's space: a screen set it by hand after the last search.
    profiles = tmp_path / "profiles.toml"
    registry.write_profile("ddpg", {"hidden": 32, "extend_noise": "inside"}, {"study": "earlier"}, profiles)
    monkeypatch.setattr(registry, "PROFILES_FILE", profiles)
    out = tmp_path / "tune"
    assert main(["tune", *TINY, "--budget", "2", "--start-from", "tuned", "--out", str(out)]) == 0
    trials = _study(out).trials
    assert len(trials) == 2 and "extend_noise" not in trials[1].params
    for t in trials:
        assert RunDir(out / "trials" / str(t.number) / "s0").settings().algo_config["extend_noise"] == "inside"
    assert registry.read_profiles(out / "profile.toml")["ddpg"]["extend_noise"] == "inside"
    assert _study(out).user_attrs["objective"]["fixed"] == {"extend_noise": "inside"}


def test_a_start_profile_with_a_value_outside_the_space_is_refused_by_name(tmp_path, monkeypatch, capsys):
    profiles = tmp_path / "profiles.toml"
    registry.write_profile("ddpg", {"hidden": 48}, {"study": "earlier"}, profiles)
    monkeypatch.setattr(registry, "PROFILES_FILE", profiles)
    with pytest.raises(SystemExit) as e:
        main(["tune", *TINY, "--start-from", "tuned", "--out", str(tmp_path / "tune")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1, err
    assert "hidden = 48 is outside the search space (32, 64, 128)" in err, err


@pytest.mark.parametrize("algo", sorted(SPACES))
def test_every_committed_tuned_profile_lies_in_its_learners_search_space(algo, tmp_path, shipped_profiles):
    # So `pead tune --start-from tuned` can start from it: its first trial is the profile itself.
    spec = TuneSpec(algo, str(tmp_path), 2, 2, "3d", "", "paper", "", (0,), 2, 2, 1, start_from="tuned")
    (values, attrs), = spec.queued()
    tuned = ALGOS[algo].profile("tuned")
    assert values == {k: getattr(tuned, k) for k in SPACES[algo]} and attrs == {"start_from": "tuned"}
    assert ALGOS[algo].config({**spec.fixed(), **values}) == tuned
