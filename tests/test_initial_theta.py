"""``initial_theta``: the adaptive controllers can start from an identified θ̂ (seed 000 Remark 3)."""

import numpy as np
import pytest

from baselines import make_controller
from baselines.base import THETA_HAT_KEYS
from constrained_envs.tasks import make_task

CASES = [("slotine_li", "PayloadTracking"), ("parra_vega_force", "WallPolish"), ("parra_vega_fine", "FineMotion")]


@pytest.mark.parametrize("name,task_name", CASES)
def test_initial_theta_replaces_the_model_estimate(name, task_name):
    task = make_task(task_name)
    theta0 = task.arm.theta() * 1.1 + 0.01
    ctrl = make_controller(name, task=task_name, initial_theta=theta0.tolist(), Gamma=0.0)
    ctrl.reset(task.context(1e-3))
    from constrained_envs.interfaces import Measurement

    q0, dq0 = task.initial_state()
    ctrl.torque(Measurement.from_arrays(0.0, q0, dq0, np.zeros(2), 0.0), task.reference(0.0))
    sig = ctrl.signals()
    np.testing.assert_allclose([sig[n] for n in THETA_HAT_KEYS], theta0, rtol=1e-12)
    default = make_controller(name, task=task_name, Gamma=0.0)
    default.reset(task.context(1e-3))
    default.torque(Measurement.from_arrays(0.0, q0, dq0, np.zeros(2), 0.0), task.reference(0.0))
    np.testing.assert_allclose([default.signals()[n] for n in THETA_HAT_KEYS], task.estimated_arm.theta(), rtol=1e-12)


@pytest.mark.parametrize("bad", [[1.0, 2.0], "abc", [np.nan] * 7])
def test_bad_initial_theta_names_the_gain(bad):
    with pytest.raises(ValueError, match="initial_theta"):
        make_controller("slotine_li", task="PayloadTracking", initial_theta=bad)
