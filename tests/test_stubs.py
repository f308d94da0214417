"""The hand-written stub matches the compiled module."""

import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow


def test_native_stub_matches_runtime():
    r = subprocess.run([sys.executable, "-m", "mypy.stubtest", "pead._native"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_package_type_checks():
    from pathlib import Path

    pkg = Path(__file__).resolve().parents[1] / "python" / "pead"
    r = subprocess.run([sys.executable, "-m", "mypy", str(pkg), "--ignore-missing-imports"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
