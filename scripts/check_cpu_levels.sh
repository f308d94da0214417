#!/usr/bin/env bash
# Every x86-64 level this CPU supports (scripts/cpu_level.sh --all: x86-64-v3, AVX2 + FMA;
# x86-64-v4, AVX-512) must give the portable build's trajectories bit for bit: builds the
# throughput example at each level and compares the digests of the same episodes on three
# plants. Skipped where the CPU supports no level above the portable one.
set -euo pipefail
cd "$(dirname "$0")/.."
levels=$(bash scripts/cpu_level.sh --all)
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
