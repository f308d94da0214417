#!/usr/bin/env bash
# Runs every test from a fresh clone: Rust unit and physics tests, then the Python package
# (built into .venv with maturin) and pytest. Installs what it needs itself.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --all-targets --locked
bash scripts/check_cpu_levels.sh
bash scripts/setup.sh
bash scripts/check_pythons.sh
.venv/bin/python -m pytest -q tests
