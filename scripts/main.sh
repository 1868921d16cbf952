#!/usr/bin/env bash
# Set up, then run the main job: evaluate baselines and agents into a fresh runs/main/<UTC time>/ and
# report whether it reproduces the committed results/compare/ (only --update-committed writes there).
# Extra arguments go to constrained-compare (agents/cli/compare.py; e.g. --budget full, --skip-training).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/constrained-compare "$@"
