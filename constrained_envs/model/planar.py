"""The arm's hot-path math with plain floats: kinematics, regressor, constraint geometry (SPEC §1–§2).

One implementation, shared by the environment's physics-step loop, its sensor
model and every controller (called up to once per physics step): for 2×2
algebra plain floats are several times faster than small numpy arrays
(SPEC §6). The numpy model (:mod:`~constrained_envs.model.kinematics`,
:mod:`~constrained_envs.model.dynamics`, :mod:`~constrained_envs.model.constraints`)
is built from these functions or checked against them
(``tests/test_planar.py``).

Frame and units as in :mod:`~constrained_envs.model.kinematics`: the motion
plane ``(x, z)`` with joint 1 at the origin, angles in rad, lengths in m.
``l1, l2`` are the link lengths.

The kinematics functions take the sine and cosine as keyword arguments
(``math``'s by default): given numpy's (``sin=np.sin, cos=np.cos``) and
arrays of angles and rates, the same code computes the rows of a batch, so
the kinematics is written once (:mod:`~constrained_envs.model.kinematics`'s
batch functions are these).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

_sin, _cos = math.sin, math.cos


def tool_point(l1: float, l2: float, q1: Any, q2: Any, sin: Any = _sin, cos: Any = _cos) -> tuple[Any, Any]:
    """Tool-centre position ``p = (x, z)`` (m), SPEC §1."""
    q12 = q1 + q2
    return l1 * cos(q1) + l2 * cos(q12), l1 * sin(q1) + l2 * sin(q12)


def tool_motion(l1: float, l2: float, q1: Any, q2: Any, w1: Any, w2: Any, sin: Any = _sin, cos: Any = _cos
                ) -> tuple[Any, Any, Any, Any]:
    """Tool-centre position and velocity ``(x, z, dx, dz)`` (m, m/s) at joint velocities ``w`` (rad/s)."""
    c1, s1, c12, s12 = cos(q1), sin(q1), cos(q1 + q2), sin(q1 + q2)
    w12 = w1 + w2
    return (l1 * c1 + l2 * c12, l1 * s1 + l2 * s12,
            -l1 * s1 * w1 - l2 * s12 * w12, l1 * c1 * w1 + l2 * c12 * w12)


def tool_kinematics(l1: float, l2: float, q1: Any, q2: Any, dq1: Any, dq2: Any, sin: Any = _sin,
                    cos: Any = _cos) -> tuple[Any, ...]:
    """``(x, z, j11, j12, j21, j22, d11, d12, d21, d22)``: the tool position (m), the Jacobian
    ``J_x = ∂p/∂q`` (m/rad, row-major) and its time derivative ``dJ_x/dt`` along ``dq``."""
    s1, c1 = sin(q1), cos(q1)
    s12, c12 = sin(q1 + q2), cos(q1 + q2)
    w12 = dq1 + dq2
    return (l1 * c1 + l2 * c12, l1 * s1 + l2 * s12,
            -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12,
            -l1 * c1 * dq1 - l2 * c12 * w12, -l2 * c12 * w12, -l1 * s1 * dq1 - l2 * s12 * w12, -l2 * s12 * w12)


# Regressor Y(q, dq, v, a) (2×7) of SPEC §1, columns THETA_NAMES = (θ1..θ5, b1, b2):
#   row 1: [a1, a1+a2, c2(2a1+a2) − s2(dq2 v1 + (dq1+dq2) v2), g c1, g c12, v1, 0]
#   row 2: [0,  a1+a2, c2 a1 + s2 dq1 v1,                       0,    g c12, 0,  v2]
# Only (a1 + a2, Y13, Y23) mix v and a; the gravity entries g c1, g c12 depend on q only.
def regressor_entries(
    c2: float, s2: float, dq1: float, dq2: float, v1: float, v2: float, a1: float, a2: float
) -> tuple[float, float, float]:
    """``(a1 + a2, Y13, Y23)`` of ``Y(q, dq, v, a)`` with ``c2 = cos q2``, ``s2 = sin q2``."""
    a12 = a1 + a2
    return a12, c2 * (a1 + a12) - s2 * (dq2 * v1 + (dq1 + dq2) * v2), c2 * a1 + s2 * dq1 * v1


def regressor_times(
    y: tuple[float, float, float], gc1: float, gc12: float, v1: float, v2: float, a1: float, th: Sequence[float]
) -> tuple[float, float]:
    """``Y θ = H a + C(q, dq) v + G + B0 v`` (N m) from ``y = regressor_entries(...)``;
    ``gc1 = g cos q1``, ``gc12 = g cos(q1 + q2)`` (0 for both drops gravity)."""
    a12, y13, y23 = y
    return (
        th[0] * a1 + th[1] * a12 + th[2] * y13 + th[3] * gc1 + th[4] * gc12 + th[5] * v1,
        th[1] * a12 + th[2] * y23 + th[4] * gc12 + th[6] * v2,
    )


def regressor_transpose_times(
    y: tuple[float, float, float], gc1: float, gc12: float, v1: float, v2: float, a1: float, w1: float, w2: float
) -> tuple[float, float, float, float, float, float, float]:
    """``Yᵀ w`` (7,) from ``y = regressor_entries(...)`` (the adaptive laws' ``Y_rᵀ S``)."""
    a12, y13, y23 = y
    w12 = w1 + w2
    return a1 * w1, a12 * w12, y13 * w1 + y23 * w2, gc1 * w1, gc12 * w12, v1 * w1, v2 * w2


def constraint_geometry(
    surface: Any, l1: float, l2: float, q1: float, q2: float, dq1: float, dq2: float
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """Constraint geometry of ``surface`` (a :class:`~constrained_envs.model.constraints.Constraint`)
    at ``(q, dq)`` in one pass (SPEC §2).

    Returns ``(φ', J1, J2, dJ1, dJ2, Q1, Q2, dQ1, dQ2)``: the constraint value
    with the growth offset (m), ``J_φ = ∇φᵀ J_x`` and ``dJ_φ/dt = (∇²φ dp)ᵀ J_x
    + ∇φᵀ dJ_x`` (m/rad, m/(rad s)), the motion direction ``Q`` (2×1,
    ``J_φ Q = 0``, 1 at the independent joint) and its derivative: the
    constraint's ``phi``, ``J_phi``, ``dJ_phi``, ``Q`` and ``dQ`` at once.
    ``ValueError`` where the dependent joint is singular, as :meth:`Constraint.Q`.
    """
    x, z, j11, j12, j21, j22, d11, d12, d21, d22 = tool_kinematics(l1, l2, q1, q2, dq1, dq2)
    n1, n2 = surface.normal_at(x, z)
    h11, h12, h21, h22 = surface.hessian_at(x, z)
    px, pz = j11 * dq1 + j12 * dq2, j21 * dq1 + j22 * dq2  # dp = J_x dq
    h1 = h11 * px + h12 * pz
    h2 = h21 * px + h22 * pz
    J1, J2 = n1 * j11 + n2 * j21, n1 * j12 + n2 * j22
    dJ1 = h1 * j11 + h2 * j21 + n1 * d11 + n2 * d21
    dJ2 = h1 * j12 + h2 * j22 + n1 * d12 + n2 * d22
    phi = surface.value_at(x, z) + surface.offset
    if surface.dependent_joint == 1:
        Jd, Ji, dJd, dJi = J2, J1, dJ2, dJ1
    else:
        Jd, Ji, dJd, dJi = J1, J2, dJ1, dJ2
    if abs(Jd) < 1e-9:
        raise ValueError(f"dependent joint q{surface.dependent_joint + 1} is singular here "
                         f"(J_phi = {Jd:.3g}); choose the other dependent joint")
    qd = -Ji / Jd
    dqd = -(dJi * Jd - Ji * dJd) / (Jd * Jd)
    if surface.dependent_joint == 1:
        return phi, J1, J2, dJ1, dJ2, 1.0, qd, 0.0, dqd
    return phi, J1, J2, dJ1, dJ2, qd, 1.0, dqd, 0.0


def constraint_pinv(J1: float, J2: float, dJ1: float, dJ2: float) -> tuple[float, float, float, float]:
    """``J_φ⁺ᵀ = J_φᵀ / ‖J_φ‖²`` and its derivative ``dJ_φᵀ/‖J‖² − 2 J_φᵀ (J_φ dJ_φᵀ)/‖J‖⁴``
    (one constraint, SPEC §3.4), as ``(P1, P2, dP1, dP2)``."""
    n2 = J1 * J1 + J2 * J2
    k = 2.0 * (J1 * dJ1 + J2 * dJ2) / (n2 * n2)
    return J1 / n2, J2 / n2, dJ1 / n2 - k * J1, dJ2 / n2 - k * J2


__all__ = ["constraint_geometry", "constraint_pinv", "regressor_entries", "regressor_times",
           "regressor_transpose_times", "tool_kinematics", "tool_motion", "tool_point"]
