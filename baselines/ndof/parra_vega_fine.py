"""Adaptive fine-motion control with constraint stabilisation for any number of joints (seed 000, SPEC §3.5).

The law of :mod:`baselines.parra_vega_fine` (its docstring states it in full) on the growth
surface ``φ' = φ + δ`` of the context's constraint, with the n − 1 independent joints::

    dq_r = Q (dq_d,ind − α Δq_ind),   ddq_r = dQ (…) + Q (ddq_d,ind − α Δdq_ind),   S = dq − dq_r
    u₀   = Y_r θ̂ − K_s S,   u = u₀ + J_φᵀ λ_c,   dθ̂/dt = −Γ Y_rᵀ S
    λ_c  = [u_cs − J̇_φ dq − J_φ Ĥ⁻¹ (u₀ − b̂)] / (J_φ Ĥ⁻¹ J_φᵀ),   b̂ = Y(q, dq, dq, 0) θ̂

with Ĥ the inertia matrix of the current θ̂ and ``u_cs`` Baumgarte's or the sliding-mode
stabiliser. The planar plain-float form is tested equal to this at 1e-12.
"""

from __future__ import annotations

import math

import numpy as np

from baselines.base import BaseController, lazy_schema, register_ndof
from baselines.ndof.common import (
    constraint_of,
    diagonal,
    initial_theta,
    robot_of,
)


@register_ndof
class ParraVegaFine(BaseController):
    """Fine-motion adaptive controller on a growth surface, n joints (needs a constraint)."""

    name = "parra_vega_fine"
    Gains = lazy_schema("baselines.ndof.gains", "ParraVegaFineGainsN")
    needs_constraint = True

    def _reset(self, context) -> None:
        g = self.gains
        self.robot = robot = robot_of(context)
        self.constraint = constraint_of(context)
        n = robot.n
        self._ind = self.constraint.independent_joints(n)
        self._ks = diagonal(g.K_s, n, "parra_vega_fine.K_s")
        self._th = initial_theta(g, robot)
        self._gam = diagonal(g.Gamma, len(self._th), "parra_vega_fine.Gamma")
        self._dt = float(context.dt)
        self._dt_gam = self._dt * self._gam  # dt Γ (the gradient step's factor)
        self._sig: tuple = ()

    def _stabiliser(self, phi: float, dphi: float) -> tuple[float, float]:
        """``(S_cs, u_cs)`` of eq. (29) (sliding) or eq. (27) (Baumgarte; S_cs NaN)."""
        g = self.gains
        if g.stabilizer == "sliding":
            Scs = dphi + g.gamma * phi
            return Scs, -g.gamma * dphi - g.rho * Scs / (abs(Scs) + g.boundary)
        return math.nan, -(g.a + g.b) * dphi - g.a * g.b * phi

    def torque(self, measurement, reference) -> np.ndarray:
        g, r, c, robot = self.gains, reference, self.constraint, self.robot
        q, dq = np.asarray(measurement.q), np.asarray(measurement.dq)
        phi, J, dJ = c.motion(robot, q, dq)  # growth surface (SPEC §2), φ' includes δ
        dJdq = float(dJ @ dq)
        dphi = float(J @ dq)
        ind = self._ind
        e, de = (q - r.q)[ind], (dq - r.dq)[ind]
        v = r.dq[ind] - g.alpha * e  # seed 000 eq. (16)
        vr, ar = c.Q_terms(J, dJ, v, r.ddq[ind] - g.alpha * de)
        S = dq - vr
        th = self._th
        Yr = robot.regressor(q, dq, vr, ar)
        u0 = Yr @ th - self._ks * S
        Scs, ucs = self._stabiliser(phi, dphi)
        Minv, b = robot.inverse_mass_and_bias_at(q, dq, th)  # Ĥ⁻¹ and Ĉ dq + B̂ dq + ĝ of θ̂
        x = Minv @ J  # Ĥ⁻¹ J_φᵀ
        lam_c = (ucs - dJdq - float(x @ (u0 - b))) / float(J @ x)
        self._th = th - self._dt_gam * (Yr.T @ S)  # seed 000 eq. (19)
        self._sig = (e, S, phi, dphi, Scs, ucs, lam_c)
        return u0 + lam_c * J

    def signals(self) -> dict[str, float]:
        """Δq_ind, S, φ', dφ', S_cs, u_cs, λ_c (suffixed 1, 2, …) and θ̂ after this step."""
        if not self._sig:
            return {}
        out: dict[str, float] = {}
        for key, values in zip(("delta_q_ind", "S", "phi_growth", "dphi_growth", "S_cs", "u_cs", "lambda_c"),
                               self._sig):
            out.update({f"{key}{i + 1}": float(v) for i, v in enumerate(np.atleast_1d(values))})
        out.update({f"{name}_hat": float(v) for name, v in zip(self.robot.theta_names, self._th)})
        return out


__all__ = ["ParraVegaFine"]
