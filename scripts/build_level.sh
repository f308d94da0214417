# Sourced by scripts/setup.sh and `scripts/test.sh --quick`: the build flags of this machine's
# x86-64 level (scripts/cpu_level.sh: x86-64-v4 with AVX-512, x86-64-v3 with AVX2 + FMA), 1.3-1.55x
# faster physics than the portable build and the same trajectories bit for bit (docs/physics.md,
# "Build level"), in a target directory of its own (target/LEVEL), so that plain `cargo test`
# (portable) and this build never rebuild each other. PEAD_TARGET_CPU= (empty) keeps the portable
# build, e.g. for a checkout that older machines share; PEAD_TARGET_CPU=LEVEL builds for LEVEL.
# Sets `level` (empty: portable).
level=${PEAD_TARGET_CPU-$(bash scripts/cpu_level.sh)}
if [ -n "$level" ]; then
    export RUSTFLAGS="${RUSTFLAGS:-} -C target-cpu=${level}"
    export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target/$level}"
fi
