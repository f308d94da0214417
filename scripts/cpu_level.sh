#!/usr/bin/env bash
# Prints the highest x86-64 level that builds on this machine can target: `x86-64-v4` where the
# CPU has every feature rustc's x86-64-v4 implies (AVX-512 F/BW/CD/DQ/VL and all of v3),
# `x86-64-v3` where it has v3's (AVX2, FMA, BMI1/2, F16C, LZCNT, MOVBE, ...), and nothing
# elsewhere (another architecture, an older x86-64, no rustc). Every level gives the portable
# build's trajectories bit for bit (scripts/check_cpu_levels.sh), so this only picks the speed.
#   scripts/cpu_level.sh          # the level
#   scripts/cpu_level.sh --all    # every supported level, lowest first
set -euo pipefail
[ "$(uname -m)" = x86_64 ] || exit 0
command -v rustc > /dev/null || exit 0
features() { rustc --print cfg "$@" | sed -n 's/^target_feature="\(.*\)"$/\1/p' | sort -u; }
native=$(features -C target-cpu=native)
supported=()
for level in x86-64-v3 x86-64-v4; do
    want=$(features -C target-cpu=$level)
    if [ -n "$want" ] && [ -z "$(comm -23 <(echo "$want") <(echo "$native"))" ]; then
        supported+=("$level")
    fi
done
[ ${#supported[@]} -gt 0 ] || exit 0
if [ "${1:-}" = --all ]; then
    echo "${supported[@]}"
else
    echo "${supported[-1]}"
fi
