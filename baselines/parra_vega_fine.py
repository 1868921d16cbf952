"""Adaptive fine-motion controller with constraint stabilisation (seed 000, SPEC §3.5).

The tool must move on a *growth surface* ``φ'(p) = φ(p) + δ = 0`` lying δ in
front of the real surface (a mirror) without touching it. The constraint is
virtual: nothing pushes back, so the controller itself keeps ``φ' = 0`` with
a multiplier ``λ_c`` computed from its estimated model. ``context.constraint``
is that growth surface (its ``offset`` is δ); ``constraint.phi`` includes δ.

Joint space (rad, rad/s, N m), independent joint ``i =
constraint.independent_joint``, ``Δq_i = q_i − q_d,i``::

    dq_r  = Q (dq_d,i − α Δq_i),   ddq_r = dQ (dq_d,i − α Δq_i) + Q (ddq_d,i − α Δdq_i)
    S     = dq − dq_r                                   (seed 000 eqs. 16–17)
    u₀    = Y_r θ̂ − K_s S,      Y_r = Y(q, dq, dq_r, ddq_r)
    λ_c   = [u_cs − dJ_φ dq − J_φ Ĥ⁻¹ (u₀ − Ĉ dq − B̂0 dq − Ĝ)] / (J_φ Ĥ⁻¹ J_φᵀ)
    u     = u₀ + J_φᵀ λ_c                               (eq. 18, SPEC sign)
    dθ̂/dt = −Γ Y_rᵀ S                                   (eq. 19)

``S = dq − dq_r`` (not ``Q(…)``) because a virtual constraint does not enforce
``J_φ dq = 0`` (SPEC §3.5). ``λ_c`` (N, per unit gradient) makes the
*model's* normal acceleration follow ``d²φ'/dt² = u_cs`` (seed 000 Remark 2,
solved with the current θ̂ and counted once in ``u``):

* ``stabilizer="baumgarte"`` (eq. 27): ``u_cs = −(a + b) dφ' − a b φ'``.
* ``stabilizer="sliding"`` (eq. 29): ``S_cs = dφ' + γ φ'``,
  ``u_cs = −γ dφ' − ρ sat(S_cs)``, ``sat(s) = s/(|s| + boundary)``.

Integrators (θ̂) advance by explicit Euler after the torque; the measured
force is not used (a fine-motion task has no contact).
"""

from __future__ import annotations

import math

import numpy as np

from baselines.base import THETA_HAT_KEYS, lazy_schema, register
from baselines.common import ConstrainedAdaptiveController, sat
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model.planar import (
    constraint_geometry,
    regressor_entries,
    regressor_times,
    regressor_transpose_times,
)
from constrained_envs.robots.planar import mass_matrix_entries

STABILIZERS = ("baumgarte", "sliding")


@register
class ParraVegaFine(ConstrainedAdaptiveController):
    """Fine-motion adaptive controller on a growth surface (seed 000, SPEC §3.5).

    Needs a constraint (``ValueError`` at reset otherwise). θ̂ starts at the
    estimated model's ``context.model.theta()``,
    or ``initial_theta`` when given.
    """

    name = "parra_vega_fine"
    Gains = lazy_schema("baselines.gains", "ParraVegaFineGains")

    def _reset(self, context: ControllerContext) -> None:
        self._reset_common(context)
        self._sliding = self.gains.stabilizer == "sliding"
        self._last: tuple[float, ...] | None = None

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        g = self.gains
        m, r = measurement, reference
        q1, q2, dq1, dq2 = m.q1, m.q2, m.dq1, m.dq2

        # growth-surface geometry (SPEC §2), φ' includes the offset δ
        phi, J1, J2, dJ1, dJ2, Q1, Q2, dQ1, dQ2 = constraint_geometry(self._surface, self._l1, self._l2,
                                                                      q1, q2, dq1, dq2)
        dphi = J1 * dq1 + J2 * dq2
        dJdq = dJ1 * dq1 + dJ2 * dq2

        # nominal reference on the growth surface (seed 000 eq. 16)
        qi, dqi, qdi, dqdi, ddqdi = (q1, dq1, r.q1, r.dq1, r.ddq1) if self._i == 0 else (q2, dq2, r.q2, r.dq2, r.ddq2)
        e = qi - qdi
        de = dqi - dqdi
        v = dqdi - g.alpha * e
        acc = ddqdi - g.alpha * de
        vr1, vr2 = Q1 * v, Q2 * v
        ar1, ar2 = dQ1 * v + Q1 * acc, dQ2 * v + Q2 * acc
        S1, S2 = dq1 - vr1, dq2 - vr2

        # u₀ = Y_r θ̂ − K_s S
        th = self._th
        c2, s2 = math.cos(q2), math.sin(q2)
        gc1, gc12 = self._g * math.cos(q1), self._g * math.cos(q1 + q2)
        yr = regressor_entries(c2, s2, dq1, dq2, vr1, vr2, ar1, ar2)
        y1, y2 = regressor_times(yr, gc1, gc12, vr1, vr2, ar1, th)
        ks1, ks2 = g.K_s
        u01, u02 = y1 - ks1 * S1, y2 - ks2 * S2

        # constraint stabilisation, seed 000 eqs. (27), (29)
        if self._sliding:
            Scs = dphi + g.gamma * phi
            ucs = -g.gamma * dphi - g.rho * sat(Scs, g.boundary)
        else:
            Scs = math.nan
            ucs = -(g.a + g.b) * dphi - g.a * g.b * phi

        # λ_c with the estimated model (SPEC §3.5): Ĥ and b̂ = Ĉ dq + B̂0 dq + Ĝ from θ̂
        h11, h12, h22 = mass_matrix_entries(th, c2)
        det = h11 * h22 - h12 * h12
        x1, x2 = (h22 * J1 - h12 * J2) / det, (h11 * J2 - h12 * J1) / det  # Ĥ⁻¹ J_φᵀ
        yb = regressor_entries(c2, s2, dq1, dq2, dq1, dq2, 0.0, 0.0)
        b1, b2 = regressor_times(yb, gc1, gc12, dq1, dq2, 0.0, th)
        lam_c = (ucs - dJdq - (x1 * (u01 - b1) + x2 * (u02 - b2))) / (J1 * x1 + J2 * x2)
        u1, u2 = u01 + J1 * lam_c, u02 + J2 * lam_c

        # gradient estimator, seed 000 eq. (19), explicit Euler
        grad = regressor_transpose_times(yr, gc1, gc12, vr1, vr2, ar1, S1, S2)
        dt, Gam = self._dt, g.Gamma
        self._th = [a - dt * G * y for a, G, y in zip(th, Gam, grad)]
        self._last = (e, S1, S2, phi, dphi, Scs, ucs, lam_c, *th)
        return np.array((u1, u2))

    def signals(self) -> dict[str, float]:
        """Signals of the last call: Δq_i (rad), S (rad/s), φ' (m), dφ' (m/s),
        S_cs (m/s, NaN for Baumgarte), u_cs (m/s²), λ_c (N), θ̂."""
        if self._last is None:
            return {}
        e, S1, S2, phi, dphi, Scs, ucs, lam_c, *th = self._last
        out = {
            "delta_q_ind": e,
            "S1": S1,
            "S2": S2,
            "phi_growth": phi,
            "dphi_growth": dphi,
            "S_cs": Scs,
            "u_cs": ucs,
            "lambda_c": lam_c,
        }
        out.update(zip(THETA_HAT_KEYS, th, strict=True))
        return out
