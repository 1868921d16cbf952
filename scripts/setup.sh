#!/usr/bin/env bash
# Create .venv (Python 3.10 or 3.11: pybullet 3.2.7 has wheels for those only) and
# install the project with its training and development extras. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/python ]; then
  py=""
  for cand in python3.11 python3.10 python3; do
    if command -v "$cand" >/dev/null && "$cand" -c 'import sys; sys.exit(not ((3, 10) <= sys.version_info[:2] < (3, 12)))'; then
      py=$cand; break
    fi
  done
  [ -n "$py" ] || { echo "need Python 3.10 or 3.11 on PATH" >&2; exit 1; }
  "$py" -m venv .venv
fi
stamp=.venv/.installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e ".[train,zoo,dev,study,video,docs,panda]"
  touch "$stamp"
fi
