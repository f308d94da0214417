"""Sweeps on a 2-node Ray cluster (``ray.cluster_utils.Cluster``) whose nodes share no working
directory: each trains in its own scratch directory (``PEAD_SCRATCH/NODE``) and the storage URI
is the only place they share. A node lost mid-sweep costs nothing: its run is retried from its
last synced checkpoint and ends bit for bit where a clean local-engine run of the same spec
does. `pead sweep --storage` and `pead report` take a path, a ``file://`` URI and (for the
report) ``memory://``; `pead tune --engine ray` trains its trials as tasks at a storage URI."""

import json
import os
import textwrap
import threading
import time

import pytest

from pead.cli import main
from pead.learn.rundir import RunDir
from pead.study.storage import Storage
from pead.study.sweep import sweep
from tiny_runs import progress_rows

ray = pytest.importorskip("ray", reason="the Ray engine is an optional extra: pip install 'pead[ray]'")
from ray.cluster_utils import Cluster  # noqa: E402

pytestmark = pytest.mark.slow

#: Two DDPG runs of 16 episodes, a checkpoint every 2: long enough to lose a node mid-run.
SPEC = """
name = "cluster"
[base]
episodes = 16
mode = "3d"
num_envs = 2
threads = 1
eval_episodes = 2
checkpoint_every = 2
ddpg.learning_starts_episode = 1
ddpg.batch_size = 16
[[grid]]
seed = [0, 1]
"""
NODE = {"num_cpus": 1, "object_store_memory": 80 * 2**20}


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A head and a worker node, one CPU each (one run at a time each); the nodes' processes
    inherit PEAD_SCRATCH, and each keeps its scratch under its own node id there."""
    scratch = tmp_path_factory.mktemp("scratch")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PEAD_SCRATCH", str(scratch))
        # A lost node is noticed in about a second, not the default 15 s or more.
        c = Cluster(initialize_head=True, head_node_args={
            **NODE, "include_dashboard": False,
            "_system_config": {"health_check_initial_delay_ms": 0, "health_check_period_ms": 500,
                               "health_check_failure_threshold": 2}})
        c.add_node(**NODE)
        try:
            ray.init(address=c.address, log_to_driver=False)
            c.wait_for_nodes()
            c.scratch = scratch
            yield c
        finally:
            ray.shutdown()
            c.shutdown()


def _spec(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text(textwrap.dedent(SPEC))
    return path


def test_sweep_and_report_on_a_cluster_with_path_storage(cluster, tmp_path, capsys):
    store = tmp_path / "sweep"
    assert main(["sweep", str(_spec(tmp_path)), "--storage", str(store), "--engine", "ray",
                 "--address", cluster.address]) == 0
    assert "2 runs done, 0 failed" in capsys.readouterr().out
    assert len(list(store.glob(f"runs/*/{RunDir.SUMMARY}"))) == 2
    assert main(["report", str(store)]) == 0 and (store / "report" / "report.md").is_file()


def test_tune_trials_run_as_ray_tasks_and_score_as_local_ones(cluster, tmp_path, capsys):
    tiny = ["--algo", "ddpg", "--episodes", "2", "--mode", "3d", "--num-envs", "2", "--threads", "1", "--seeds", "0",
            "--eval-episodes", "2", "--workers", "2", "--budget", "2"]
    store = tmp_path / "trials"
    assert main(["tune", *tiny, "--out", str(tmp_path / "ray"), "--engine", "ray", "--address", cluster.address,
                 "--trial-storage", f"file://{store}"]) == 0
    assert "budget 2, 2 complete, 0 pruned, 0 failed" in capsys.readouterr().out
    assert len(list(store.glob(f"trials/*/s0/{RunDir.SUMMARY}"))) == 2, "trial runs live at the trial storage"
    assert main(["tune", *tiny, "--out", str(tmp_path / "local")]) == 0
    for n in (0, 1):  # the same trials, scored the same, bit for bit
        ours, theirs = (RunDir(tmp_path / e / "trials" / str(n) / "s0") for e in ("ray", "local"))
        assert ours.summary().eval == theirs.summary().eval and progress_rows(ours.path) == progress_rows(theirs.path)


@pytest.mark.timeout(150)
def test_a_node_lost_mid_sweep_loses_no_run_and_changes_no_result(cluster, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PEAD_CACHE", str(tmp_path / "cache"))  # where `pead report URI` copies the sweep
    spec, uri = _spec(tmp_path), f"file://{tmp_path / 'store'}"
    worker = next(n for n in cluster.list_all_nodes() if n is not cluster.head_node)
    on_worker = cluster.scratch / f"node-{worker.node_id[:12]}"
    logs, out = [], {}
    driver = threading.Thread(target=lambda: out.update(results=sweep(spec, uri, "ray", log=logs.append)))
    driver.start()
    # Lose the worker node once its run has synced a checkpoint, while it trains on.
    store, lost, deadline = Storage(uri), None, time.time() + 90
    while lost is None and time.time() < deadline and driver.is_alive():
        for run in on_worker.glob("*/runs/*"):
            if store.exists(f"runs/{run.name}/{RunDir.CHECKPOINT}") and not store.finished(run.name):
                lost = run.name
                cluster.remove_node(worker, allow_graceful=False)
                break
        time.sleep(0.05)
    assert lost, f"no run of the worker node synced a checkpoint in time: {logs}"
    # What the lost node had synced: the retry must continue from it, not start again.
    synced = RunDir(tmp_path / "store" / "runs" / lost).checkpoint()["rows"]
    driver.join(120)
    results = out["results"]
    assert len(results) == 2 and not [r for r in results if "error" in r], results
    outcomes = json.loads(store.read_text("sweep.json"))["outcomes"]
    assert outcomes[lost]["attempts"] == 2 and outcomes[lost]["lost"], outcomes
    assert any("retry 1/3 from its last synced checkpoint" in line for line in logs), logs
    resumed = RunDir(tmp_path / "store" / "runs" / lost).progress()["wall_time_s"][:len(synced)]
    assert 0 < len(synced) < 16 and list(resumed) == [r["wall_time_s"] for r in synced], \
        "the retry resumed from the synced checkpoint (its episodes keep their first attempt's times)"

    # A clean local-engine run of the same spec: every progress.csv and test result, bit for bit.
    assert not [r for r in sweep(spec, tmp_path / "local", "local", workers=2, log=lambda *_: None) if "error" in r]
    mirror = store.mirror(tmp_path / "mirror")
    for r in results:
        ours, theirs = mirror / "runs" / r["name"], tmp_path / "local" / "runs" / r["name"]
        assert progress_rows(ours) == progress_rows(theirs), r["name"]
        assert RunDir(ours).summary().eval == RunDir(theirs).summary().eval, r["name"]

    # Relaunched, the sweep skips what is finished; the report reads the URI, or a memory:// copy.
    relaunch = []
    sweep(spec, uri, "ray", log=relaunch.append)
    assert "2 runs, 2 finished, 0 to run" in relaunch[0]
    assert json.loads(store.read_text("sweep.json"))["outcomes"][lost]["attempts"] == 2, "kept by the relaunch"
    memory = Storage("memory://pead-cluster-test")
    for p in sorted(mirror.rglob("*")):
        if p.is_file():
            memory.put(p, str(p.relative_to(mirror)))
    capsys.readouterr()
    for where in (uri, memory.location):
        assert main(["report", where]) == 0
        assert "| ddpg |" in capsys.readouterr().out
