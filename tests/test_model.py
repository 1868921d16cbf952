"""Equations of the numpy model (SPEC §1–§2): each test can fail if a term is wrong."""

import numpy as np
import pytest
from spec_arm import SPEC_ARM, spec_arm

from constrained_envs.model import (
    CircleConstraint,
    PlaneConstraint,
    coriolis_matrix,
    forward_dynamics,
    friction_matrix,
    gravity_torque,
    inverse_kinematics,
    jacobian,
    jacobian_dot,
    mass_matrix,
    pinv_T,
    pinv_T_dot,
    regressor,
    tool_position,
)
from constrained_envs.tasks import TASK_NAMES, make_task

ARMS = {
    "wall": spec_arm(b1=0.7, b2=0.3),
    "point_mass": spec_arm(l1=1, l2=0.8, lc1=1, lc2=0.8, m1=0.5, m2=0.5, I1=0, I2=0),
    "payload": spec_arm(l1=1, l2=1, lc1=0.5, lc2=1.0, m1=0.9, m2=3.0, I1=0.075, I2=0.4, g=0.0),
}


@pytest.mark.parametrize("arm", ARMS.values(), ids=ARMS.keys())
def test_regressor_identity(arm):
    rng = np.random.default_rng(0)
    theta = arm.theta()
    for _ in range(50):
        q, dq, v, a = rng.normal(scale=2.0, size=(4, 2))
        lhs = regressor(q, dq, v, a, arm.g) @ theta
        rhs = (mass_matrix(arm, q) @ a + coriolis_matrix(arm, q, dq) @ v + gravity_torque(arm, q)
               + friction_matrix(arm) @ v)
        np.testing.assert_allclose(lhs, rhs, atol=1e-12, rtol=1e-12)


@pytest.mark.parametrize("arm", ARMS.values(), ids=ARMS.keys())
def test_mass_matrix_spd_and_passivity(arm):
    rng = np.random.default_rng(1)
    for _ in range(50):
        q, dq = rng.normal(scale=2.0, size=(2, 2))
        H = mass_matrix(arm, q)
        np.testing.assert_allclose(H, H.T)
        assert np.linalg.eigvalsh(H).min() > 0
        eps = 1e-6  # dH/dt along dq by central differences
        dH = (mass_matrix(arm, q + eps * dq) - mass_matrix(arm, q - eps * dq)) / (2 * eps)
        N = dH - 2 * coriolis_matrix(arm, q, dq)
        np.testing.assert_allclose(N, -N.T, atol=1e-8)


def test_jacobian_and_derivative_against_finite_differences():
    arm = ARMS["wall"]
    rng = np.random.default_rng(2)
    eps = 1e-6
    for _ in range(20):
        q, dq = rng.normal(size=(2, 2))
        J_fd = np.column_stack([(tool_position(arm, q + eps * e) - tool_position(arm, q - eps * e)) / (2 * eps)
                                for e in np.eye(2)])
        np.testing.assert_allclose(jacobian(arm, q), J_fd, atol=1e-8)
        dJ_fd = (jacobian(arm, q + eps * dq) - jacobian(arm, q - eps * dq)) / (2 * eps)
        np.testing.assert_allclose(jacobian_dot(arm, q, dq), dJ_fd, atol=1e-8)


def test_forward_dynamics_inverts_inverse_dynamics():
    arm = ARMS["wall"]
    q, dq, ddq = np.array([0.3, 1.1]), np.array([-0.4, 0.9]), np.array([1.5, -2.0])
    tau = regressor(q, dq, dq, ddq, arm.g) @ arm.theta()
    np.testing.assert_allclose(forward_dynamics(arm, q, dq, tau), ddq, atol=1e-12)


