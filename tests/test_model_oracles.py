"""Model functions against oracles from outside the model: energy conservation and the convergence order
of the RK4 step, the forward-kinematics identities of the single-point joint reference, finite
differences of the tool position, and the closed forms of the surfaces' values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from spec_arm import SPEC_ARM, spec_arm

from constrained_envs.model import (
    CircleConstraint,
    PlaneConstraint,
    forward_dynamics,
    inverse_dynamics,
    jacobian,
    jacobian_dot,
    joint_reference,
    mass_matrix,
    rk4_step,
    tool_position,
    tool_velocity,
)

ARM = SPEC_ARM


def _energy(arm, q, dq):
    """T + V from the links' centre-of-mass motion (independent of the model's H and G)."""
    q1, q12, w1, w12 = q[0], q[0] + q[1], dq[0], dq[0] + dq[1]
    v1 = arm.lc1 * w1 * np.array([-math.sin(q1), math.cos(q1)])
    v2 = arm.l1 * w1 * np.array([-math.sin(q1), math.cos(q1)]) + arm.lc2 * w12 * np.array([-math.sin(q12),
                                                                                            math.cos(q12)])
    t = 0.5 * (arm.m1 * v1 @ v1 + arm.I1 * w1**2 + arm.m2 * v2 @ v2 + arm.I2 * w12**2)
    v = arm.g * (arm.m1 * arm.lc1 * math.sin(q1) + arm.m2 * (arm.l1 * math.sin(q1) + arm.lc2 * math.sin(q12)))
    return t + v


def _roll(arm, q, dq, dt, steps):
    for _ in range(steps):
        q, dq = rk4_step(arm, q, dq, np.zeros(2), dt)
    return q, dq


def test_rk4_conserves_the_energy_of_the_frictionless_arm_to_fourth_order():
    arm = spec_arm(b1=0.0, b2=0.0)
    q0, dq0 = np.array([0.3, 0.8]), np.array([1.0, -0.5])
    e0 = _energy(arm, q0, dq0)
    drift = []
    for dt in (4e-3, 2e-3):
        q, dq = _roll(arm, q0, dq0, dt, int(round(0.4 / dt)))
        drift.append(abs(_energy(arm, q, dq) - e0))
    assert drift[0] < 1e-6 * abs(e0) + 1e-6
    assert 8.0 < drift[0] / drift[1] < 64.0  # ~16: the fourth-order method


def test_rk4_against_a_fine_reference_converges_at_fourth_order_with_friction():
    arm = spec_arm(b1=2.0, b2=1.0)
    q0, dq0, tau = np.array([-0.2, 1.1]), np.array([0.4, 0.9]), np.array([5.0, -2.0])
    ref = (q0, dq0)
    for _ in range(256):
        ref = rk4_step(arm, *ref, tau, 0.2 / 256)
    errs = []
    for n in (8, 16):
        x = (q0, dq0)
        for _ in range(n):
            x = rk4_step(arm, *x, tau, 0.2 / n)
        errs.append(np.abs(np.concatenate(x) - np.concatenate(ref)).max())
    assert 10.0 < errs[0] / errs[1] < 24.0
    # one step under a torque: the acceleration is the forward dynamics (H ddq + bias = tau)
    ddq = forward_dynamics(arm, q0, dq0, tau)
    np.testing.assert_allclose(mass_matrix(arm, q0) @ ddq + inverse_dynamics(arm, q0, dq0, np.zeros(2)), tau,
                               atol=1e-10)
    assert np.abs(forward_dynamics(arm, q0, dq0, tau) - forward_dynamics(SPEC_ARM, q0, dq0, tau)).max() > 0.01


@pytest.mark.parametrize("elbow", [1, -1])
def test_joint_reference_satisfies_the_kinematics_it_inverts(elbow):
    p, dp, ddp = np.array([1.1, 0.6]), np.array([0.2, -0.3]), np.array([-0.5, 0.4])
    q, dq, ddq = joint_reference(ARM, p, dp, ddp, elbow)
    assert np.sign(q[1]) == elbow
    np.testing.assert_allclose(tool_position(ARM, q), p, atol=1e-12)
    np.testing.assert_allclose(jacobian(ARM, q) @ dq, dp, atol=1e-12)
    np.testing.assert_allclose(jacobian(ARM, q) @ ddq + jacobian_dot(ARM, q, dq) @ dq, ddp, atol=1e-12)
    with pytest.raises(ValueError, match="outside the workspace"):
        joint_reference(ARM, np.array([3.0, 0.0]), dp, ddp)
    with pytest.raises(ValueError, match="singularity"):
        joint_reference(ARM, np.array([ARM.l1 + ARM.l2, 0.0]), dp, ddp)  # stretched out
    with pytest.raises(ValueError, match="elbow must be"):
        joint_reference(ARM, p, dp, ddp, elbow=0)


def test_tool_velocity_is_the_rate_of_the_tool_position():
    q, dq, h = np.array([0.4, 1.3]), np.array([0.7, -1.1]), 1e-6
    fd = (tool_position(ARM, q + h * dq) - tool_position(ARM, q - h * dq)) / (2 * h)
    np.testing.assert_allclose(tool_velocity(ARM, q, dq), fd, atol=1e-8)


def test_surface_values_are_the_closed_forms_row_by_row():
    pts = np.array([[1.2, 0.0], [0.5, -0.7], [-0.3, 1.4]])
    plane = PlaneConstraint(dependent_joint=1, offset=0.001, normal=(0.6, 0.8), distance=0.9)
    np.testing.assert_allclose(plane.surface_values(pts), pts @ [0.6, 0.8] - 0.9, atol=1e-15)
    circle = CircleConstraint(dependent_joint=1, offset=0.0, radius=1.3)
    np.testing.assert_allclose(circle.surface_values(pts), 1.3 - np.linalg.norm(pts, axis=1), atol=1e-15)
    for s in (plane, circle):
        np.testing.assert_allclose(s.surface_values(pts), [s.surface_value(p) for p in pts], atol=1e-15)
