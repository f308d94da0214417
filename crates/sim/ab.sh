#!/usr/bin/env bash
# A/B of the throughput example between two builds of pead-sim, alternated in one window.
#
#   crates/sim/ab.sh A B [ROUNDS]
#
# A and B are git revisions (built from `git archive`, so the working tree, the index and other
# people's edits are never touched), `.` for the working tree as it is, or the path of an
# already built `throughput` binary (used as it is). Each build's
# `throughput` example is copied to /tmp/pead-ab/<name>, then the two run alternately ROUNDS
# times (default 6), A first, and each round prints both `ctrl_steps_per_s_1t` and B / A.
# The last line gives the medians and the median of the per-round ratios.
#
# Per-side settings (all optional):
#   ARGS_A / ARGS_B          arguments to the example (e.g. "--preset paper-edge"); ARGS for both
#   FEATURES_A / FEATURES_B  cargo feature flags (e.g. "--no-default-features --features f32")
#   RUSTFLAGS_A / RUSTFLAGS_B  e.g. "-C target-cpu=x86-64-v3"
#
# Examples (docs/physics.md § Speed, "Round 2"):
#   crates/sim/ab.sh 86b916d .                  # the Rapier patch: before / after
#   FEATURES_B="--no-default-features --features f32" crates/sim/ab.sh . .   # f64 / f32
#   ARGS_A="--preset paper" ARGS_B="--preset paper-edge" crates/sim/ab.sh 4d6207d .
#     (at 4d6207d `paper` was the 0.2 plant that is `paper-edge` now)
set -euo pipefail

a=${1:?usage: ab.sh A B [ROUNDS]}
b=${2:?usage: ab.sh A B [ROUNDS]}
rounds=${3:-6}
root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
out=/tmp/pead-ab
mkdir -p "$out"

# build SIDE REV FEATURES RUSTFLAGS -> prints the binary's path
build() {
    local side=$1 rev=$2 features=$3 flags=$4 src name
    if [ -f "$rev" ] && [ -x "$rev" ]; then
        echo "$rev"
        return
    fi
    if [ "$rev" = "." ]; then
        src=$root
        name=worktree
    else
        name=$(git -C "$root" rev-parse --short "$rev")
        src=$out/src-$name
        if [ ! -d "$src" ]; then
            mkdir -p "$src"
            git -C "$root" archive "$rev" | tar -x -C "$src"
        fi
    fi
    name=$name-$side
    # One target dir per source tree and flags, so the two sides never overwrite each other.
    local target=$out/target-$(echo "$src $features $flags" | md5sum | cut -c1-8)
    (cd "$src" && RUSTFLAGS="$flags" CARGO_TARGET_DIR=$target \
        cargo build --release -j 2 -p pead-sim --example throughput $features >&2)
    cp "$target/release/examples/throughput" "$out/$name"
    echo "$out/$name"
}

bin_a=$(build a "$a" "${FEATURES_A:-}" "${RUSTFLAGS_A:-}")
bin_b=$(build b "$b" "${FEATURES_B:-}" "${RUSTFLAGS_B:-}")
args_a=${ARGS_A:-${ARGS:-}}
args_b=${ARGS_B:-${ARGS:-}}

rate() {
    # shellcheck disable=SC2086
    "$1" $2 | tail -1 | sed -E 's/.*"ctrl_steps_per_s_1t":([0-9.]+).*"digest":"([0-9a-f]+)".*/\1 \2/'
}

echo "A = $a ($bin_a $args_a), B = $b ($bin_b $args_b), $rounds rounds"
ra=()
rb=()
ratios=()
for i in $(seq 1 "$rounds"); do
    read -r x da < <(rate "$bin_a" "$args_a")
    read -r y db < <(rate "$bin_b" "$args_b")
    r=$(awk -v x="$x" -v y="$y" 'BEGIN { printf "%.3f", y / x }')
    echo "round $i: A $x  B $y  B/A $r  (digests $da $db)"
    ra+=("$x")
    rb+=("$y")
    ratios+=("$r")
done
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
echo "median: A $(median "${ra[@]}")  B $(median "${rb[@]}")  B/A $(median "${ratios[@]}")"
