"""pinocchio and pink are imported only where the Panda needs them: the planar code never loads them."""

from __future__ import annotations

import subprocess
import sys

from tests.test_layering import REPO, imported_modules

#: The only modules that may import pinocchio or pink (the Panda's model, IK, tasks and env).
ALLOWED = {"constrained_envs/robots/pinocchio_robot.py", "constrained_envs/panda/reference.py"}


def test_only_the_panda_modules_import_pinocchio_or_pink():
    offenders = {}
    for top in ("constrained_envs", "baselines", "agents"):
        for path in sorted((REPO / top).rglob("*.py")):
            bad = sorted(m for m in imported_modules(path) if m.split(".")[0] in ("pinocchio", "pink"))
            rel = str(path.relative_to(REPO))
            if bad and rel not in ALLOWED:
                offenders[rel] = bad
    assert offenders == {}


def test_the_planar_env_and_controllers_load_no_pinocchio():
    code = ("import sys, gymnasium as gym, numpy as np, constrained_envs, baselines\n"
            "env = gym.make('constrained_envs/WallPolish-v0', prior='parra_vega_force')\n"
            "env.reset(seed=0); env.step(np.zeros(2)); env.close()\n"
            "import agents.experiments.reproduction.rules\n"
            "bad = [m for m in ('pinocchio', 'pink') if m in sys.modules]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO)
