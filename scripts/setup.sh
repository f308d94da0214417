#!/usr/bin/env bash
# Builds the Python package into .venv (maturin, release) with its test extras. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q --upgrade pip "maturin>=1.8,<2"
.venv/bin/maturin develop --release -q -E test,ray
