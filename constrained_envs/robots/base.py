"""The robot seam: what every controller and task needs of an arm, for any number of joints n.

A :class:`RobotModel` is one arm with one parameter vector θ (the true arm, or
a controller's estimate of it). Joint space ``q, dq`` (rad, rad/s, shape
(n,)); torques in N m; the tool point ``p(q)`` in the arm's task frame (m,
shape (d,): d = 2 for the planar arm's motion plane ``(x, z)``, 3 for a
spatial arm's base frame), its Jacobian ``J(q) = ∂p/∂q`` (d×n) and the
velocity product ``J̇(q, dq) dq`` (d,). The dynamics (SPEC §1, in n joints)::

    M(q) ddq + C(q, dq) dq + g(q) + B dq = τ

with ``C`` in Christoffel form (``Ṁ − 2C`` skew-symmetric and ``C(q, x) y =
C(q, y) x``) and ``B`` the viscous joint friction. The dynamics are linear in θ:
``Y(q, dq, v, a) θ = M a + C(q, dq) v + g + B v`` for any ``v, a``; with
``v = dq_r``, ``a = ddq_r`` it is the regressor of every adaptive law (SPEC §3).

Implementations: :class:`~constrained_envs.robots.planar.PlanarRobot` (the
2-link arm of :mod:`constrained_envs.model`, numpy only) and
:class:`~constrained_envs.robots.pinocchio_robot.PinocchioRobot` (an arm from a
URDF with a robot YAML's parameters, pinocchio). This module imports numpy only.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class RobotModel(Protocol):
    """One arm with one parameter vector θ (see the module docstring for frames and units)."""

    @property
    def n(self) -> int:
        """Number of joints."""

    @property
    def theta_names(self) -> tuple[str, ...]:
        """Names of the entries of :meth:`theta`, in order."""

    def theta(self) -> np.ndarray:
        """The parameter vector θ of this arm (p,), order of :attr:`theta_names` (a new array)."""

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix ``M(q)`` (n×n, kg m²), symmetric positive definite."""

    def coriolis_matrix(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis/centrifugal matrix ``C(q, dq)`` (n×n, Christoffel form)."""

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque ``g(q)`` (n,)."""

    def friction_matrix(self) -> np.ndarray:
        """Viscous joint friction ``B`` (n×n, N m s/rad, diagonal)."""

    def regressor(self, q: np.ndarray, dq: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``Y(q, dq, v, a)`` (n×p) with ``Y θ = M a + C(q, dq) v + g + B v``."""

    def tool_position(self, q: np.ndarray) -> np.ndarray:
        """Tool-centre position ``p(q)`` (d,), m."""

    def tool_jacobian(self, q: np.ndarray) -> np.ndarray:
        """``J(q) = ∂p/∂q`` (d×n), m/rad."""

    def tool_jdot_dq(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``J̇(q, dq) dq`` (d,), m/s²: the tool acceleration at ``ddq = 0``."""

    def tool_jacobian_dot(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``J̇(q, dq) = dJ/dt`` along ``dq`` (d×n), m/(rad s)."""

    def tool_motion(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p, J, J̇)`` at once (one kinematic pass where the implementation has one)."""

    def mass_matrix_at(self, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """``M(q)`` of this arm with the parameter vector ``theta`` (an adaptive controller's Ĥ)."""

    def inverse_mass_and_bias_at(self, q: np.ndarray, dq: np.ndarray, theta: np.ndarray
                                 ) -> tuple[np.ndarray, np.ndarray]:
        """``(M⁻¹(q), C(q, dq) dq + g(q) + B dq)`` of this arm with the parameter vector ``theta``."""

    def with_theta(self, theta: np.ndarray) -> RobotModel:
        """The same arm with the parameter vector ``theta`` (a controller's estimate)."""


def inverse_dynamics(robot: RobotModel, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """``M ddq + C dq + g + B dq`` (n,) from the regressor: ``Y(q, dq, dq, ddq) θ``."""
    return robot.regressor(q, dq, dq, ddq) @ robot.theta()


__all__ = ["RobotModel", "inverse_dynamics"]
