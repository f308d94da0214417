"""Every user mistake the CLI can meet ends in one line on stderr, ``pead COMMAND: error: …``,
naming the argument or file, with exit code 2 and no traceback; ``PEAD_DEBUG=1`` shows it."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pead.cli import main

RUN = "{run}"  # placeholder for a real tiny run directory, copied per case


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "run"
    assert main(["train", "--mode", "3d", "--episodes", "2", "--num-envs", "2", "--threads", "1", "--out", str(out)]) == 0
    return out


def _corrupt(name: str, data: bytes):
    def apply(run: Path) -> None:
        (run / name).write_bytes(data)
    return apply


def _truncate(name: str):
    def apply(run: Path) -> None:
        data = (run / name).read_bytes()
        (run / name).write_bytes(data[: len(data) // 2])
    return apply


def _remove(name: str):
    return lambda run: (run / name).unlink()


def _spec(text: str):
    def apply(run: Path) -> None:
        (run / "spec.toml").write_text(text)
    return apply


CASES = {
    # case: (argv, change to the run directory copy, what the line must name)
    "resume a missing run": (["train", "--resume", "{tmp}/nope"], None, "nope/config.json"),
    "resume a corrupt config.json": (["train", "--resume", RUN], _corrupt("config.json", b"{not json"), "config.json"),
    "resume a config.json of another program": (["train", "--resume", RUN], _corrupt("config.json", b"[1, 2]"), "config.json"),
    "resume a truncated checkpoint": (["train", "--resume", RUN], _truncate("checkpoint.pt"), "checkpoint.pt"),
    "resume a garbage checkpoint": (["train", "--resume", RUN], _corrupt("checkpoint.pt", b"\x00garbage"), "checkpoint.pt"),
    "eval a missing run": (["eval", "{tmp}/nope"], None, "nope/config.json"),
    "eval a truncated config.json": (["eval", RUN], _truncate("config.json"), "config.json"),
    "eval a run without a checkpoint": (["eval", RUN], _remove("checkpoint.pt"), "checkpoint.pt"),
    "eval a truncated checkpoint": (["eval", RUN], _truncate("checkpoint.pt"), "checkpoint.pt"),
    "eval zero episodes": (["eval", RUN, "--episodes", "0"], None, "--episodes"),
    "eval to an unwritable --rerun": (["eval", RUN, "--rerun", f"{RUN}/config.json/x.rrd"], None, "--rerun"),
    "eval a video into a file": (["eval", RUN, "--video", f"{RUN}/config.json"], None, "--video"),
    "sweep a missing spec": (["sweep", "{tmp}/nope.toml", "--out", "{tmp}/s"], None, "nope.toml"),
    "sweep a malformed spec": (["sweep", f"{RUN}/spec.toml", "--out", "{tmp}/s"], _spec("[grid\nmode ="), "spec.toml"),
    "sweep a spec with an unknown key": (["sweep", f"{RUN}/spec.toml", "--out", "{tmp}/s"],
                                         _spec('[[grid]]\nmodee = ["3d"]\n'), "modee"),
    "sweep a spec whose run cannot work": (["sweep", f"{RUN}/spec.toml", "--out", "{tmp}/s"],
                                           _spec('[[grid]]\nmode = "pead"\nepisodes = 10\nextend_at = "50"\n'),
                                           "extend_at"),
    "sweep with a bad --set": (["sweep", "paper", "--out", "{tmp}/s", "--set", "episodes=many"], None, "episodes"),
    "reproduce a missing spec": (["reproduce", "--spec", "{tmp}/nope.toml", "--dry-run"], None, "nope.toml"),
    "reproduce with an archive but no target": (["reproduce", "--archive", "{tmp}/a", "--dry-run"], None, "--archive"),
    "reproduce a target archived from a storage URI": (["reproduce", "--target", "ars", "--storage", "s3://b/s",
                                                         "--archive", "{tmp}/a", "--dry-run"], None, "--archive"),
    "report a directory without runs": (["report", "{tmp}"], None, "no finished runs"),
    "train with an unknown --env key": (["train", "--env", "reward.nope=1"], None, "reward.nope"),
    "train with an --env pair without =": (["train", "--env", "reward.h_z"], None, "reward.h_z"),
    "train with an --env value out of range": (["train", "--env", "reward.h_z=-1"], None, "h_z"),
    "train zero episodes": (["train", "--episodes", "0"], None, "episodes = 0"),
    "train extending after the last episode": (["train", "--mode", "pead", "--extend-at", "50", "--episodes", "10"],
                                               None, "extend_at"),
    "train with an unreadable --extend-at": (["train", "--extend-at", "soon"], None, "extend_at"),
    "train with a negative seed": (["train", "--seed", "-1"], None, "seed"),
    "train with an unknown --algo": (["train", "--algo", "a2c"], None, "a2c"),
    "train with an unknown --mode": (["train", "--mode", "9d"], None, "--mode"),
    "train with a non-integer --episodes": (["train", "--episodes", "ten"], None, "--episodes"),
    "train into a file as --out": (["train", "--out", f"{RUN}/config.json"], None, "--out"),
    "record too few factors": (["record", "--action", "0,0,0"], None, "--action"),
    "record to an unwritable --rerun": (["record", "--rerun", f"{RUN}/config.json/x.rrd"], None, "--rerun"),
    "record with a bad --env": (["record", "--env", "physics.nope=1"], None, "physics.nope"),
    "an unknown command": (["fly"], None, "fly"),
}


@pytest.mark.parametrize("case", CASES)
def test_a_mistake_is_one_line_naming_the_culprit_and_exit_code_2(case, trained, tmp_path, capsys):
    argv, change, culprit = CASES[case]
    run = tmp_path / "run"
    shutil.copytree(trained, run)
    if change:
        change(run)
    argv = [a.replace(RUN, str(run)).replace("{tmp}", str(tmp_path)) for a in argv]
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"pead {argv[0]}: error: ") or (case == "an unknown command" and
                                                                lines[0].startswith("pead: error: ")), lines[0]
    assert culprit in lines[0] and "Traceback" not in err, lines[0]


@pytest.mark.slow
def test_pead_debug_shows_the_traceback_instead(tmp_path):
    env = {**os.environ, "PEAD_DEBUG": "1"}
    r = subprocess.run([sys.executable, "-m", "pead.cli", "eval", str(tmp_path / "nope")], capture_output=True,
                       text=True, env=env)
    assert r.returncode == 1 and "Traceback" in r.stderr and "config.json" in r.stderr
    quiet = subprocess.run([sys.executable, "-m", "pead.cli", "eval", str(tmp_path / "nope")], capture_output=True,
                           text=True)
    assert quiet.returncode == 2 and quiet.stderr.count("\n") == 1 and "Traceback" not in quiet.stderr
