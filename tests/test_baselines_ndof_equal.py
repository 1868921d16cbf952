"""The planar arm's plain-float controllers are specialisations of the n-joint code (baselines.ndof):
on every planar task, fed the same measurements and references inside the env loop, both give the
same torques to 1e-12 (relative to the torque's size)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.base import _NDOF_REGISTRY, controller_class, load_gains, make_controller
from constrained_envs.env import ConstrainedArmEnv

PLANAR_TASKS = ("WallPolish", "FineMotion", "FreeMotion", "PayloadTracking", "CircleConstraint")


class Twin:
    """Runs the specialised controller (whose torque is applied) and the n-joint one side by side."""

    def __init__(self, special, generic) -> None:
        self.special, self.generic, self.worst = special, generic, 0.0

    def reset(self, context) -> None:
        self.special.reset(context)
        self.generic.reset(context)

    def torque(self, m, r) -> np.ndarray:
        a = np.asarray(self.special.torque(m, r), dtype=float)
        b = np.asarray(self.generic.torque(m, r), dtype=float)
        self.worst = max(self.worst, float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a)))))
        return a

    def signals(self) -> dict[str, float]:
        return {}


#: Variants of the gains (and task) that take other branches of the code.
VARIANTS = {
    "slotine_li": (({"sliding": False}, "FreeMotion", {}), ({"k": 5.0, "Phi": 0.05}, "FreeMotion", {}),
                   ({"space": "cartesian"}, "PayloadTracking", {"reference": "line"})),
    "pd": (({"gravity_compensation": False}, "FreeMotion", {}),),
    "parra_vega_force": (({"estimator": "robust"}, "WallPolish", {}), ({"estimator": "vss"}, "WallPolish", {}),
                         ({"integrate_force_first": False, "force_feedthrough": False}, "WallPolish", {})),
    "parra_vega_fine": (({"stabilizer": "baumgarte"}, "FineMotion", {}),),
    "parra_vega_free": (({"estimator": "enhanced", "P": 0.01}, "FreeMotion", {}),
                        ({"parametrization": "base", "Gamma": 2.0, "initial_estimate": "model"}, "FreeMotion", {}),
                        ({"parametrization": "physical", "Gamma": 6.0, "initial_estimate": "model",
                          "estimator": "enhanced", "P": 0.01}, "FreeMotion", {})),
}


def _cases():
    for name in sorted(_NDOF_REGISTRY):
        for task in PLANAR_TASKS:
            yield name, task, {}, {}
        for variant, task, task_overrides in VARIANTS.get(name, ()):
            yield name, task, variant, task_overrides


@pytest.mark.parametrize(("name", "task", "variant", "task_overrides"), list(_cases()))
def test_specialisation_equals_the_generic_code(name, task, variant, task_overrides):
    special = make_controller(name, task=task, **variant)
    gains = {**load_gains(name, task), **variant}
    generic = _NDOF_REGISTRY[name](**gains)
    twin = Twin(special, generic)
    try:
        env = ConstrainedArmEnv(task, prior=twin, residual_scale=0.0, **task_overrides)
    except ValueError as exc:
        if "needs a task with a constraint" in str(exc):
            pytest.skip(str(exc))
        raise
    env.reset(seed=0)
    for _ in range(30):
        *_, term, trunc, _ = env.step(np.zeros(2, np.float32))
        if term or trunc:
            break
    env.close()
    assert env.physics_step > 0
    assert twin.worst <= 1e-12, f"{name} on {task}: relative torque difference {twin.worst:.3g}"
    assert controller_class(name) is type(special)
