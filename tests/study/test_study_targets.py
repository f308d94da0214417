"""Study v0.3 as ``pead reproduce`` targets (issue 25): together they cover the study the issue
asks for (every learner × 3-D / 6-D / PEAD at the paper's extension points on the named plants
and the family, 10 seeds where a headline claim looks, the faithful rows, extension.toml), each
fits an hour on 2 cores by the per-run costs, no run is in two of them; the command lists them,
runs one into the study's storage and reports it."""

import json
from pathlib import Path

import pytest

from pead import _native
from pead.agents import ALGOS
from pead.cli import main
from pead.learn.rundir import RunDir
from pead.learn.settings import TrainConfig
from pead.study import sweep as sweep_mod
from pead.study.sweep import ARCHIVE_DIR, TARGETS, estimate_minutes, load_spec, load_target, run_summaries

CORE = ("paper", "paper-edge", "hard")
FAMILY = tuple(p for p in _native.preset_names() if p.startswith("cell-"))
#: The groups a headline claim names: the paper's learners on the three named plants.
HEADLINE = {"ddpg", "ppo"}
#: Episodes and PEAD's extension point per learner: the paper's (DDPG 300 @150, PPO 1200 @800);
#: TD3 and SAC take DDPG's, ARS (an episode-based learner, like PPO) PPO's.
BUDGET = {"ppo": (1200, "800"), "ars": (1200, "800")}


@pytest.fixture
def shipped(shipped_profiles):
    """The profiles the package ships, which the targets run under (conftest hides them elsewhere)."""


def _values(algo, profile):
    """A profile by its values: "paper" for a tuned profile whose search kept the paper's values
    (PPO's), whose runs are the paper profile's bit for bit, so the study runs them once."""
    same = ALGOS[algo].profile(profile) == ALGOS[algo].profile("paper")
    return "paper" if same else profile


def _cells(targets):
    """(algo, mode, extension point, preset, profile by value) → seeds, over every 3-D / 6-D /
    PEAD run."""
    cells: dict[tuple, set[int]] = {}
    for t in targets:
        for r in t.runs:
            tc = TrainConfig(**r.train)
            if tc.stages or tc.env:
                continue
            ext = tc.extend_at if tc.mode == "pead" else ""
            cells.setdefault((r.algo, tc.mode, ext, tc.preset, _values(r.algo, tc.profile)), set()).add(tc.seed)
            assert tc.episodes == BUDGET.get(r.algo, (300, ""))[0], r.name
    return cells


@pytest.mark.slow
def test_the_targets_cover_issue_25s_study(shipped):
    targets = [load_target(n) for n in TARGETS if n != "extension"]
    cells = _cells(targets)
    for algo in ALGOS:
        default = _values(algo, ALGOS[algo].default_profile())
        ext = BUDGET.get(algo, (0, "150"))[1]
        for mode in ("3d", "6d", "pead"):
            key = (algo, mode, ext if mode == "pead" else "")
            for preset in CORE:
                want = 10 if algo in HEADLINE else 5
                assert len(cells.get((*key, preset, default), ())) >= want, (key, preset)
            # The faithful-reproduction rows: the paper's values on the cited cell.
            assert len(cells.get((*key, "paper", "paper"), ())) >= (10 if algo in HEADLINE else 5), key
            for preset in FAMILY:  # the cut: TD3, SAC and ARS do not run on the family
                assert len(cells.get((*key, preset, default), ())) == (5 if algo in HEADLINE else 0), (key, preset)
    # extension.toml on `paper`: the same runs as the spec that ships with pead.
    assert {r.name for r in load_target("extension").runs} == {r.name for r in load_spec("extension")[1]}


@pytest.mark.slow
def test_each_target_fits_an_hour_on_two_cores_and_no_run_is_in_two(shipped):
    seen: dict[str, str] = {}
    for name in TARGETS:
        t = load_target(name)
        assert t.minutes(workers=2) <= 60, f"{name}: {t.minutes(2):.0f} min on 2 cores"
        for r in t.runs:
            assert seen.setdefault(r.name, name) == name, f"{r.name} in {seen[r.name]} and {name}"
    assert len(seen) == 648


def test_the_estimate_hands_runs_to_the_first_free_worker():
    _, runs = load_spec(TARGETS["edge-ddpg-ppo"])  # 30 PPO runs of 2.25 min, then 30 DDPG of 1
    assert estimate_minutes(runs, 2) == pytest.approx(15 * 2.25 + 15 * 1.0)
    assert estimate_minutes(runs[:3], 2) == pytest.approx(4.5)  # the third waits for a free worker
    assert estimate_minutes(runs, 60) == pytest.approx(2.25)


