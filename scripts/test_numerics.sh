#!/usr/bin/env bash
# Results that travel: the numerics-sensitive tests (model, controllers, loop, golden rollouts,
# reproduction) again with numpy computing as on another CPU (scripts/other_cpu.py: OpenBLAS's Prescott
# kernels, numpy's AVX-512 loops off), then the fast paper reproduction checked against the committed
# results/reproduce (constrained-reproduce --check) on this CPU and as on the other one.
# Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
PY=.venv/bin/python
NUMERICS_TESTS=(tests/test_model.py tests/test_model_properties.py tests/test_model_oracles.py
  tests/test_model_validation.py tests/test_planar.py tests/test_physics_loop.py tests/test_sensing.py
  tests/test_metrics.py tests/test_observation.py tests/test_terminations.py
  tests/test_baselines_constrained_contracts.py tests/test_baselines_constrained_ideal_sim.py
  tests/test_baselines_free_interface.py tests/test_baselines_free_tracking.py tests/test_ideal_sim_integration.py
  tests/test_initial_theta.py tests/test_reproduce.py tests/test_hardening_env.py tests/test_start_scenario.py
  tests/test_sim_physics.py tests/test_env.py tests/test_scenarios_effects.py tests/test_tasks_reference.py)
$PY scripts/other_cpu.py $PY -m pytest -q -p no:cacheprovider "${NUMERICS_TESTS[@]}" "$@"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
.venv/bin/constrained-reproduce --out "$work/here" --check > "$work/here.log" || { cat "$work/here.log"; exit 1; }
head -1 "$work/here/reproduction.md"
$PY scripts/other_cpu.py .venv/bin/constrained-reproduce --out "$work/other" --check > "$work/other.log" \
  || { cat "$work/other.log"; exit 1; }
head -1 "$work/other/reproduction.md"
