"""The robot seam with the planar 2-link arm behind it: the identities of the protocol, and the
same numbers as the arm's model functions (the 2-link code keeps one source of its math)."""

from __future__ import annotations

import numpy as np
import pytest

from constrained_envs.model import coriolis_matrix, gravity_torque, jacobian, mass_matrix, tool_position
from constrained_envs.model.params import ArmParams
from constrained_envs.robots import PlanarRobot, RobotModel, inverse_dynamics
from constrained_envs.tasks import make_task
from tests.robot_identities import (
    christoffel_symmetry_error,
    inverse_mass_and_bias_error,
    jacobian_error,
    jdot_error,
    regressor_error,
    skew_error,
    tool_motion_error,
)

PARAMS = ArmParams(l1=1.0, l2=0.8, lc1=0.42, lc2=0.57, m1=10.0, m2=7.0, I1=0.2, I2=0.1, b1=2.0, b2=1.5, g=9.81)


@pytest.fixture
def robot() -> PlanarRobot:
    return PlanarRobot.from_params(PARAMS)


def test_planar_robot_is_a_robot_model(robot):
    assert isinstance(robot, RobotModel)
    assert robot.n == 2 and len(robot.theta()) == len(robot.theta_names) == 7


@pytest.mark.parametrize("seed", range(5))
def test_planar_identities(robot, seed):
    rng = np.random.default_rng(seed)
    q, dq, v, a = (rng.uniform(-2, 2, 2) for _ in range(4))
    assert regressor_error(robot, q, dq, v, a) < 1e-12
    assert skew_error(robot, q, dq) < 1e-8
    assert christoffel_symmetry_error(robot, q, dq, v) < 1e-12
    assert jacobian_error(robot, q) < 1e-8
    assert jdot_error(robot, q, dq) < 1e-7
    assert tool_motion_error(robot, q, dq) < 1e-15
    assert inverse_mass_and_bias_error(robot, q, dq, 1.3 * robot.theta()) < 1e-12


def test_planar_robot_equals_the_model_functions(robot):
    rng = np.random.default_rng(7)
    q, dq = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
    np.testing.assert_allclose(robot.mass_matrix(q), mass_matrix(PARAMS, q), rtol=0, atol=1e-13)
    np.testing.assert_allclose(robot.coriolis_matrix(q, dq), coriolis_matrix(PARAMS, q, dq), rtol=0, atol=1e-13)
    np.testing.assert_allclose(robot.gravity(q), gravity_torque(PARAMS, q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(robot.tool_position(q), tool_position(PARAMS, q), rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.tool_jacobian(q), jacobian(PARAMS, q), rtol=0, atol=1e-15)


def test_with_theta_is_the_estimated_arm(robot):
    estimated = PARAMS.with_error({"m2": 0.25, "I1": -0.1})
    other = robot.with_theta(estimated.theta())
    q = np.array([0.3, 1.1])
    np.testing.assert_allclose(other.mass_matrix(q), mass_matrix(estimated, q), rtol=0, atol=1e-13)
    assert other.theta()[0] != pytest.approx(robot.theta()[0])


def test_every_task_arm_fits_the_seam():
    for name in ("WallPolish", "FreeMotion", "PayloadTracking"):
        task = make_task(name)
        r = PlanarRobot.from_params(task.arm)
        q = np.array([0.4, 0.9])
        dq = np.array([0.2, -0.5])
        ddq = np.array([1.0, 0.3])
        expected = mass_matrix(task.arm, q) @ ddq + coriolis_matrix(task.arm, q, dq) @ dq \
            + gravity_torque(task.arm, q) + np.diag([task.arm.b1, task.arm.b2]) @ dq
        np.testing.assert_allclose(inverse_dynamics(r, q, dq, ddq), expected, rtol=0, atol=1e-11)


def test_wrong_theta_length_is_an_error():
    with pytest.raises(ValueError, match="theta_values needs 7"):
        PlanarRobot(1.0, 0.8, 9.81, (1.0, 2.0))
