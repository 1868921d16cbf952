#!/usr/bin/env bash
# Set up, then run the main job: evaluate baselines and agents into results/compare/.
# Extra arguments go to constrained-compare (agents/cli/compare.py; e.g. --budget full, --skip-training).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/constrained-compare "$@"
