"""The model and the controllers work with numpy alone: proven in a fresh interpreter where pybullet
(and gymnasium, pydantic, PyYAML where named) cannot be imported."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _run_without(blocked: tuple[str, ...], code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter in which importing any of ``blocked`` raises ImportError."""
    guard = textwrap.dedent(f"""
        import sys
        class _Blocked:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in {blocked!r}:
                    raise ModuleNotFoundError(f"No module named {{name!r}} (blocked by the test)", name=name)
                return None
        sys.meta_path.insert(0, _Blocked())
    """)
    return subprocess.run([sys.executable, "-c", guard + textwrap.dedent(code)], capture_output=True, text=True,
                          cwd=REPO, timeout=300)


def test_the_model_needs_numpy_alone():
    proc = _run_without(("pybullet", "gymnasium", "pydantic", "yaml"), """
        import numpy as np
        import constrained_envs, constrained_envs.model as model
        from constrained_envs.model.planar import tool_point
        from constrained_envs.sensing import Sensor
        from constrained_envs.interfaces import Measurement, Reference
        arm = model.ArmParams(m1=1.0, m2=1.0, l1=1.0, l2=1.0, lc1=0.5, lc2=0.5, I1=0.1, I2=0.1, b1=0.0, b2=0.0,
                              g=9.81)
        q, dq, a = np.array([0.3, 0.5]), np.array([0.1, -0.2]), np.array([1.0, 2.0])
        Y = model.regressor(q, dq, dq, a, 9.81)
        tau = model.inverse_dynamics(arm, q, dq, a)
        print("ok", float(np.abs(Y @ arm.theta() - tau).max()) < 1e-12, tool_point(1.0, 1.0, 0.0, 0.0))
    """)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["ok", "True", "(2.0,", "0.0)"]


def test_the_controllers_import_with_numpy_alone_and_need_pydantic_only_to_be_built():
    proc = _run_without(("pybullet", "gymnasium", "pydantic", "yaml"), """
        import baselines, baselines.ndof
        from baselines.common import sat
        names = baselines.controller_names()
        try:
            baselines.controller_class("pd").Gains
        except ModuleNotFoundError as exc:
            print("schema needs", exc.name)
        print("ok", len(names), sat(0.3, 0.1) == 0.3 / 0.4)
    """)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["schema", "needs", "pydantic", "ok", "8", "True"]


def test_controllers_run_in_the_ideal_simulation_without_pybullet_or_gymnasium():
    proc = _run_without(("pybullet", "gymnasium"), """
        import sys
        import baselines
        from baselines import make_controller
        from constrained_envs.ideal_plant import simulate_ideal
        from constrained_envs.tasks import make_task
        task = make_task("FreeMotion", duration=0.05)
        ctrl = make_controller("slotine_li", task="FreeMotion")
        q0, dq0 = task.initial_state()
        tr = simulate_ideal(task.arm, None, ctrl, task.context(1e-3), task.reference, q0, dq0, 0.05, dt=1e-3,
                            bilateral=False)
        print("ok", len(tr["t"]), "pybullet" in sys.modules, "gymnasium" in sys.modules)
    """)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[0] == "ok" and int(proc.stdout.split()[1]) >= 50
    assert proc.stdout.split()[2:] == ["False", "False"]


def test_import_registers_the_ids_and_pybullet_loads_only_when_an_env_is_made():
    proc = _run_without(("pybullet",), """
        import constrained_envs
        import gymnasium as gym
        print(all(i in gym.registry for i in constrained_envs.ENV_IDS))
        try:
            gym.make("constrained_envs/WallPolish-v0")
        except ModuleNotFoundError as exc:
            print("make needs", exc.name)
    """)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True", "make", "needs", "pybullet"]
    # gymnasium imported first: registered at once, too
    proc = _run_without((), "import gymnasium as gym, constrained_envs\n"
                            "print(all(i in gym.registry for i in constrained_envs.ENV_IDS))\n")
    assert proc.stdout.split() == ["True"], proc.stderr
