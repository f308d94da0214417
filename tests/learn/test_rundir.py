"""RunDir: the one reader of a run directory, its name scheme and its final reward."""

import json
from dataclasses import replace

import numpy as np
import pytest

from pead.errors import ConfigError
from pead.learn.rundir import RunDir, RunSettings, RunSummary, final_reward, run_name
from pead.learn.settings import TrainConfig


def test_settings_round_trip_and_old_files_get_the_default_profile(tmp_path):
    rd = RunDir(tmp_path)
    s = RunSettings("ppo", TrainConfig(mode="3d", seed=2, profile="tuned"), {"clip": 0.1})
    rd.write_settings(s)
    assert rd.settings() == s and rd.settings().profile == "tuned"
    assert json.loads((tmp_path / RunDir.CONFIG).read_text())["profile"] == "tuned"
    old = {"algo": "ddpg", "train": {"mode": "6d"}, "ddpg": {}}  # before profiles existed
    (tmp_path / RunDir.CONFIG).write_text(json.dumps(old))
    assert rd.settings().profile == "paper" and rd.settings().train.mode == "6d"
    # Between the two: the profile at the top only.
    (tmp_path / RunDir.CONFIG).write_text(json.dumps({**old, "profile": "tuned"}))
    assert rd.settings().profile == "tuned"


def test_a_run_is_the_same_run_only_on_the_same_recorded_physics():
    s = RunSettings("ppo", TrainConfig(mode="3d", seed=2), {"clip": 0.1}, physics="0123456789abcdef")
    assert s.same_run(s) and not s.same_run(replace(s, physics="fedcba9876543210"))
    unknown = replace(s, physics="")  # a run from before the physics was recorded
    assert not unknown.same_run(unknown) and RunSettings.from_json(unknown.to_json()) == unknown


def test_blank_progress_cells_read_as_nan(tmp_path):
    (tmp_path / RunDir.PROGRESS).write_text("episode,reward,q_mean\n1,0.5,\n2,0.25,1.5\n")
    p = RunDir(tmp_path).progress()
    assert p["reward"].tolist() == [0.5, 0.25] and np.isnan(p["q_mean"][0]) and p["q_mean"][1] == 1.5


@pytest.mark.parametrize("text", ["{", "[]", '{"train": {"nope": 1}}', '{"algo": "ddpg"}'])
def test_a_config_that_is_not_a_run_config_names_the_file(tmp_path, text):
    (tmp_path / RunDir.CONFIG).write_text(text)
    with pytest.raises(ConfigError, match="config.json"):
        RunDir(tmp_path).settings()


def test_a_missing_checkpoint_or_summary_names_the_file(tmp_path):
    with pytest.raises(ConfigError, match="checkpoint.pt: no such file"):
        RunDir(tmp_path).checkpoint()
    with pytest.raises(ConfigError, match="summary.json: no such file"):
        RunDir(tmp_path).summary()
    assert not RunDir(tmp_path).is_finished()


def test_a_summary_round_trips_and_marks_the_run_finished(tmp_path):
    rd = RunDir(tmp_path)
    s = RunSummary("ddpg-3d-paper-s0", "ddpg", {"mode": "3d"}, episodes=3, final_reward=1.5)
    rd.write_summary(s)
    assert rd.is_finished() and rd.summary() == s


def test_one_name_scheme_spells_the_run_and_hashes_the_rest():
    assert run_name("ddpg", TrainConfig(mode="3d")) == "ddpg-3d-paper-s0"
    assert run_name("ddpg", TrainConfig(extend_at="150", seed=4)) == "ddpg-3d-6d-x150-paper-s4"
    # Execution settings never enter the name; results-changing ones add a stable hash.
    assert run_name("ppo", TrainConfig(mode="6d", threads=1, device="auto")) == "ppo-6d-paper-s0"
    tuned = run_name("ddpg", TrainConfig(mode="3d"), {"noise_std": 0.1})
    assert tuned.startswith("ddpg-3d-paper-s0-") and tuned == run_name("ddpg", TrainConfig(mode="3d"), {"noise_std": 0.1})
    assert RunDir.of("ddpg", TrainConfig(mode="3d")).path.as_posix() == "runs/ddpg-3d-paper-s0"


def test_final_reward_is_the_mean_of_the_last_tenth_and_at_least_one_episode():
    assert final_reward(np.arange(20.0)) == pytest.approx(18.5)
    assert final_reward([3.0, 7.0]) == 7.0


def _finished_run(path, rewards):
    rd = RunDir(path)
    rd.write_settings(RunSettings("ars", TrainConfig(mode="pead", extend_at="2", episodes=len(rewards), seed=3), {}))
    n = len(rewards)
    rows = [f"{i + 1},{r!r},{i % 2 == 0},{7.5 + i},0.1,{3 if i < 2 else 6},{0.5 * i},0.0,0.0,,,,,," for i, r in enumerate(rewards)]
    (path / RunDir.PROGRESS).write_text("episode,reward,success,peak_force_n,peak_moment_nm,action_dim,wall_time_s,"
                                        "opt_time_s,extension_time_s,q_mean,return_to_go_mean,q_return_corr,"
                                        "saturation_max,unexpressed_grad,policy_std_mean\n" + "\n".join(rows) + "\n")
    (path / RunDir.CHECKPOINT).write_bytes(b"weights")
    (path / "events.out.tfevents.1.vm").write_bytes(b"events")
    rd.write_summary(RunSummary("ars-x", "ars", {"mode": "pead", "extend_at": "2", "seed": 3}, episodes=n,
                                final_reward=float(rewards[-1]), eval={"held_out": {"trained": {"reward": 1.25}}}))
    return rd


def test_a_compact_copy_keeps_settings_summary_and_the_curve_the_report_reads(tmp_path):
    rewards = [13.709567920400469, -4.123456789, 0.000049999, 11.5]
    src = _finished_run(tmp_path / "run", rewards)
    out = src.compact_to(tmp_path / "copy")
    assert sorted(p.name for p in out.path.iterdir()) == [RunDir.CONFIG, RunDir.PROGRESS, RunDir.SUMMARY]
    assert out.is_finished() and out.summary() == src.summary() and out.settings() == src.settings()
    p, q = src.progress(), out.progress()
    assert list(q) == list(RunDir.COMPACT_COLUMNS)
    assert np.abs(q["reward"] - p["reward"]).max() <= 5e-5 and not np.array_equal(q["reward"], p["reward"])
    for c in ("episode", "success", "action_dim"):
        assert q[c].tolist() == p[c].tolist()
    assert (out.file(RunDir.PROGRESS).stat().st_size < src.file(RunDir.PROGRESS).stat().st_size / 2)


def test_an_unfinished_run_has_no_compact_copy(tmp_path):
    rd = _finished_run(tmp_path / "run", [1.0, 2.0, 3.0])
    rd.file(RunDir.SUMMARY).unlink()
    with pytest.raises(ConfigError, match="not finished"):
        rd.compact_to(tmp_path / "copy")
    assert not (tmp_path / "copy" / RunDir.SUMMARY).exists()
