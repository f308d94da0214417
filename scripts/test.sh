#!/usr/bin/env bash
# Runs every test from a fresh clone: Rust unit and physics tests, then the Python package
# (built into .venv with maturin) and pytest. Installs what it needs itself.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --all-targets --locked
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q --upgrade pip "maturin>=1.8,<2"
.venv/bin/maturin develop --release -q -E test
.venv/bin/python -m pytest -q tests
