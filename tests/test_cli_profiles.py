"""Hyperparameter profiles at the command line: ``--profile paper|tuned`` on train, demo, sweep
and reproduce, recorded in config.json; the default is ``tuned`` only where a search wrote it,
and asking for a profile that does not exist is one line and exit code 2."""

import json

import pytest

from pead.agents import get, registry
from pead.agents.ddpg import DDPGConfig
from pead.cli import main
from pead.errors import ConfigError
from pead.study.sweep import load_spec

TINY = ["--mode", "3d", "--episodes", "2", "--num-envs", "2", "--threads", "1"]
TUNED = {"actor_lr": 3e-4, "critic_lr": 1.2345678901234567e-3, "tau": 0.01, "batch_size": 128}


@pytest.fixture(autouse=True)
def no_search_yet(tmp_path, monkeypatch):
    """A profiles file without tables, whatever the package's holds."""
    monkeypatch.setattr(registry, "PROFILES_FILE", tmp_path / "none.toml")


@pytest.fixture
def tuned_ddpg(tmp_path, monkeypatch):
    """A profiles file in which ddpg (only) has tuned values."""
    path = tmp_path / "profiles.toml"
    registry.write_profile("ddpg", TUNED, {"study": "s", "budget": 3, "complete": 3, "best_value": 1.5}, path)
    monkeypatch.setattr(registry, "PROFILES_FILE", path)
    return path


def _config(run):
    return json.loads((run / "config.json").read_text())


def _one_line_error(argv, capsys, culprit):
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and culprit in err, err


def test_without_a_search_the_default_profile_is_paper_and_says_so(tmp_path, capsys):
    assert main(["train", *TINY, "--out", str(tmp_path / "run")]) == 0
    assert "profile: paper (ddpg: its defaults, the paper's values where it gives them; ddpg has no tuned profile yet)" in capsys.readouterr().out
    config = _config(tmp_path / "run")
    assert config["profile"] == "paper" and config["ddpg"] == DDPGConfig().__dict__


def test_train_profile_tuned_records_the_tuned_values_and_paper_stays_the_paper(tmp_path, tuned_ddpg, capsys):
    assert main(["train", *TINY, "--out", str(tmp_path / "default")]) == 0
    assert "profile: tuned (ddpg: study s, 3 trials, best 1.5)" in capsys.readouterr().out
    assert main(["train", *TINY, "--profile", "paper", "--out", str(tmp_path / "paper")]) == 0
    tuned, paper = _config(tmp_path / "default"), _config(tmp_path / "paper")
    assert tuned["profile"] == "tuned" and {k: tuned["ddpg"][k] for k in TUNED} == TUNED
    assert paper["profile"] == "paper" and paper["ddpg"] == DDPGConfig().__dict__
    # A resumed run keeps its profile: asking for another is refused.
    _one_line_error(["train", "--resume", str(tmp_path / "paper"), "--profile", "tuned"], capsys, "--profile tuned")


def test_an_unknown_or_missing_profile_is_one_line_and_exit_2(tmp_path, capsys):
    for cmd in (["train"], ["demo"], ["sweep", "paper", "--out", str(tmp_path / "s")], ["reproduce", "--dry-run"]):
        _one_line_error([*cmd, "--profile", "nope"], capsys, "--profile")
    _one_line_error(["train", *TINY, "--profile", "tuned"], capsys, "ddpg has no tuned profile yet")
    _one_line_error(["reproduce", "--dry-run", "--profile", "tuned"], capsys, "no tuned profile yet")


def test_reproduce_dry_run_names_the_profile_of_each_learner(tuned_ddpg, capsys):
    assert main(["reproduce", "--dry-run"]) == 0
    assert "profiles ddpg tuned, ppo paper" in capsys.readouterr().out  # each learner's default
    assert main(["reproduce", "--dry-run", "--profile", "paper"]) == 0
    assert "profiles ddpg paper, ppo paper" in capsys.readouterr().out
    _one_line_error(["reproduce", "--dry-run", "--profile", "tuned"], capsys, "ppo has no tuned profile yet")


def test_a_sweep_spec_sets_hyperparameters_over_its_profile(tmp_path, tuned_ddpg):
    spec = tmp_path / "spec.toml"
    spec.write_text('[base]\nepisodes = 4\nmode = "3d"\nddpg.tau = 0.02\n[[grid]]\nprofile = ["paper", "tuned"]\n')
    _, (paper, tuned) = load_spec(spec)
    assert paper.train["profile"] == "paper" and paper.hyper == {"tau": 0.02}
    assert tuned.train["profile"] == "tuned" and tuned.hyper == {**TUNED, "tau": 0.02}
    assert paper.name != tuned.name
    _, (default,) = load_spec(spec, {"profile": "paper"})  # --profile / --set profile= win over the spec
    assert default.hyper == {"tau": 0.02}
    spec.write_text('[[grid]]\nalgo = "ppo"\nprofile = "tuned"\n')
    with pytest.raises(ConfigError, match="ppo has no tuned profile yet"):
        load_spec(spec)


def test_the_profiles_file_round_trips_exactly_and_keeps_other_learners(tmp_path, tuned_ddpg):
    registry.write_profile("ppo", {"clip": 0.15}, {"study": "p"}, tuned_ddpg)
    tables = registry.read_profiles(tuned_ddpg)
    assert {k: v for k, v in tables["ddpg"].items() if k != "search"} == TUNED and tables["ppo"]["clip"] == 0.15
    assert get("ddpg").profile("tuned") == DDPGConfig(**TUNED)
    assert get("ddpg").profile("tuned", {"tau": 0.5}).tau == 0.5
    tuned_ddpg.write_text("[ddpg]\nnope = 1\n")
    with pytest.raises(ConfigError, match="profiles.toml.*nope"):
        get("ddpg").profile("paper")
