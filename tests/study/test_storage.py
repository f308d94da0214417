"""Run storage without Ray: a scratch run directory synced to an fsspec URI (``memory://``) at
every checkpoint and on leaving, summary last; a stored sweep mirrored for the report; URIs
that workers could not reach or no filesystem serves are one-line errors."""

import json
import time
import uuid

import pytest

from pead.errors import ConfigError
from pead.learn.rundir import RunDir
from pead.study import storage as storage_module
from pead.study.report import aggregate
from pead.study.storage import Storage, is_uri, scratch_dir, synced_run
from pead.study.sweep import sweep



def _fake_run(root, name, seed, reward):
    """A finished run as the report's aggregation reads it: progress.csv and summary.json."""
    d = root / "runs" / name
    d.mkdir(parents=True)
    (d / RunDir.PROGRESS).write_text("episode,reward\n" + "".join(f"{i + 1},{reward}\n" for i in range(20)))
    held = {"episodes": 2, "reward": reward, "success": 1.0, "peak_force_n": 1.0, "peak_moment_nm": 0.1,
            "mean_force_n": 1.0}
    (d / RunDir.SUMMARY).write_text(json.dumps({
        "name": name, "algo": "ddpg", "train": {"mode": "6d", "seed": seed, "preset": "paper"},
        "eval": {"seed": seed, "held_out": {"trained": held}}}))


@pytest.fixture
def memory():
    store = Storage(f"memory://pead-test-{uuid.uuid4().hex[:8]}")
    yield store
    store.fs.rm(store.path(""), recursive=True)


def test_a_local_path_is_the_run_directory_itself(tmp_path):
    assert not is_uri(tmp_path) and is_uri("file:///x") and is_uri("s3://b/k")
    with synced_run(Storage(tmp_path), "runs/a") as path:
        assert path == tmp_path / "runs" / "a"


def test_a_run_syncs_at_each_checkpoint_and_on_leaving_summary_last(memory, tmp_path, monkeypatch):
    monkeypatch.setenv("PEAD_SCRATCH", str(tmp_path / "scratch"))
    with synced_run(memory, "runs/r") as path:
        assert path == scratch_dir(memory, "runs/r") and str(path).startswith(str(tmp_path / "scratch"))
        (path / RunDir.CONFIG).write_text("{}")
        (path / RunDir.PROGRESS).write_text("episode\n1\n")
        (path / "checkpoint.pt12345.tmp").write_text("half")  # the trainer's temporary: never synced
        (path / RunDir.CHECKPOINT).write_bytes(b"v1")
        deadline = time.time() + 5
        while not memory.exists(f"runs/r/{RunDir.CHECKPOINT}") and time.time() < deadline:
            time.sleep(0.05)
        assert memory.files("runs/r") == [RunDir.CHECKPOINT, RunDir.CONFIG, RunDir.PROGRESS], \
            "a new checkpoint is synced while the run trains, with the files it goes with"
        (path / RunDir.SUMMARY).write_text("{}")
        order = []
        real_put = Storage.put
        monkeypatch.setattr(Storage, "put", lambda self, local, rel: (order.append(local.name), real_put(self, local, rel)))
        (path / RunDir.PROGRESS).write_text("episode\n1\n2\n")
    assert order == [RunDir.PROGRESS, RunDir.SUMMARY], "only what changed; the summary, which marks it finished, last"
    assert memory.finished("r") and not path.exists(), "the scratch copy goes once synced"
    # A later attempt starts from what the storage holds.
    with synced_run(memory, "runs/r") as again:
        assert (again / RunDir.PROGRESS).read_text() == "episode\n1\n2\n"
        assert sorted(p.name for p in again.iterdir()) == memory.files("runs/r")


