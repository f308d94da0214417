#!/usr/bin/env bash
# The x86-64-v3 build (PEAD_TARGET_CPU=x86-64-v3, AVX2 + FMA) must give the portable build's
# trajectories bit for bit: builds the throughput example both ways and compares the digests of
# the same episodes. Skipped where the CPU lacks AVX2/FMA or is not x86-64.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "$(uname -m)" != x86_64 ] || ! grep -qw avx2 /proc/cpuinfo || ! grep -qw fma /proc/cpuinfo; then
    echo "check_cpu_levels: skipped (no x86-64-v3 CPU here)"
    exit 0
fi
digest() { "$1" --episodes 1 --envs 4 | tail -1 | sed 's/.*"digest":"\([0-9a-f]*\)".*/\1/'; }
cargo build --release --locked -q -p pead-sim --example throughput
RUSTFLAGS="-C target-cpu=x86-64-v3" CARGO_TARGET_DIR=target/x86-64-v3 \
    cargo build --release --locked -q -p pead-sim --example throughput
portable=$(digest target/release/examples/throughput)
v3=$(digest target/x86-64-v3/release/examples/throughput)
echo "trajectory digest: portable $portable, x86-64-v3 $v3"
[ "$portable" = "$v3" ] || { echo "x86-64-v3 build changes results" >&2; exit 1; }
