#!/usr/bin/env bash
# The x86-64 level this CPU adds (scripts/cpu_level.sh: x86-64-v4 with AVX-512, x86-64-v3 with
# AVX2 + FMA), the one scripts/setup.sh builds the extension for, must give the portable
# build's trajectories bit for bit: builds the throughput example at that level, in setup.sh's
# target directory (target/LEVEL, so what setup built is reused), and compares the digests of
# the same episodes on three plants. `--all`: every level the CPU supports. Skipped where the
# CPU supports no level above the portable one.
#   bash scripts/check_cpu_levels.sh [--all]
set -euo pipefail
cd "$(dirname "$0")/.."
levels=$(bash scripts/cpu_level.sh ${1:+"$1"})
if [ -z "$levels" ]; then
    echo "check_cpu_levels: skipped (no x86-64-v3 CPU here)"
    exit 0
fi
# digest BIN PRESET LEVEL: the trajectory digest, after checking that the binary says it was
# built for LEVEL (its JSON line's `build_level`), so a level whose flags did not reach the
# build cannot pass as equal.
digest() {
    local json built
    json=$("$1" --preset "$2" --episodes 1 --envs 4 | tail -1)
    built=$(sed 's/.*"build_level":"\([^"]*\)".*/\1/' <<< "$json")
    [ "$built" = "$3" ] || { echo "$1 was built for $built, not $3" >&2; exit 1; }
    sed 's/.*"digest":"\([0-9a-f]*\)".*/\1/' <<< "$json"
}
cargo build --release --locked -q -p pead-sim --example throughput
for level in $levels; do
    RUSTFLAGS="-C target-cpu=$level" CARGO_TARGET_DIR=target/$level \
        cargo build --release --locked -q -p pead-sim --example throughput
done
for preset in paper paper-edge hard; do
    portable=$(digest target/release/examples/throughput "$preset" portable)
    line="$preset: portable $portable"
    for level in $levels; do
        d=$(digest "target/$level/release/examples/throughput" "$preset" "$level")
        line="$line, $level $d"
        [ "$d" = "$portable" ] || { echo "$line" >&2; echo "the $level build changes results" >&2; exit 1; }
    done
    echo "trajectory digest, $line"
done
