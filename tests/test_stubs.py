"""The hand-written stub matches the compiled module."""

import subprocess
import sys


def test_native_stub_matches_runtime():
    r = subprocess.run([sys.executable, "-m", "mypy.stubtest", "pead._native"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
