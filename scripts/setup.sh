#!/usr/bin/env bash
# Builds the Python package into .venv (maturin, release) with its test extras. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
# The extension is built for this machine's x86-64 level (scripts/cpu_level.sh: x86-64-v4 with
# AVX-512, x86-64-v3 with AVX2 + FMA): 1.3-1.55x faster physics than the portable build, the
# same trajectories bit for bit (docs/physics.md, "Build level"). The level is written beside
# the extension (python/pead/_native.level), and `import pead` refuses a CPU without it.
# PEAD_TARGET_CPU= (empty) builds the portable extension, e.g. for a checkout that older
# machines share; PEAD_TARGET_CPU=LEVEL builds for LEVEL.
level=${PEAD_TARGET_CPU-$(bash scripts/cpu_level.sh)}
if [ -n "$level" ]; then
    export RUSTFLAGS="${RUSTFLAGS:-} -C target-cpu=${level}"
    # Its own target dir, so plain `cargo test` (portable) and this build never rebuild each other.
    export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target/$level}"
fi
echo "setup: building the extension for ${level:-portable x86-64}"
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q --upgrade pip "maturin>=1.8,<2"
.venv/bin/maturin develop --release -q -E test,ray,viz,tune
if [ -n "$level" ]; then echo "$level" > python/pead/_native.level; else rm -f python/pead/_native.level; fi