def test_a_stored_sweep_is_mirrored_for_the_report_with_its_study_wall_times(memory, tmp_path):
    for s in range(2):
        _fake_run(tmp_path / "local", f"d-{s}", s, 1.0 + s)
    for p in sorted((tmp_path / "local").rglob("*.*")):
        memory.put(p, str(p.relative_to(tmp_path / "local")))
    memory.write_text("sweep.json", json.dumps({"name": "x"}))
    memory.write_text("study.json", json.dumps({"targets": {"t": {"wall_min": 3.0}}}))
    local = memory.mirror(tmp_path / "cache")
    assert json.loads((local / "sweep.json").read_text()) == {"name": "x"}
    assert json.loads((local / "study.json").read_text())["targets"]["t"]["wall_min"] == 3.0
    assert [g.seeds for g in aggregate(local).values()] == [2]
    assert Storage(tmp_path / "local").mirror() == tmp_path / "local", "a path is read in place"
    with pytest.raises(ConfigError, match="no runs/"):
        Storage(memory.location + "/elsewhere").mirror(tmp_path / "c2")


def test_storage_workers_cannot_reach_or_no_filesystem_serves_is_an_error(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text('[[grid]]\nmode = "3d"\nepisodes = 1\n')
    with pytest.raises(ConfigError, match="storage `memory://s` lives in one process"):
        sweep(spec, "memory://s", log=lambda *_: None)
    with pytest.raises(ConfigError, match="storage bogus://x: no filesystem"):
        Storage("bogus://x").exists("runs")
    with pytest.raises(ConfigError, match="max_retries"):
        sweep(spec, tmp_path / "s", max_retries=-1, log=lambda *_: None)


def test_the_watcher_polls_often_enough_for_tiny_runs():
    assert storage_module.POLL_S <= 0.5


def test_a_scheme_fsspec_cannot_serve_goes_through_pyarrow(tmp_path, monkeypatch):
    pytest.importorskip("pyarrow.fs")
    import fsspec

    def no_package(uri):
        raise ImportError("Install s3fs to access S3")  # as fsspec says for s3:// without s3fs

    monkeypatch.setattr(fsspec.core, "url_to_fs", no_package)
    store = Storage(f"file://{tmp_path / 'store'}")  # pyarrow's LocalFileSystem stands in for its S3
    assert type(store.fs).__name__ == "ArrowFSWrapper"
    (tmp_path / "a.txt").write_text("a")
    store.put(tmp_path / "a.txt", "runs/r/a.txt")
    store.write_text("sweep.json", "{}")
    assert store.files("runs") == ["r/a.txt"] and store.read_text("sweep.json") == "{}"
    assert store.pull("runs/r", tmp_path / "back") == 1 and (tmp_path / "back" / "a.txt").read_text() == "a"


@pytest.mark.slow
def test_a_local_sweep_at_a_uri_trains_in_scratch_and_a_relaunch_resumes_from_the_storage(tmp_path, monkeypatch):
    monkeypatch.setenv("PEAD_SCRATCH", str(tmp_path / "scratch"))
    spec = tmp_path / "spec.toml"
    spec.write_text('[base]\nepisodes = 4\nmode = "3d"\nnum_envs = 2\nthreads = 1\neval_episodes = 2\n'
                    'checkpoint_every = 2\n[[grid]]\nseed = 0\n')
    uri, store = f"file://{tmp_path / 'store'}", tmp_path / "store"
    (res,) = sweep(spec, uri, workers=1, log=lambda *_: None)
    run = store / "runs" / res["name"]
    assert RunDir(run).is_finished() and not list((tmp_path / "scratch").rglob(RunDir.CHECKPOINT))
    before = (run / RunDir.PROGRESS).read_text()
    (run / RunDir.SUMMARY).unlink()  # as if lost after training, before the summary was synced
    logs = []
    sweep(spec, uri, workers=1, log=logs.append)
    assert "0 finished, 1 to run" in logs[0]
    assert (run / RunDir.PROGRESS).read_text() == before, \
        "resumed from the stored checkpoint: its episodes, wall times included, as they were"
    assert json.loads((store / "sweep.json").read_text())["outcomes"][res["name"]]["status"] == "done"
