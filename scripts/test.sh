#!/usr/bin/env bash
# The test suite, in two tiers.
#
#   bash scripts/test.sh --quick   everyday work, on a set-up checkout (scripts/setup.sh done):
#                                  the Rust unit tests and the Python tests not marked `slow`
#   bash scripts/test.sh           everything, from a fresh clone (.ci/run calls it): Rust unit,
#                                  physics and property tests, the CPU-level bit-identity check,
#                                  the package built into .venv, one wheel installed and smoke-
#                                  tested on every CPython 3.10-3.13 here, and all of pytest
#                                  (hypothesis included, derandomized under CI)
#
# Installs what it needs itself. Each stage prints the seconds spent so far.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
stage() { printf '\n== test.sh: %s (%d s in)\n' "$1" $((SECONDS - start)); }
# torch picks its CPU kernels by instruction set, and the pinned run's fixture was made with the
# AVX2 ones: an AVX-512 machine uses them too, so that it compares the fixture instead of skipping.
if grep -qw avx2 /proc/cpuinfo 2>/dev/null; then export ATEN_CPU_CAPABILITY="${ATEN_CPU_CAPABILITY:-avx2}"; fi

if [ "${1:-}" = --quick ]; then
    [ -x .venv/bin/python ] || { echo "test.sh --quick: no .venv here; run bash scripts/setup.sh first" >&2; exit 2; }
    stage "Rust unit tests"
    # setup.sh's level and target directory, so what it built is reused.
    (source scripts/build_level.sh && cargo test --release --locked -q --lib)
    stage "Python tests not marked slow"
    .venv/bin/python -m pytest -q -m "not slow" tests
    stage "done"
    exit 0
fi
[ $# -eq 0 ] || { echo "usage: bash scripts/test.sh [--quick]" >&2; exit 2; }

stage "cargo test (unit, physics, property tests; builds the throughput example too)"
cargo test --release --all-targets --locked
stage "scripts/setup.sh (the extension into .venv)"
bash scripts/setup.sh
stage "CPU levels (the extension's level against the portable build)"
bash scripts/check_cpu_levels.sh
stage "one wheel on every CPython 3.10-3.13"
bash scripts/check_pythons.sh
# tests/test_install.py installs the same wheel instead of building another.
PEAD_WHEEL=$(ls "$PWD"/target/wheels/pead-*.whl)
export PEAD_WHEEL
stage "pytest"
.venv/bin/python -m pytest -q --durations=15 tests
stage "done"
