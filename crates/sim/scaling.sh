#!/usr/bin/env bash
# Two-thread scaling of VecSim against the two-process ceiling, with a witness of the window.
#
#   crates/sim/scaling.sh [ROUNDS] [STEPS]
#
# Each round runs the throughput example's `--vec-only --envs 8` on 1 thread, on 2 threads, and
# as two independent 1-thread processes at once (the ceiling: what the VM gives two processes),
# plus a witness: an ALU-only awk loop alone and as two copies at once (equal times mean the VM
# gave two whole cores in that window; docs/physics.md § Speed, "Two threads (issue 23)").
# Prints per round 2t/1t, ceiling/1t, 2t/ceiling and the pool's utilisation, then medians.
#
# BIN=path   a built `throughput` example (default: target/release/examples/throughput, built
#            if missing)
# PAUSE_PGID=pgid  a process group to stop with SIGSTOP for the measurement and resume with
#            SIGCONT on any exit (a background job sharing the cores); the pause is printed.
set -euo pipefail

rounds=${1:-4}
steps=${2:-150}
root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
bin=${BIN:-$root/target/release/examples/throughput}
if [ ! -x "$bin" ]; then
    (cd "$root" && cargo build --release -p pead-sim --example throughput >&2)
fi
tmp=$(mktemp -d)
paused_at=
resume() {
    if [ -n "$paused_at" ]; then
        kill -CONT -"$PAUSE_PGID"
        echo "resumed $PAUSE_PGID after $(awk -v a="$paused_at" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }') s"
    fi
    rm -rf "$tmp"
}
trap resume EXIT INT TERM
if [ -n "${PAUSE_PGID:-}" ]; then
    kill -STOP -"$PAUSE_PGID"
    paused_at=$(date +%s.%N)
    sleep 1
fi

witness() { /usr/bin/time -f %e awk 'BEGIN { for (i = 0; i < 3e7; i++) s += i % 7 }' 2>&1; }
rate() { sed -E 's/.*"ctrl_steps_per_s":([0-9.]+).*/\1/' "$1"; }
util() { sed -E 's/.*"utilisation":([0-9.]+).*/\1/' "$1"; }
r21=()
rc1=()
r2c=()
for r in $(seq 1 "$rounds"); do
    w1=$(witness)
    witness > "$tmp/wa" &
    witness > "$tmp/wb" &
    wait
    "$bin" --vec-only --envs 8 --threads 1 --steps "$steps" > "$tmp/t1"
    "$bin" --vec-only --envs 8 --threads 2 --steps "$steps" > "$tmp/t2"
    "$bin" --vec-only --envs 8 --threads 1 --steps "$steps" > "$tmp/pa" &
    "$bin" --vec-only --envs 8 --threads 1 --steps "$steps" > "$tmp/pb" &
    wait
    read -r a b c d <<< "$(awk -v t1="$(rate "$tmp/t1")" -v t2="$(rate "$tmp/t2")" \
        -v pa="$(rate "$tmp/pa")" -v pb="$(rate "$tmp/pb")" \
        'BEGIN { printf "%.3f %.3f %.3f %.1f", t2 / t1, (pa + pb) / t1, t2 / (pa + pb), t1 }')"
    echo "round $r: 1t $d/s  2t/1t $a  ceiling/1t $b  2t/ceiling $c  utilisation 2t $(util "$tmp/t2")  witness ${w1} s alone, $(cat "$tmp/wa") s + $(cat "$tmp/wb") s together"
    r21+=("$a")
    rc1+=("$b")
    r2c+=("$c")
done
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
echo "median: 2t/1t $(median "${r21[@]}")  ceiling/1t $(median "${rc1[@]}")  2t/ceiling $(median "${r2c[@]}")"
