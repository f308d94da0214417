"""Every benchmark runs at a tiny size and ends with its JSON line of figures, so a bench that
README or the docs cite cannot rot unnoticed (benches/train_ddpg.py once failed at import)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
THROUGHPUT = REPO / "target" / "release" / "examples" / "throughput"

pytestmark = pytest.mark.slow


def bench(name: str, *args: str) -> dict:
    out = subprocess.run([sys.executable, str(REPO / "benches" / name), *args], capture_output=True, text=True,
                         timeout=240, cwd=REPO)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.timeout(300)
def test_train_ddpg_prints_update_rates_and_a_run_time():
    figures = bench("train_ddpg.py", "--episodes", "4", "--updates", "20")
    assert figures["ddpg_updates_per_s"] > 0 and figures["ddpg_updates_per_s_busy"] > 0
    assert figures["pead_ddpg_run_s"] > 0 and figures["episodes"] == 4


@pytest.mark.timeout(300)
def test_soak_reports_no_nan_and_its_memory():
    figures = bench("soak.py", "--steps", "64", "--envs", "4")
    assert figures["steps"] == 64 and figures["nan_count"] == 0 and figures["rss_end_mb"] > 0


@pytest.mark.timeout(300)
def test_vec_throughput_compares_python_with_the_rust_batch():
    if not THROUGHPUT.exists():  # built by `cargo test --release --all-targets` (scripts/test.sh)
        pytest.skip(f"needs {THROUGHPUT.relative_to(REPO)}: cargo build --release -p pead-sim --example throughput")
    figures = bench("vec_throughput.py", "--envs", "2", "--rounds", "1", "--steps", "3")
    assert figures["envs"] == 2 and figures["vec_ctrl_steps_per_s"] > 0 and len(figures["rows"]) == 2


@pytest.mark.timeout(300)
def test_mujoco_compare_drives_the_cell_on_mujoco():
    pytest.importorskip("mujoco")
    figures = bench("mujoco_compare.py", "--episodes", "1")
    assert figures["episodes"] == 1 and figures["ctrl_steps"] > 0 and 0 <= figures["success"] <= 1
