"""Forward kinematics and Jacobians of the planar 2-link arm (SPEC §1).

Frame: the motion plane with joint 1 at the origin, first axis ``x``
(horizontal), second axis ``z`` (up, against gravity). ``q1`` is measured from
the x-axis, ``q2`` relative to link 1, both in rad, counter-clockwise positive.
Positions in m, velocities in m/s. The single-point functions are the
plain-float ones of :mod:`~constrained_envs.model.planar` as arrays; the
batch functions (``*_batch``, :func:`tool_positions`) are the same functions
evaluated on columns of rows with numpy's sine and cosine.
"""

from __future__ import annotations

import math

import numpy as np

from constrained_envs.model.params import ArmParams
from constrained_envs.model.planar import tool_kinematics, tool_motion, tool_point


def tool_position(params: ArmParams, q: np.ndarray) -> np.ndarray:
    """Tool-centre position ``p = (x, z)`` (m) in the motion plane."""
    return np.array(tool_point(params.l1, params.l2, float(q[0]), float(q[1])))


def jacobian(params: ArmParams, q: np.ndarray) -> np.ndarray:
    """Tool Jacobian ``J_x = ∂p/∂q`` (2×2, m/rad)."""
    k = tool_kinematics(params.l1, params.l2, float(q[0]), float(q[1]), 0.0, 0.0)
    return np.array(k[2:6]).reshape(2, 2)


def jacobian_dot(params: ArmParams, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Time derivative ``dJ_x/dt`` (2×2, m/(rad s)) along the motion ``dq``."""
    k = tool_kinematics(params.l1, params.l2, float(q[0]), float(q[1]), float(dq[0]), float(dq[1]))
    return np.array(k[6:10]).reshape(2, 2)


def tool_velocity(params: ArmParams, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Tool-centre velocity ``dp = J_x dq`` (m/s)."""
    return jacobian(params, q) @ np.asarray(dq, dtype=float)


def inverse_kinematics(params: ArmParams, p: np.ndarray, elbow: int = 1) -> np.ndarray:
    """Joint angles (rad) that put the tool centre at ``p``.

    ``elbow=+1`` picks ``q2 > 0`` (elbow on the counter-clockwise side),
    ``-1`` picks ``q2 < 0``. Raises ``ValueError`` outside the reachable annulus.
    """
    if elbow not in (1, -1):
        raise ValueError(f"elbow must be +1 or -1, got {elbow}")
    x, z = float(p[0]), float(p[1])
    l1, l2 = params.l1, params.l2
    c2 = (x * x + z * z - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        r_in, r_out = params.reach
        raise ValueError(
            f"point {p} at radius {math.hypot(x, z):.4f} m is outside the workspace "
            f"[{r_in:.4f}, {r_out:.4f}] m"
        )
    q2 = elbow * math.acos(c2)
    q1 = math.atan2(z, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    return np.array([q1, q2])


def joint_reference(
    params: ArmParams, p: np.ndarray, dp: np.ndarray, ddp: np.ndarray, elbow: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint reference ``(q, dq, ddq)`` of a task-space reference ``(p, dp, ddp)``.

    ``dq = J⁻¹ dp`` and ``ddq = J⁻¹ (ddp − dJ dq)``; raises ``ValueError`` at a
    singular configuration.
    """
    q = inverse_kinematics(params, p, elbow)
    J = jacobian(params, q)
    if abs(np.linalg.det(J)) < 1e-9:
        raise ValueError(f"task-space point {p} is at a kinematic singularity")
    dq = np.linalg.solve(J, dp)
    ddq = np.linalg.solve(J, ddp - jacobian_dot(params, q, dq) @ dq)
    return q, dq, ddq


def joint_reference_batch(
    params: ArmParams, p: np.ndarray, dp: np.ndarray, ddp: np.ndarray, elbow: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :func:`joint_reference` over rows of ``p, dp, ddp`` (N×2 each), elbow ``+1`` or ``-1``.

    Raises ``ValueError`` if any point is unreachable or singular
    (``|sin q2| < 1e-3``).
    """
    x, z = p[:, 0], p[:, 1]
    l1, l2 = params.l1, params.l2
    c2 = (x * x + z * z - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if np.any(np.abs(c2) > 1.0):
        k = int(np.argmax(np.abs(c2)))
        inverse_kinematics(params, p[k], elbow)  # raises with the radius in the message
    q2 = elbow * np.arccos(c2)  # |c2| <= 1 here
    s2 = np.sin(q2)
    if np.any(np.abs(s2) < 1e-3):
        k = int(np.argmin(np.abs(s2)))
        raise ValueError(f"task-space point {p[k]} is at a kinematic singularity (sin q2 = {s2[k]:.2g})")
    q1 = np.arctan2(z, x) - np.arctan2(l2 * s2, l1 + l2 * np.cos(q2))
    q = np.stack([q1, q2], axis=1)
    zero = np.zeros_like(q1)
    J = _rows_2x2(tool_kinematics(l1, l2, q1, q2, zero, zero, np.sin, np.cos)[2:6])
    dq = np.linalg.solve(J, dp[..., None])[..., 0]
    dJ = _rows_2x2(tool_kinematics(l1, l2, q1, q2, dq[:, 0], dq[:, 1], np.sin, np.cos)[6:10])
    ddq = np.linalg.solve(J, (ddp - np.einsum("nij,nj->ni", dJ, dq))[..., None])[..., 0]
    return q, dq, ddq


def _rows_2x2(entries: tuple[np.ndarray, ...]) -> np.ndarray:
    """N×2×2 matrices from the four row-major entry columns ``(a11, a12, a21, a22)``."""
    return np.stack(entries, axis=1).reshape(-1, 2, 2)


def tool_positions(params: ArmParams, q: np.ndarray) -> np.ndarray:
    """Tool-centre positions (N×2, m) for rows of joint angles ``q`` (N×2)."""
    return np.stack(tool_point(params.l1, params.l2, q[:, 0], q[:, 1], np.sin, np.cos), axis=1)


def forward_kinematics_batch(
    params: ArmParams, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tool position, velocity and acceleration (N×2 each) for rows of joint motion:
    ``p``, ``dp = J_x dq`` (as the env's tool velocity) and ``ddp = J_x ddq + dJ_x dq``."""
    l1, l2, q1, q2, w1, w2 = params.l1, params.l2, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1]
    x, z, dx, dz = tool_motion(l1, l2, q1, q2, w1, w2, np.sin, np.cos)
    _, _, j11, j12, j21, j22, d11, d12, d21, d22 = tool_kinematics(l1, l2, q1, q2, w1, w2, np.sin, np.cos)
    a1, a2 = ddq[:, 0], ddq[:, 1]
    ddp = np.stack([j11 * a1 + j12 * a2 + d11 * w1 + d12 * w2, j21 * a1 + j22 * a2 + d21 * w1 + d22 * w2], axis=1)
    return np.stack([x, z], axis=1), np.stack([dx, dz], axis=1), ddp
