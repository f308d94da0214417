"""A pinned 40-episode PEAD-DDPG run: refactors must not change what training computes.

The fixture holds the reward column of ``pead train --episodes 40 --extend-at 20 --seed 0
--preset paper-edge --profile paper`` (the paper's hyperparameters).
A change that alters the numbers on purpose (physics, defaults) regenerates it with
``python tests/test_pinned_run.py`` and says why in its commit. torch picks CPU kernels by
instruction set, and a last-bit difference in one matmul grows through 40 episodes of
learning, so the comparison is exact only on the CPU capability the fixture was made on (AVX2:
regenerate it with ``ATEN_CPU_CAPABILITY=avx2``, which ``scripts/test.sh`` also sets). A new
torch release changes kernels too (2.15 → 2.16 moved episode 7's reward in its fifth digit), so
it is exact only on the torch release the fixture was made on: on another the test skips and
says so, and the fixture is regenerated with it."""

import csv
import sys
from pathlib import Path

import pytest
import torch

from pead.cli import main

FIXTURE = Path(__file__).parents[1] / "fixtures" / "pead_ddpg_40ep.csv"
# On paper-edge, the 0.2 plant: `paper` is the cited cell now, and may move as its sources do.
# --profile paper: the default becomes `tuned` once a search has written DDPG's profile.
ARGS = ["train", "--episodes", "40", "--extend-at", "20", "--seed", "0", "--preset", "paper-edge", "--profile", "paper"]


def _read(path: Path) -> tuple[str, list[dict[str, str]]]:
    with open(path) as fh:
        header = fh.readline()
        return header, list(csv.DictReader(fh))


def _run(out: Path) -> list[dict[str, str]]:
    assert main([*ARGS, "--out", str(out)]) == 0
    with open(out / "progress.csv") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
def test_pinned_pead_ddpg_run_reproduces_the_fixture_rewards(tmp_path):
    header, expected = _read(FIXTURE)
    cpu = torch.backends.cpu.get_cpu_capability()
    if f"CPU {cpu}" not in header:
        pytest.skip(f"fixture made on another CPU capability ({header.strip()}), this one is {cpu}")
    release = torch.__version__.split("+")[0]
    if f"torch {release}+" not in header and f"torch {release}," not in header:
        pytest.skip(f"fixture made with another torch release ({header.strip()}), this one is {torch.__version__}")
    rows = _run(tmp_path / "run")
    assert [r["action_dim"] for r in rows] == [e["action_dim"] for e in expected]
    # Compared as the strings progress.csv holds: every bit of every reward.
    assert [r["reward"] for r in rows] == [e["reward"] for e in expected]
    assert [r["success"] for r in rows] == [e["success"] for e in expected]


if __name__ == "__main__":  # regenerate the fixture
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        rows = _run(Path(tmp) / "run")
    # The commit that adds a regenerated fixture says why the numbers moved.
    with open(FIXTURE, "w", newline="") as fh:
        fh.write(f"# pead {' '.join(ARGS)}; torch {torch.__version__}, "
                 f"CPU {torch.backends.cpu.get_cpu_capability()}\n")
        w = csv.writer(fh)
        w.writerow(["episode", "reward", "success", "action_dim"])
        w.writerows([r["episode"], r["reward"], r["success"], r["action_dim"]] for r in rows)
    sys.exit(0)
