#!/usr/bin/env bash
# Builds the Python package into .venv (maturin, release) with its test extras. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
# The extension is built for this machine's x86-64 level (scripts/build_level.sh). The level is
# written beside the extension (python/pead/_native.level), and `import pead` refuses a CPU
# without it.
source scripts/build_level.sh
echo "setup: building the extension for ${level:-portable x86-64}"
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q --upgrade pip "maturin>=1.8,<2"
.venv/bin/maturin develop --release -q -E test,ray,viz,tune
if [ -n "$level" ]; then echo "$level" > python/pead/_native.level; else rm -f python/pead/_native.level; fi
