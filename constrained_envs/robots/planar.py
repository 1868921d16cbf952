"""The planar 2-link arm behind the robot seam (:class:`~constrained_envs.robots.base.RobotModel`).

θ is the base-parameter vector of SPEC §1 (``THETA_NAMES``: θ1..θ5, b1, b2);
everything of the dynamics follows from θ, the link lengths and gravity, so a
controller's estimate θ̂ gives its whole model (:meth:`PlanarRobot.with_theta`).
The formulas are those of :mod:`constrained_envs.model` (the arm's one
implementation); the tool frame is the motion plane ``(x, z)`` (d = 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from constrained_envs.model.dynamics import regressor as planar_regressor
from constrained_envs.model.params import THETA_NAMES, ArmParams
from constrained_envs.model.planar import tool_kinematics, tool_point


def mass_matrix_entries(theta, c2: float) -> tuple[float, float, float]:
    """``(H11, H12, H22)`` of the planar arm's inertia matrix (SPEC §1) from θ and ``c2 = cos q2``
    (plain floats: the fine-motion controller's Ĥ at every call)."""
    t1, t2, t3 = theta[0], theta[1], theta[2]
    h12 = t2 + t3 * c2
    return t1 + t2 + 2.0 * t3 * c2, h12, t2


@dataclass(frozen=True)
class PlanarRobot:
    """Planar 2-link arm: link lengths ``l1, l2`` (m), gravity ``g`` (m/s², along −z of the
    motion plane) and θ (7,). Build one with :meth:`from_params`."""

    l1: float
    l2: float
    g: float
    theta_values: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.theta_values) != len(THETA_NAMES):
            raise ValueError(f"PlanarRobot.theta_values needs {len(THETA_NAMES)} entries {THETA_NAMES}, "
                             f"got {len(self.theta_values)}")

    @classmethod
    def from_params(cls, params: ArmParams) -> PlanarRobot:
        """The arm of ``params`` (θ = :meth:`ArmParams.theta`)."""
        return cls(float(params.l1), float(params.l2), float(params.g), tuple(float(x) for x in params.theta()))

    n = 2
    theta_names = THETA_NAMES

    def theta(self) -> np.ndarray:
        return np.array(self.theta_values)

    def with_theta(self, theta: np.ndarray) -> PlanarRobot:
        return PlanarRobot(self.l1, self.l2, self.g, tuple(float(x) for x in theta))

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        return self.mass_matrix_at(q, self.theta_values)

    def mass_matrix_at(self, q: np.ndarray, theta) -> np.ndarray:
        h11, h12, h22 = mass_matrix_entries(theta, math.cos(float(q[1])))
        return np.array([[h11, h12], [h12, h22]])

    def coriolis_matrix(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        h = self.theta_values[2] * math.sin(float(q[1]))  # θ3 sin q2 = m2 l1 lc2 sin q2
        dq1, dq2 = float(dq[0]), float(dq[1])
        return np.array([[-h * dq2, -h * (dq1 + dq2)], [h * dq1, 0.0]])

    def gravity(self, q: np.ndarray) -> np.ndarray:
        t4, t5 = self.theta_values[3:5]
        c1, c12 = math.cos(float(q[0])), math.cos(float(q[0] + q[1]))
        return self.g * np.array([t4 * c1 + t5 * c12, t5 * c12])

    def inverse_mass_and_bias_at(self, q: np.ndarray, dq: np.ndarray, theta) -> tuple[np.ndarray, np.ndarray]:
        return np.linalg.inv(self.mass_matrix_at(q, theta)), self.regressor(q, dq, dq, np.zeros(2)) @ np.asarray(theta)

    def friction_matrix(self) -> np.ndarray:
        return np.diag(self.theta_values[5:7])

    def regressor(self, q: np.ndarray, dq: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        return planar_regressor(q, dq, v, a, self.g)

    def tool_position(self, q: np.ndarray) -> np.ndarray:
        return np.array(tool_point(self.l1, self.l2, float(q[0]), float(q[1])))

    def tool_jacobian(self, q: np.ndarray) -> np.ndarray:
        k = tool_kinematics(self.l1, self.l2, float(q[0]), float(q[1]), 0.0, 0.0)
        return np.array(k[2:6]).reshape(2, 2)

    def tool_jdot_dq(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return self.tool_jacobian_dot(q, dq) @ np.asarray(dq, dtype=float)

    def tool_motion(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        k = tool_kinematics(self.l1, self.l2, float(q[0]), float(q[1]), float(dq[0]), float(dq[1]))
        return np.array(k[0:2]), np.array(k[2:6]).reshape(2, 2), np.array(k[6:10]).reshape(2, 2)

    def tool_jacobian_dot(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        k = tool_kinematics(self.l1, self.l2, float(q[0]), float(q[1]), float(dq[0]), float(dq[1]))
        return np.array(k[6:10]).reshape(2, 2)


__all__ = ["PlanarRobot", "mass_matrix_entries"]
