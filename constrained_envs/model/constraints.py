"""Holonomic constraint geometry in joint space (SPEC §2).

Every surface is a unit-gradient function ``φ(p)`` (m) of the tool-centre
position ``p = (x, z)`` in the motion plane, **negative on the robot's side**,
so that its multiplier is the normal force in N and ``τ_contact = −J_φᵀ f_n``
with ``f_n ≥ 0`` the normal force the surface exerts on the tool.

From ``φ`` and the arm kinematics this module builds ``J_φ = ∇φᵀ J_x`` (1×2,
returned as shape (2,)), its time derivative, the motion directions ``Q``
(``dq = Q dq_ind``, ``J_φ Q = 0``) with their derivative, and the pseudo-inverse
``J_φ⁺ᵀ = J_φᵀ / ‖J_φ‖²``. For the circle ``Q`` equals the reduced-dynamics
``L = [1, 0]ᵀ`` of seed 003 (its dependent joint is q2).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from constrained_envs.model.kinematics import jacobian, jacobian_dot, tool_position
from constrained_envs.model.params import ArmParams


@dataclass(frozen=True)
class Constraint(ABC):
    """A surface ``φ(p) = 0`` with a chosen dependent joint (0 or 1).

    ``offset`` is the growth offset δ (m) of seed 000: the constraint used is
    ``φ'(p) = φ(p) + δ``, a surface lying δ in front of the real one.
    """

    dependent_joint: int
    offset: float

    def __post_init__(self) -> None:
        if self.dependent_joint not in (0, 1):
            raise ValueError(f"dependent_joint must be 0 or 1, got {self.dependent_joint}")
        if not math.isfinite(self.offset) or self.offset < 0:
            raise ValueError(f"offset (growth distance δ) must be finite and >= 0, got {self.offset}")

    @abstractmethod
    def value_at(self, x: float, z: float) -> float:
        """φ of the real surface (m) at the point ``(x, z)`` (m), negative on the robot's side."""

    def surface_value(self, p: np.ndarray) -> float:
        """φ(p) of the real surface (m), :meth:`value_at` of a point given as a pair."""
        return self.value_at(float(p[0]), float(p[1]))

    @abstractmethod
    def surface_values(self, points: np.ndarray) -> np.ndarray:
        """φ of the real surface at each row of ``points`` (N×2), vectorised."""

    @abstractmethod
    def normal_at(self, x: float, z: float) -> tuple[float, float]:
        """Unit gradient ∇φ at the point ``(x, z)`` (m) as two floats: the outward normal
        pointing from the robot into the surface (the hot-path form of :meth:`gradient`)."""

    @abstractmethod
    def hessian_at(self, x: float, z: float) -> tuple[float, float, float, float]:
        """Second derivative ∇²φ at ``(x, z)`` (1/m) as four floats, row-major."""

    def gradient(self, p: np.ndarray) -> np.ndarray:
        """Unit gradient ∇φ(p) (2,), :meth:`normal_at` as an array."""
        return np.array(self.normal_at(float(p[0]), float(p[1])))

    def hessian(self, p: np.ndarray) -> np.ndarray:
        """Second derivative ∇²φ(p) (2×2, 1/m), :meth:`hessian_at` as an array."""
        return np.array(self.hessian_at(float(p[0]), float(p[1]))).reshape(2, 2)

    # --- joint-space quantities -------------------------------------------------
    def phi(self, params: ArmParams, q: np.ndarray) -> float:
        """Constraint value φ'(q) = φ(p(q)) + δ (m)."""
        return self.surface_value(tool_position(params, q)) + self.offset

    def J_phi(self, params: ArmParams, q: np.ndarray) -> np.ndarray:
        """Constraint Jacobian ``J_φ = ∇φᵀ J_x`` (2,), m/rad."""
        return self.gradient(tool_position(params, q)) @ jacobian(params, q)

    def dJ_phi(self, params: ArmParams, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``dJ_φ/dt = (∇²φ dp)ᵀ J_x + ∇φᵀ dJ_x`` (2,)."""
        p = tool_position(params, q)
        J = jacobian(params, q)
        dp = J @ dq
        return (self.hessian(p) @ dp) @ J + self.gradient(p) @ jacobian_dot(params, q, dq)

    def Q(self, params: ArmParams, q: np.ndarray) -> np.ndarray:
        """Motion directions Q (2×1): ``dq = Q dq_ind`` keeps ``J_φ dq = 0``."""
        return self._Q_from(self.J_phi(params, q))

    def dQ(self, params: ArmParams, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Time derivative of :meth:`Q` (2×1)."""
        J, dJ = self.J_phi(params, q), self.dJ_phi(params, q, dq)
        d, i = self.dependent_joint, 1 - self.dependent_joint
        out = np.zeros((2, 1))
        out[d, 0] = -(dJ[i] * J[d] - J[i] * dJ[d]) / (J[d] * J[d])
        return out

    def _Q_from(self, J: np.ndarray) -> np.ndarray:
        d, i = self.dependent_joint, 1 - self.dependent_joint
        if abs(J[d]) < 1e-9:
            raise ValueError(
                f"dependent joint q{d + 1} is singular here (J_phi[{d}] = {J[d]:.3g}); "
                "choose the other dependent joint"
            )
        out = np.zeros((2, 1))
        out[i, 0] = 1.0
        out[d, 0] = -J[i] / J[d]
        return out

    @property
    def independent_joint(self) -> int:
        return 1 - self.dependent_joint


def pinv_T(J_phi: np.ndarray) -> np.ndarray:
    """``J_φ⁺ᵀ = J_φᵀ (J_φ J_φᵀ)⁻¹`` (2,) for one constraint: ``J_φ J_φ⁺ᵀ = 1``."""
    return J_phi / float(J_phi @ J_phi)


def pinv_T_dot(J_phi: np.ndarray, dJ_phi: np.ndarray) -> np.ndarray:
    """Time derivative of :func:`pinv_T`: ``dJᵀ/‖J‖² − 2 Jᵀ (J dJᵀ)/‖J‖⁴`` (SPEC §3.4)."""
    n2 = float(J_phi @ J_phi)
    return dJ_phi / n2 - 2.0 * J_phi * float(J_phi @ dJ_phi) / (n2 * n2)


@dataclass(frozen=True)
class PlaneConstraint(Constraint):
    """A straight line ``n·p = c`` in the motion plane (a wall or mirror seen edge-on).

    ``normal`` is the unit normal pointing from the robot into the surface;
    ``distance`` is ``c`` (m), so ``φ(p) = n·p − c``. The wall of the tasks is
    ``normal = (1, 0)``, ``distance = x_w``.
    """

    normal: tuple[float, float] = (1.0, 0.0)
    distance: float = 1.2

    def __post_init__(self) -> None:
        super().__post_init__()
        norm = math.hypot(*self.normal)
        if not math.isfinite(norm) or abs(norm - 1.0) > 1e-9:
            raise ValueError(f"PlaneConstraint.normal must be a unit vector, got {self.normal}")
        object.__setattr__(self, "_n", (float(self.normal[0]), float(self.normal[1])))  # the hot path's floats

    def value_at(self, x: float, z: float) -> float:
        n0, n1 = self._n
        return n0 * x + n1 * z - self.distance

    def surface_values(self, points: np.ndarray) -> np.ndarray:
        return points @ np.asarray(self.normal, dtype=float) - self.distance

    def normal_at(self, x: float, z: float) -> tuple[float, float]:
        return self._n

    def hessian_at(self, x: float, z: float) -> tuple[float, float, float, float]:
        return 0.0, 0.0, 0.0, 0.0


@dataclass(frozen=True)
class CircleConstraint(Constraint):
    """Circle of radius ``radius`` (m) centred on joint 1's axis, tool outside it.

    ``φ(p) = r − |p|``; the tool presses inward (seed 003, SPEC §2 and §6).
    """

    radius: float = 1.385

    def __post_init__(self) -> None:
        super().__post_init__()
        if not math.isfinite(self.radius) or self.radius <= 0:
            raise ValueError(f"CircleConstraint.radius must be > 0, got {self.radius}")

    def value_at(self, x: float, z: float) -> float:
        return self.radius - math.hypot(x, z)

    def surface_values(self, points: np.ndarray) -> np.ndarray:
        return self.radius - np.hypot(points[:, 0], points[:, 1])

    def normal_at(self, x: float, z: float) -> tuple[float, float]:
        rho = math.hypot(x, z)
        return -x / rho, -z / rho

    def hessian_at(self, x: float, z: float) -> tuple[float, float, float, float]:
        # −(I/ρ − p pᵀ/ρ³), entry by entry
        rho = math.hypot(x, z)
        r3 = rho**3
        off = -(0.0 / rho - x * z / r3)
        return -(1.0 / rho - x * x / r3), off, off, -(1.0 / rho - z * z / r3)
