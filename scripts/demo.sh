#!/usr/bin/env bash
# The main job, from a fresh clone: build pead, run the paper's test episode with the fixed-K̂
# controller and a constant-gain alternative, write runs/demo/episode.png and a summary.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/python -m pead.demo --out runs/demo "$@"