@pytest.mark.slow
def test_reproduce_lists_the_targets_and_one_targets_runs(shipped, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "--target", "all", "--dry-run", "--workers", "2"]) == 0
    out = capsys.readouterr().out.splitlines()
    table = {line.split()[0]: line.split()[1:4] for line in out[1:-1]}
    assert table["paper-ddpg"] == ["60", "0", "30.0"] and table["paper-ppo-faithful"] == ["30", "0", "33.8"]
    assert table["all"] == ["648", "0", "593.2"] and set(table) == {*TARGETS, "all"}
    assert main(["reproduce", "--target", "paper-ppo-faithful", "--dry-run", "--workers", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 31 and lines[0].startswith("ppo-3d-paper-s0")
    assert lines[-1].startswith("target paper-ppo-faithful: 30 runs (0 finished) from ") and \
        "into runs/study-v03/runs, est. 34 min on 2 workers, profiles ppo paper" in lines[-1]
    assert not (tmp_path / "runs").exists(), "a dry run trains nothing"


def _one_line_error(argv, capsys, culprit):
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and len(err.strip().splitlines()) == 1 and culprit in err, err


def test_reproduce_mistakes_are_one_line(tmp_path, capsys):
    _one_line_error(["reproduce", "--target", "nope", "--dry-run"], capsys, "--target nope: no such target")
    _one_line_error(["reproduce", "--target", "paper-ppo-faithful", "--preset", "hard", "--dry-run"], capsys, "--preset")
    _one_line_error(["reproduce", "--target", "paper-ppo-faithful", "--profile", "paper", "--dry-run"], capsys, "--profile")
    _one_line_error(["reproduce", "--out", str(tmp_path), "--storage", "file:///x", "--dry-run"], capsys, "--storage")
    _one_line_error(["reproduce", "--summary", str(tmp_path)], capsys, "no finished runs")


TINY = """
name = "tiny"
[base]
algo = "ddpg"
episodes = 2
mode = "3d"
num_envs = 2
threads = 1
eval_episodes = 1
[[grid]]
seed = 0
"""


@pytest.mark.slow
def test_a_target_runs_into_the_study_storage_and_reports_it(tmp_path, monkeypatch, capsys):
    # A 2-episode target in place of the study's, at a storage URI (issue 24 left --storage off reproduce).
    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY)
    monkeypatch.setattr(sweep_mod, "TARGETS", {"tiny": spec})
    monkeypatch.setenv("PEAD_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("PEAD_SCRATCH", str(tmp_path / "scratch"))
    monkeypatch.chdir(tmp_path)
    store = f"file://{tmp_path}/store"
    assert main(["reproduce", "--target", "tiny", "--storage", store, "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "target tiny: 1 runs in " in out and "## Claims × plants × learners" in out
    assert [p.parent.name for p in (tmp_path / "store" / "runs").glob("*/summary.json")] == \
        [load_spec(spec)[1][0].name]
    study = json.loads((tmp_path / "store" / "study.json").read_text())
    assert study["targets"]["tiny"]["ran"] == 1 and study["targets"]["tiny"]["est_min"] == pytest.approx(0.0, abs=0.1)
    assert study["targets"]["tiny"]["workers"] == 1 and study["targets"]["tiny"]["spec"] == str(spec)  # not shipped
    # The report lives in the local copy of the storage, with the target's wall time; a dry run
    # then counts the run finished.
    report = next((tmp_path / "cache").rglob("report/report.md")).read_text()
    assert "Target tiny: 1 runs in " in report and "## Claims × plants × learners" in report
    assert not (tmp_path / "runs").exists()
    assert main(["reproduce", "--target", "tiny", "--storage", store, "--dry-run"]) == 0
    assert "target tiny: 1 runs (1 finished)" in capsys.readouterr().out
    # Launched again with every run finished (to rebuild the report), it keeps the wall time of
    # the launch that trained them.
    assert main(["reproduce", "--target", "tiny", "--storage", store, "--workers", "1"]) == 0
    assert "target tiny: 0 runs in " in capsys.readouterr().out
    assert json.loads((tmp_path / "store" / "study.json").read_text())["targets"]["tiny"] == study["targets"]["tiny"]


@pytest.mark.slow
def test_every_archived_run_is_one_a_target_still_asks_for(shipped):
    # The committed compact copy (pead reproduce --archive) is restored as finished: each of its
    # runs must be a target's run with today's settings, and whole.
    arch = Path(__file__).resolve().parents[2] / ARCHIVE_DIR
    if not arch.is_dir():
        pytest.skip(f"no {ARCHIVE_DIR} in this checkout")
    runs = {r.name: r for n in TARGETS for r in load_target(n).runs}
    archived = run_summaries(arch)
    assert archived, f"{ARCHIVE_DIR} holds no finished run"
    for s in archived:
        rd = RunDir(arch / "runs" / s.name)
        assert s.name in runs, f"{s.name}: in no target (remove it from {ARCHIVE_DIR})"
        assert runs[s.name].made(rd.settings()), f"{s.name}: archived under other settings than its target's today"
        assert len(rd.progress()["reward"]) == s.episodes == TrainConfig(**runs[s.name].train).episodes
    # Its wall times name the shipped spec of each target, not a directory of the machine that ran it.
    for name, t in json.loads((arch / "study.json").read_text())["targets"].items():
        assert t["spec"] == f"pead/experiments/study-v03/{name}.toml" and t["workers"] >= 1
