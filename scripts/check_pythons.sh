#!/usr/bin/env bash
# Installs pead as a user would, on every CPython 3.10-3.13 on this machine: one wheel, built from
# the source tree as `pip install .` builds it (PEP 517 through maturin, no `maturin develop`; in
# target/, so the release build that `cargo test --release` left is reused), installed into a
# fresh venv of each interpreter, then scripts/smoke.py in each. The wheel is abi3 (one for
# 3.10-3.13) and stays in target/wheels, where tests/test_install.py installs it too. Also checks
# that `maturin sdist` builds. torch is left out of these venvs (a 5 GB install each): the env
# layer must work without it. Needs .venv (scripts/setup.sh) for pip and maturin.
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
deps=(numpy gymnasium matplotlib tqdm)

.venv/bin/maturin sdist -o "$work/sdist" >/dev/null 2>&1
ls "$work"/sdist/pead-*.tar.gz >/dev/null
echo "sdist: $(basename "$work"/sdist/pead-*.tar.gz)"

pythons=()
for v in 3.10 3.11 3.12 3.13; do
    # pyenv's versions first: its shims on PATH fail for versions not selected globally.
    py=$(ls -d "${PYENV_ROOT:-${HOME:-/root}/.pyenv}"/versions/"$v".*/bin/python3 2>/dev/null | tail -1 || true)
    if [ -z "$py" ] && command -v "python$v" >/dev/null && "python$v" -c pass 2>/dev/null; then
        py=$(command -v "python$v")
    fi
    if [ -n "$py" ]; then pythons+=("$py"); fi
done
if [ ${#pythons[@]} -eq 0 ]; then
    # At least the interpreter .venv was made from.
    pythons+=("$(.venv/bin/python -c 'import sys; print(sys._base_executable)')")
fi
echo "interpreters: ${pythons[*]}"

rm -rf target/wheels
.venv/bin/pip wheel -q --no-deps . -w target/wheels
wheel=$(ls target/wheels/pead-*.whl)
echo "wheel: $wheel"
for py in "${pythons[@]}"; do
    v=$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
    venv="$work/venv-$v"
    "$py" -m venv "$venv"
    "$venv/bin/pip" install -q --upgrade pip
    extra=(); [ "$v" = 3.10 ] && extra=(tomli)
    "$venv/bin/pip" install -q "${deps[@]}" "${extra[@]}"
    "$venv/bin/pip" install -q --no-deps "$wheel"
    "$venv/bin/python" scripts/smoke.py
done
