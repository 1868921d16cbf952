"""A plane in task space and its joint-space geometry for any arm behind the robot seam (SPEC §2 in n joints).

``φ(p) = n·p − c`` (m) of the tool centre ``p`` (d,), unit normal ``n`` pointing
from the robot into the surface, negative on the robot's side, so its
multiplier is the normal force in N and ``τ_contact = −J_φᵀ f_n``. With the
growth offset δ (seed 000) the constraint is ``φ' = φ + δ``. From the robot's
tool Jacobian: ``J_φ = nᵀ J(q)`` (n,), ``J̇_φ dq = nᵀ J̇ dq`` (a plane has no
curvature), ``Q`` (n×(n−1)) holding I in the rows of the independent joints
and ``−J_ind / J_dep`` in the row of the dependent joint (``J_φ Q = 0``), its
time derivative, and ``J_φ⁺ᵀ = J_φᵀ / ‖J_φ‖²``. numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from constrained_envs.robots.base import RobotModel


@dataclass(frozen=True)
class TaskPlane:
    """Plane ``normal · p = distance`` (m) with growth ``offset`` δ (m, ≥ 0) and the ``dependent_joint``
    (index) that the orthogonal decomposition solves for."""

    normal: tuple[float, ...]
    distance: float
    offset: float
    dependent_joint: int
    _n: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=float)
        if n.ndim != 1 or not np.all(np.isfinite(n)) or abs(np.linalg.norm(n) - 1.0) > 1e-9:
            raise ValueError(f"TaskPlane.normal must be a finite unit vector, got {self.normal}")
        if not math.isfinite(self.offset) or self.offset < 0:
            raise ValueError(f"TaskPlane.offset (growth distance δ) must be finite and >= 0, got {self.offset}")
        if not math.isfinite(self.distance):
            raise ValueError(f"TaskPlane.distance must be finite, got {self.distance}")
        n.flags.writeable = False
        object.__setattr__(self, "_n", n)

    @property
    def unit_normal(self) -> np.ndarray:
        """The normal ``n`` (d,), read-only."""
        return self._n

    def surface_values(self, points: np.ndarray) -> np.ndarray:
        """φ of the real surface (offset excluded) at each row of ``points`` (N×d), m."""
        return np.asarray(points, dtype=float) @ self._n - self.distance

    def value_at(self, p: np.ndarray) -> float:
        """φ of the real surface at one point ``p`` (d,), m."""
        return float(self._n @ p) - self.distance

    def geometry(self, robot: RobotModel, q: np.ndarray, dq: np.ndarray) -> tuple[float, np.ndarray, float]:
        """``(φ', J_φ, J̇_φ dq)`` at ``(q, dq)``: the constraint value with offset (m), its Jacobian (n,)
        and the normal acceleration at ``ddq = 0`` (m/s²)."""
        p = robot.tool_position(q)
        J = robot.tool_jacobian(q)
        return self.value_at(p) + self.offset, self._n @ J, float(self._n @ robot.tool_jdot_dq(q, dq))

    def motion(self, robot: RobotModel, q: np.ndarray, dq: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """``(φ', J_φ, dJ_φ/dt)`` at ``(q, dq)`` from one kinematic pass (``J̇_φ dq = dJ_φ · dq``)."""
        p, J, dJ = robot.tool_motion(q, dq)
        return self.value_at(p) + self.offset, self._n @ J, self._n @ dJ

    def J_phi(self, robot: RobotModel, q: np.ndarray) -> np.ndarray:
        """``J_φ = nᵀ J(q)`` (n,), m/rad."""
        return self._n @ robot.tool_jacobian(q)

    def dJ_phi(self, robot: RobotModel, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``dJ_φ/dt = nᵀ J̇(q, dq)`` (n,), m/(rad s)."""
        return self._n @ robot.tool_jacobian_dot(q, dq)

    def Q(self, J_phi: np.ndarray) -> np.ndarray:
        """Motion directions Q (n×(n−1)) of ``J_φ``: ``dq = Q dq_ind`` keeps ``J_φ dq = 0``."""
        d = self.dependent_joint
        Jd = float(J_phi[d])
        if abs(Jd) < 1e-9:
            raise ValueError(f"dependent joint q{d + 1} is singular here (J_phi[{d}] = {Jd:.3g}); "
                             "choose another dependent joint")
        n = len(J_phi)
        out = np.zeros((n, n - 1))
        ind = self.independent_joints(n)
        out[ind, np.arange(n - 1)] = 1.0
        out[d] = -J_phi[ind] / Jd
        return out

    def dQ(self, J_phi: np.ndarray, dJ_phi: np.ndarray) -> np.ndarray:
        """Time derivative of :meth:`Q` (n×(n−1)) from ``J_φ`` and ``dJ_φ/dt``."""
        d = self.dependent_joint
        n = len(J_phi)
        ind = self.independent_joints(n)
        Jd, dJd = float(J_phi[d]), float(dJ_phi[d])
        out = np.zeros((n, n - 1))
        out[d] = -(dJ_phi[ind] * Jd - J_phi[ind] * dJd) / (Jd * Jd)
        return out

    def Q_times(self, J_phi: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``Q v`` (n,) for ``v`` (n−1,) without building Q: v in the independent rows,
        ``−J_ind·v / J_dep`` in the dependent one."""
        d, ind = self.dependent_joint, self.independent_joints(len(J_phi))
        out = np.empty(len(J_phi))
        out[ind] = v
        out[d] = -float(J_phi[ind] @ v) / float(J_phi[d])
        return out

    def dQ_times(self, J_phi: np.ndarray, dJ_phi: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``dQ v`` (n,) for ``v`` (n−1,): zero but in the dependent row."""
        d, ind = self.dependent_joint, self.independent_joints(len(J_phi))
        Jd, dJd = float(J_phi[d]), float(dJ_phi[d])
        out = np.zeros(len(J_phi))
        out[d] = -(float(dJ_phi[ind] @ v) * Jd - float(J_phi[ind] @ v) * dJd) / (Jd * Jd)
        return out

    def Q_terms(self, J_phi: np.ndarray, dJ_phi: np.ndarray, v: np.ndarray, a: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """``(Q v, dQ v + Q a)`` (n,) for ``v, a`` (n−1,): :meth:`Q_times` and :meth:`dQ_times` in one
        pass (the same floating-point operations; what a reference velocity and acceleration need)."""
        d, ind = self.dependent_joint, self.independent_joints(len(J_phi))
        Jd, dJd = float(J_phi[d]), float(dJ_phi[d])
        J_ind = J_phi[ind]
        Jv = float(J_ind @ v)
        qv, qa = np.empty(len(J_phi)), np.empty(len(J_phi))
        qv[ind] = v
        qv[d] = -Jv / Jd
        qa[ind] = a + 0.0  # 0 (the dQ v row) + a, as the sum of the two products
        qa[d] = -(float(dJ_phi[ind] @ v) * Jd - Jv * dJd) / (Jd * Jd) + -float(J_ind @ a) / Jd
        return qv, qa

    def independent_joints(self, n: int) -> np.ndarray:
        """Indices of the n − 1 independent joints, in order (read-only)."""
        return _independent(self.dependent_joint, n)


@lru_cache(maxsize=64)
def _independent(dependent: int, n: int) -> np.ndarray:
    if not 0 <= dependent < n:
        raise ValueError(f"dependent_joint {dependent} is not a joint of a {n}-joint arm")
    out = np.array([i for i in range(n) if i != dependent])
    out.flags.writeable = False
    return out


def pinv_T(J_phi: np.ndarray) -> np.ndarray:
    """``J_φ⁺ᵀ = J_φᵀ / ‖J_φ‖²`` (n,) for one constraint: ``J_φ J_φ⁺ᵀ = 1``."""
    return J_phi / float(J_phi @ J_phi)


def pinv_T_dot(J_phi: np.ndarray, dJ_phi: np.ndarray) -> np.ndarray:
    """Time derivative of :func:`pinv_T`: ``dJᵀ/‖J‖² − 2 Jᵀ (J dJᵀ)/‖J‖⁴`` (SPEC §3.4)."""
    n2 = float(J_phi @ J_phi)
    return dJ_phi / n2 - 2.0 * J_phi * float(J_phi @ dJ_phi) / (n2 * n2)


def pinv_T_and_dot(J_phi: np.ndarray, dJ_phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(pinv_T(J_φ), pinv_T_dot(J_φ, dJ_φ))`` with ‖J_φ‖² computed once (the same operations)."""
    n2 = float(J_phi @ J_phi)
    return J_phi / n2, dJ_phi / n2 - 2.0 * J_phi * float(J_phi @ dJ_phi) / (n2 * n2)


__all__ = ["TaskPlane", "pinv_T", "pinv_T_and_dot", "pinv_T_dot"]
