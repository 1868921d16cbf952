"""Slotine–Li adaptive controller for any number of joints (seed 004, SPEC §3.2).

Joint space::

    dq_r = dq_d − Λ Δq,   ddq_r = ddq_d − Λ Δdq,   s = dq − dq_r
    u    = Y(q, dq, dq_r, ddq_r) θ̂ − K_D s,        dθ̂/dt = −Γ Yᵀ s

Without the sliding surface (``sliding: false``): Λ = 0 and ``u −= K_P Δq``.
Cartesian form (``space: cartesian``; a non-redundant arm, J square, away from
singularities): ``dq_r = J⁻¹ (dx_d − Λ Δx)``, ``ddq_r = J⁻¹ (ddx_d − Λ Δdx −
J̇ dq_r)`` (J̇ along the measured dq), position term ``−K_P J⁻¹ Δx``. Robust
term ``−k clip(s/Φ)`` with adaptation on the dead-zoned ``s − Φ clip(s/Φ)``.
θ̂ integrates by explicit Euler at ``context.dt`` after the torque. Γ has one
entry per θ entry (p) or one for all; gains of n entries or one.
:class:`baselines.slotine_li.SlotineLi` is the planar arm's plain-float form,
tested equal to this at 1e-12.
"""

from __future__ import annotations

import numpy as np

from baselines.base import BaseController, lazy_schema, register_ndof
from baselines.ndof.common import diagonal, initial_theta, robot_of


@register_ndof
class SlotineLi(BaseController):
    """Slotine–Li adaptive controller, joint or Cartesian form, n joints."""

    name = "slotine_li"
    Gains = lazy_schema("baselines.ndof.gains", "SlotineLiGainsN")

    def _reset(self, context) -> None:
        g = self.gains
        self.robot = robot = robot_of(context)
        n = robot.n
        self._lam = diagonal(g.Lambda, n, "slotine_li.Lambda") if g.sliding else np.zeros(n)
        self._kd = diagonal(g.K_D, n, "slotine_li.K_D")
        self._kp = np.zeros(n) if g.sliding else diagonal(g.K_P, n, "slotine_li.K_P")
        self._k = diagonal(g.k, n, "slotine_li.k")
        self._phi = diagonal(g.Phi, n, "slotine_li.Phi")
        self._robust = bool(np.any(self._k > 0))
        self._th = initial_theta(g, robot)
        self._gamma = diagonal(g.Gamma, len(self._th), "slotine_li.Gamma")
        self._adapt = g.adapt and bool(np.any(self._gamma > 0))
        self._cart = g.space == "cartesian"
        if self._cart and len(robot.tool_position(np.zeros(n))) != n:
            raise ValueError(f"slotine_li space 'cartesian' needs a non-redundant arm (as many joints as task "
                             f"coordinates); this arm has {n} joints")
        self._dt = float(context.dt)
        self._sig: dict[str, float] = {}

    def _references(self, q, dq, r) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``dq_r, ddq_r``, the position error the K_P term acts on, and Δx (Cartesian; else empty)."""
        lam = self._lam
        if not self._cart:
            e = q - r.q
            return r.dq - lam * e, r.ddq - lam * (dq - r.dq), e, np.zeros(0)
        robot = self.robot
        J = robot.tool_jacobian(q)
        if abs(np.linalg.det(J)) < 1e-9:
            raise ValueError(f"slotine_li (cartesian) at a kinematic singularity: q = {np.round(q, 4).tolist()}")
        ex = robot.tool_position(q) - r.x
        dex = J @ dq - r.dx
        vr = np.linalg.solve(J, r.dx - lam * ex)
        ar = np.linalg.solve(J, r.ddx - lam * dex - robot.tool_jacobian_dot(q, dq) @ vr)
        return vr, ar, np.linalg.solve(J, ex), ex

    def torque(self, measurement, reference) -> np.ndarray:
        q, dq = np.asarray(measurement.q), np.asarray(measurement.dq)
        vr, ar, ep, ex = self._references(q, dq, reference)
        s = dq - vr
        Y = self.robot.regressor(q, dq, vr, ar)
        u = Y @ self._th - self._kd * s - self._kp * ep  # seed 004 eq. (8)
        sa = s
        if self._robust:
            r = np.clip(s / self._phi, -1.0, 1.0)
            u = u - self._k * r
            sa = s - self._phi * r
        if self._adapt:
            self._th = self._th - self._dt * self._gamma * (Y.T @ sa)  # seed 004 eq. (9), explicit Euler
        self._sig = {"s": s, "delta_q": q - reference.q, "delta_dq": dq - reference.dq, "delta_x": ex}
        return u

    def signals(self) -> dict[str, float]:
        """Δq, Δdq, s per joint (``delta_q1`` …, ``s1`` …), Δx if Cartesian, and θ̂ after this step."""
        if not self._sig:
            return {}
        out: dict[str, float] = {}
        for key, values in self._sig.items():
            out.update({f"{key}{i + 1}": float(v) for i, v in enumerate(values)})
        out.update({f"{name}_hat": float(v) for name, v in zip(self.robot.theta_names, self._th)})
        return out

    @property
    def theta_hat(self) -> np.ndarray:
        """Current estimate θ̂ (p,)."""
        return self._th.copy()


__all__ = ["SlotineLi"]
