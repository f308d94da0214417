#!/usr/bin/env bash
# Runs every test from a fresh clone: Rust unit, physics and property tests, the CPU-level
# bit-identity check, then the Python package (built into .venv with maturin), `pip install .`
# and a smoke test on every CPython 3.10-3.13 here, and pytest (hypothesis included). Installs
# what it needs itself.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --all-targets --locked
# The off-by-default experiment of docs/physics.md ("The wrist spring per substep") must keep
# compiling: its feature also builds the vendored Rapier's substep hook.
cargo check --release --all-targets --locked -q -p pead-sim --features wrist-substep
bash scripts/check_cpu_levels.sh
bash scripts/setup.sh
bash scripts/check_pythons.sh
# torch picks its CPU kernels by instruction set, and the pinned run's fixture was made with the
# AVX2 ones: an AVX-512 machine uses them too, so that it compares the fixture instead of skipping.
if grep -qw avx2 /proc/cpuinfo 2>/dev/null; then export ATEN_CPU_CAPABILITY="${ATEN_CPU_CAPABILITY:-avx2}"; fi
.venv/bin/python -m pytest -q --durations=10 tests
