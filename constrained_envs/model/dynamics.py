"""Rigid-body dynamics of the planar 2-link arm and its linear regressor (SPEC §1).

    H(q) ddq + (B0 + C(q, dq)) dq + G(q) = u + τ_contact

Joint torques in N m, angles in rad. ``G`` uses ``params.g`` along the
negative second axis of the motion plane. Every function takes the physical
:class:`~constrained_envs.model.params.ArmParams`; the regressor works on the
base parameters θ of :meth:`ArmParams.theta` so that
``regressor(q, dq, v, a, g) @ theta == H a + C v + G + B0 v``.
"""

from __future__ import annotations

import math

import numpy as np

from constrained_envs.model.params import ArmParams
from constrained_envs.model.planar import regressor_entries


def mass_matrix(params: ArmParams, q: np.ndarray) -> np.ndarray:
    """Inertia matrix ``H(q)`` (2×2, kg m²), symmetric positive definite."""
    t1, t2, t3 = params.theta()[:3]
    c2 = math.cos(float(q[1]))
    h12 = t2 + t3 * c2
    return np.array([[t1 + t2 + 2.0 * t3 * c2, h12], [h12, t2]])


def coriolis_matrix(params: ArmParams, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Coriolis/centrifugal matrix ``C(q, dq)`` (2×2) with ``dH − 2C`` skew-symmetric."""
    h = params.m2 * params.l1 * params.lc2 * math.sin(float(q[1]))
    dq1, dq2 = float(dq[0]), float(dq[1])
    return np.array([[-h * dq2, -h * (dq1 + dq2)], [h * dq1, 0.0]])


def gravity_torque(params: ArmParams, q: np.ndarray) -> np.ndarray:
    """Gravity torque ``G(q)`` (N m)."""
    theta = params.theta()
    c1, c12 = math.cos(float(q[0])), math.cos(float(q[0] + q[1]))
    return params.g * np.array([theta[3] * c1 + theta[4] * c12, theta[4] * c12])


def friction_matrix(params: ArmParams) -> np.ndarray:
    """Viscous joint friction ``B0 = diag(b1, b2)`` (N m s/rad)."""
    return np.diag([params.b1, params.b2])


def regressor(
    q: np.ndarray, dq: np.ndarray, v: np.ndarray, a: np.ndarray, g: float
) -> np.ndarray:
    """Regressor ``Y(q, dq, v, a)`` (2×7) with ``Y θ = H a + C(q, dq) v + G + B0 v``.

    Columns follow :data:`~constrained_envs.model.params.THETA_NAMES`; ``g`` is
    the gravity of the motion plane (m/s²). The entries are those of
    :func:`~constrained_envs.model.planar.regressor_entries` (the controllers' plain-float regressor).
    """
    q1, q2 = float(q[0]), float(q[1])
    dq1, dq2 = float(dq[0]), float(dq[1])
    v1, v2 = float(v[0]), float(v[1])
    a1, a2 = float(a[0]), float(a[1])
    a12, y13, y23 = regressor_entries(math.cos(q2), math.sin(q2), dq1, dq2, v1, v2, a1, a2)
    gc12 = g * math.cos(q1 + q2)
    return np.array([[a1, a12, y13, g * math.cos(q1), gc12, v1, 0.0], [0.0, a12, y23, 0.0, gc12, 0.0, v2]])


def inverse_dynamics(
    params: ArmParams, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
) -> np.ndarray:
    """Joint torque ``H ddq + (B0 + C) dq + G`` (N m) for free motion."""
    return regressor(q, dq, dq, ddq, params.g) @ params.theta()


def forward_dynamics(
    params: ArmParams, q: np.ndarray, dq: np.ndarray, tau: np.ndarray
) -> np.ndarray:
    """Joint acceleration (rad/s²) under the total joint torque ``tau`` (N m)."""
    bias = inverse_dynamics(params, q, dq, np.zeros(2))
    return np.linalg.solve(mass_matrix(params, q), np.asarray(tau, dtype=float) - bias)


def rk4_step(
    params: ArmParams, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """One classical Runge-Kutta step of the free dynamics at constant torque."""

    def f(x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[2:], forward_dynamics(params, x[:2], x[2:], tau)])

    x = np.concatenate([q, dq]).astype(float)
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x[:2], x[2:]
