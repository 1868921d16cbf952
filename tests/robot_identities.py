"""Identities every :class:`~constrained_envs.robots.RobotModel` must satisfy, checked against
independent oracles (the model's own M, C, g, B for the regressor; central finite differences
for Ṁ, J and J̇ dq). Shared by the planar and the pinocchio arms' tests."""

from __future__ import annotations

import numpy as np

from constrained_envs.robots import RobotModel


def regressor_error(robot: RobotModel, q, dq, v, a) -> float:
    """max |Y(q, dq, v, a) θ − (M a + C(q, dq) v + g + B v)| (N m)."""
    lhs = robot.regressor(q, dq, v, a) @ robot.theta()
    rhs = (robot.mass_matrix(q) @ a + robot.coriolis_matrix(q, dq) @ v + robot.gravity(q)
           + robot.friction_matrix() @ v)
    return float(np.abs(lhs - rhs).max())


def mass_matrix_rate(robot: RobotModel, q, dq, h: float = 1e-6) -> np.ndarray:
    """Ṁ along dq by a central difference."""
    return (robot.mass_matrix(q + h * dq) - robot.mass_matrix(q - h * dq)) / (2 * h)


def skew_error(robot: RobotModel, q, dq) -> float:
    """max |N + Nᵀ| of N = Ṁ − 2C (0 for a skew-symmetric N), relative to max |Ṁ|."""
    N = mass_matrix_rate(robot, q, dq) - 2.0 * robot.coriolis_matrix(q, dq)
    return float(np.abs(N + N.T).max() / max(np.abs(mass_matrix_rate(robot, q, dq)).max(), 1e-12))


def christoffel_symmetry_error(robot: RobotModel, q, x, y) -> float:
    """max |C(q, x) y − C(q, y) x| (Christoffel form: the velocity product is symmetric)."""
    return float(np.abs(robot.coriolis_matrix(q, x) @ y - robot.coriolis_matrix(q, y) @ x).max())


def jacobian_error(robot: RobotModel, q, h: float = 1e-6) -> float:
    """max |J − ∂p/∂q (central differences)| (m/rad)."""
    J = robot.tool_jacobian(q)
    fd = np.column_stack([(robot.tool_position(q + h * e) - robot.tool_position(q - h * e)) / (2 * h)
                          for e in np.eye(robot.n)])
    return float(np.abs(J - fd).max())


def jdot_error(robot: RobotModel, q, dq, h: float = 1e-6) -> float:
    """max error of J̇ dq and of J̇ against the central difference (J(q + h dq) − J(q − h dq)) / 2h."""
    dJ = (robot.tool_jacobian(q + h * dq) - robot.tool_jacobian(q - h * dq)) / (2 * h)
    return max(float(np.abs(robot.tool_jdot_dq(q, dq) - dJ @ dq).max()),
               float(np.abs(robot.tool_jacobian_dot(q, dq) - dJ).max()))


def tool_motion_error(robot: RobotModel, q, dq) -> float:
    """max difference of ``tool_motion`` from ``tool_position``, ``tool_jacobian`` and ``tool_jacobian_dot``."""
    p, J, dJ = robot.tool_motion(q, dq)
    return max(float(np.abs(p - robot.tool_position(q)).max()), float(np.abs(J - robot.tool_jacobian(q)).max()),
               float(np.abs(dJ - robot.tool_jacobian_dot(q, dq)).max()))


def inverse_mass_and_bias_error(robot: RobotModel, q, dq, theta) -> float:
    """max error of ``inverse_mass_and_bias_at`` against inv(M(θ)) and Y(q, dq, dq, 0) θ (relative to M⁻¹)."""
    Minv, b = robot.inverse_mass_and_bias_at(q, dq, theta)
    ref_inv = np.linalg.inv(robot.mass_matrix_at(q, theta))
    ref_b = robot.regressor(q, dq, dq, np.zeros(robot.n)) @ theta
    return max(float(np.abs(Minv - ref_inv).max() / np.abs(ref_inv).max()), float(np.abs(b - ref_b).max()))