def test_inverse_kinematics_round_trip_and_unreachable():
    arm = ARMS["wall"]
    for elbow in (1, -1):
        q = inverse_kinematics(arm, np.array([1.1, 0.4]), elbow)
        np.testing.assert_allclose(tool_position(arm, q), [1.1, 0.4], atol=1e-12)
        assert np.sign(q[1]) == elbow
    with pytest.raises(ValueError, match="outside the workspace"):
        inverse_kinematics(arm, np.array([2.0, 0.0]))


@pytest.mark.parametrize("name", [n for n in TASK_NAMES if make_task(n).controller_constraint is not None])
def test_constraint_geometry_on_task_path(name):
    """J_φ Q = 0, rank Q = 1, J_φ J_φ⁺ᵀ = 1, and dQ, dJ_φ, d(J_φ⁺ᵀ)/dt against finite differences."""
    task = make_task(name)
    arm, c = task.arm, task.controller_constraint
    table = task.reference_table(np.linspace(0, task.config.duration, 41))
    eps = 1e-6
    for q, dq in zip(table.q, table.dq):
        dq = dq + np.array([0.3, -0.2])  # off the constraint velocity too
        J, Q = c.J_phi(arm, q), c.Q(arm, q)
        assert abs(J @ Q[:, 0]) < 1e-12
        assert np.linalg.matrix_rank(Q) == 1
        assert abs(J @ pinv_T(J) - 1.0) < 1e-12
        qp, qm = q + eps * dq, q - eps * dq
        np.testing.assert_allclose(c.dQ(arm, q, dq), (c.Q(arm, qp) - c.Q(arm, qm)) / (2 * eps), atol=1e-6)
        np.testing.assert_allclose(c.dJ_phi(arm, q, dq), (c.J_phi(arm, qp) - c.J_phi(arm, qm)) / (2 * eps), atol=1e-7)
        dP_fd = (pinv_T(c.J_phi(arm, qp)) - pinv_T(c.J_phi(arm, qm))) / (2 * eps)
        np.testing.assert_allclose(pinv_T_dot(J, c.dJ_phi(arm, q, dq)), dP_fd, atol=1e-6)


def test_phi_sign_and_unit_gradient():
    arm = ARMS["wall"]
    wall = PlaneConstraint(dependent_joint=1, offset=0.0, distance=1.2)
    q_in = inverse_kinematics(arm, np.array([1.1, 0.0]))
    assert wall.phi(arm, q_in) == pytest.approx(-0.1)  # negative on the robot's side
    circle = CircleConstraint(dependent_joint=1, offset=0.0, radius=1.0)
    assert circle.surface_value(np.array([1.5, 0.0])) == pytest.approx(-0.5)
    assert np.linalg.norm(circle.gradient(np.array([0.3, 1.2]))) == pytest.approx(1.0)
    # the circle's J_φ has no q1 component: |p| depends on q2 only (SPEC §2)
    q = np.array([0.7, 1.2])
    assert abs(circle.J_phi(arm, q)[0]) < 1e-12
    growth = PlaneConstraint(dependent_joint=1, offset=0.001, distance=1.2)
    assert growth.phi(arm, q_in) == pytest.approx(-0.099)


def test_bad_parameters_name_the_field():
    with pytest.raises(ValueError, match="m2"):
        spec_arm(m2=-1.0)
    with pytest.raises(ValueError, match="l1"):
        spec_arm(l1=0.0)
    with pytest.raises(ValueError, match="unknown parameter-error"):
        SPEC_ARM.with_error({"mass": 0.1})
    with pytest.raises(ValueError, match="dependent_joint"):
        PlaneConstraint(dependent_joint=2, offset=0.0)
    with pytest.raises(ValueError, match="unit vector"):
        PlaneConstraint(dependent_joint=1, offset=0.0, normal=(1.0, 1.0))


def test_with_error_scales_only_named_fields():
    arm = SPEC_ARM
    est = arm.with_error({"m1": 0.25, "I2": -0.1})
    assert est.m1 == pytest.approx(12.5) and est.I2 == pytest.approx(0.09)
    assert (est.m2, est.l1, est.lc2) == (arm.m2, arm.l1, arm.lc2)
