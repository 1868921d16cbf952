#!/usr/bin/env bash
# CI: the install a user gets behaves exactly like the editable clone.
#
# Builds the wheel, installs it into a fresh venv (dependencies pinned to the
# versions of this repository's .venv, so only the package differs), and from a
# directory outside the repository records seeded rollouts of every env (plain,
# with a prior, with scenarios; scripts/wheel_rollouts.py) with the wheel and
# with the editable install. Exits non-zero naming the first difference.
# Needs .venv (bash scripts/setup.sh); no torch.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
start=$SECONDS
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

quietly() {  # run a command, showing its output only if it fails
  "$@" >"$work/log" 2>&1 || { cat "$work/log" >&2; echo "failed: $*" >&2; exit 1; }
}
base_python=$(.venv/bin/python -c 'import sys; print(sys._base_executable)')
quietly .venv/bin/python -m pip wheel --no-deps -w "$work/dist" .
wheel=$(ls "$work"/dist/constrained_envs-*.whl)
quietly "$base_python" -m venv "$work/venv"
.venv/bin/python -m pip freeze --exclude-editable >"$work/constraints.txt"
quietly "$work/venv/bin/python" -m pip install --constraint "$work/constraints.txt" "$wheel"

cp scripts/wheel_rollouts.py "$work/"
cd "$work"  # outside the repository: the wheel venv must import the installed package
"$work/venv/bin/python" -c "
import constrained_envs, baselines, sys
for m in (constrained_envs, baselines):
    assert m.__file__.startswith('$work/venv/'), f'{m.__name__} imported from {m.__file__}, not the wheel'
"
"$work/venv/bin/python" wheel_rollouts.py record wheel.npz >/dev/null
"$repo/.venv/bin/python" wheel_rollouts.py record editable.npz >/dev/null
"$repo/.venv/bin/python" wheel_rollouts.py compare editable.npz wheel.npz
echo "wheel vs editable: identical ($(basename "$wheel"), $((SECONDS - start)) s)"
