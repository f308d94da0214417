"""pead installed as a user installs it finds its own data: installed into a fresh venv, ``pead
reproduce --dry-run`` run outside the clone lists the paper study's runs from the spec shipped
inside the package. It installs the wheel ``PEAD_WHEEL`` names (``scripts/test.sh`` passes the
one ``scripts/check_pythons.sh`` built), else ``pip install .`` (pip builds the Rust core:
seconds once ``target/`` is warm, a few minutes from cold)."""

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_an_installed_pead_reproduces_the_paper_study_from_its_packaged_spec(tmp_path):
    wheel = os.environ.get("PEAD_WHEEL", "")
    if wheel:
        wheel = str(Path(wheel).resolve())  # pip runs in tmp_path
        if not Path(wheel).is_file():
            pytest.fail(f"PEAD_WHEEL={wheel}: no such wheel")
    if not wheel and shutil.which("cargo") is None:
        pytest.skip("pip builds pead's Rust core: needs cargo")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    # The dependencies (torch, maturin, ...) come from this interpreter's site-packages, so
    # nothing downloads; a path in a .pth comes after the venv's own, so the fresh pead wins,
    # and the .pth files there (this checkout's editable install) are not read.
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", *([wheel] if wheel else
                    ["--no-build-isolation", str(REPO)])], check=True, cwd=tmp_path)
    env = {"PATH": f"{venv / 'bin'}:/usr/bin:/bin", "HOME": str(tmp_path)}
    found = subprocess.run([str(py), "-c", "import pead; print(pead.__file__)"], capture_output=True, text=True,
                           check=True, cwd=tmp_path, env=env).stdout
    assert found.startswith(str(site)), f"pead imported from {found}, not the fresh venv"
    # The paper's values, as the faithful reproduction runs them (the installed package's tuned
    # DDPG profile would add its hyperparameters' hash to DDPG's run names).
    r = subprocess.run([str(venv / "bin" / "pead"), "reproduce", "--preset", "paper", "--profile", "paper", "--dry-run"],
                       capture_output=True, text=True, cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert "ddpg-3d-6d-x150-paper-s0" in lines and "ddpg-6d-paper-s4" in lines
    assert f"50 runs from {site / 'pead' / 'experiments' / 'paper.toml'}" in lines[-1]
    assert not (tmp_path / "runs").exists(), "a dry run trains nothing"
