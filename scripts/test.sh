#!/usr/bin/env bash
# Runs every test from a fresh clone: Rust unit tests, physics behaviour tests, and (once the
# Python package exists) pytest. Installs what it needs itself.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace --release --all-targets --locked
if [ -d python/pead ] && [ -d tests ]; then
  python3 -m venv .venv
  .venv/bin/pip install -q --upgrade pip maturin pytest
  .venv/bin/maturin develop --release -q
  .venv/bin/pytest -q tests
fi
