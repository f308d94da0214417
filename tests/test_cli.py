"""The pead command reads well and rejects bad options."""

import subprocess
import sys

import pytest

from pead.cli import main


def test_train_help_documents_every_option():
    out = subprocess.run([sys.executable, "-m", "pead.cli", "train", "--help"], capture_output=True, text=True, check=True).stdout
    for opt in ("--algo", "--mode", "--stages", "--extend-at", "--episodes", "--seed", "--num-envs", "--out",
                "--device", "--resume", "--checkpoint-every", "--plateau-patience"):
        assert opt in out
    text = " ".join(out.split())
    assert "extended to 6-D" in text and "(default: 150)" in text and "plateau rule" in text


def test_bad_mode_is_an_argparse_error():
    with pytest.raises(SystemExit) as e:
        main(["train", "--mode", "9d"])
    assert e.value.code == 2


def test_cli_train_runs_a_tiny_ddpg(tmp_path, capsys):
    assert main(["train", "--mode", "3d", "--episodes", "2", "--num-envs", "2", "--threads", "1", "--out", str(tmp_path)]) == 0
    assert "wrote" in capsys.readouterr().out and (tmp_path / "progress.csv").exists()


def test_cli_resume_of_a_finished_run_keeps_its_episodes(tmp_path, capsys):
    args = ["--mode", "3d", "--episodes", "2", "--num-envs", "2", "--threads", "1", "--out", str(tmp_path)]
    assert main(["train", *args]) == 0
    assert main(["train", "--resume", str(tmp_path)]) == 0
    assert "2 episodes" in capsys.readouterr().out.splitlines()[-2]


def test_config_command_lists_every_key_with_unit_and_bound(capsys):
    from pead import _native

    assert main(["config"]) == 0
    out = capsys.readouterr().out
    for spec in _native.config_schema():
        assert f"| {spec['key']} | {spec['unit']} | {spec['bound']} |" in out


def test_every_preset_is_a_cli_choice():
    from pead import _native
    from pead.cli import PRESETS

    assert PRESETS == _native.preset_names() and {"paper", "paper-isotropic", "hard"} <= set(PRESETS)
    with pytest.raises(SystemExit):
        main(["train", "--preset", "nope"])


@pytest.mark.slow
def test_record_writes_a_rerun_file_and_a_gif_per_corner(tmp_path, capsys):
    rrd, vid = tmp_path / "k.rrd", tmp_path / "vid"
    assert main(["record", "--preset", "paper-isotropic", "--rerun", str(rrd), "--video", str(vid)]) == 0
    assert rrd.stat().st_size > 0
    assert sorted(p.name for p in vid.iterdir()) == ["fig7_positive.gif", "fig8_negative.gif"]
    with pytest.raises(SystemExit):
        main(["record", "--action", "0,0,0"])


@pytest.mark.slow
def test_eval_of_a_run_records_its_policy_to_rerun(tmp_path, capsys):
    out, rrd = tmp_path / "run", tmp_path / "run.rrd"
    assert main(["train", "--mode", "pead", "--extend-at", "1", "--episodes", "2", "--num-envs", "2",
                 "--threads", "1", "--out", str(out)]) == 0
    assert main(["eval", str(out), "--episodes", "2", "--rerun", str(rrd), "--corner", "positive"]) == 0
    import rerun as rr

    rows = {line.split()[0]: line for line in rr.chunk.RrdReader(rrd).store().summary().splitlines()}
    assert "/scalars/action_dim" in rows and "/world/pegs" in rows
