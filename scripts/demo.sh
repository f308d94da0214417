#!/usr/bin/env bash
# The main job, from a fresh clone: build pead, then a short PEAD-DDPG training (tuned profile) on the paper
# task (3-D actions, extended to 6-D halfway) that writes runs/demo/reward.png + progress.csv,
# then evaluates it against fixed K̂ (runs/demo/eval.md and the Fig. 7/8 corner plots).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/pead demo --out runs/demo "$@"
