"""Su & Stepanenko adaptive variable structure control (seed 003, SPEC §3.6).

Reduced dynamics (seed 003 §II): ``q¹`` the independent joint(s) ``i =
constraint.independent_joint``, ``dq = L dq¹`` with ``L = Q`` of the context's
constraint (for the circle ``L = [1, 0]ᵀ``, q2 constant). No regressor and
no model parameters: only the constraint geometry and three adaptive gains.
Joint space (rad, rad/s), forces in N, torques in N m::

    e_m   = q¹ − q¹_d,   s1 = de_m + Λ e_m,   dq¹_r = dq¹_d − Λ e_m,
    ddq¹_r = ddq¹_d − Λ de_m                                   (eqs. 15, 17)
    u     = −K_d L s1 − (L s1 / (|s1| + ε)) (ρ̂1 |ddq¹_r| + ρ̂2 |dq¹| |dq¹_r| + ρ̂3)
            + J_φᵀ λ_c                                         (eqs. 16, 29)
    λ_c   = λ_d − K_λ (λ − λ_d)                                (eq. 18)
    dρ̂1/dt = η1 |s1| |ddq¹_r|,  dρ̂2/dt = η2 |s1| |dq¹| |dq¹_r|,  dρ̂3/dt = η3 |s1|   (eqs. 19–21)

with ``λ = measurement.normal_force`` and ``λ_d = reference.f_d`` normal forces
in N. Sign (SPEC §2, §3.6): the seed's ``−J_ψᵀ λ_c`` with ``ψ = x² + y² − r²``
equals ``+J_φᵀ (2r λ_c)`` for the unit-gradient ``φ = r − |p|``, so the force
term is ``+J_φᵀ λ_c``, pushing into the surface. The paper's sgn is smoothed
by the boundary layer ε (eq. 29, ``s/(|s| + ε)``). ρ̂ advances by explicit
Euler after the torque; the torque is affine in the measured force.
Steady force error is bounded, shrinking as ``(K_λ + 1)⁻¹`` (Theorem 1); with
a force one step old the loop is ``f_k ≈ −K_λ f_{k−1} + …``: keep K_λ < 1.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from baselines.base import BaseController, lazy_schema, register
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model.planar import constraint_geometry


@register
class SuStepanenko(BaseController):
    """Adaptive variable structure force/position control on reduced coordinates (seed 003).

    Needs a constraint with one independent joint (``ValueError`` at reset otherwise).
    """

    name = "su_stepanenko"
    Gains = lazy_schema("baselines.gains", "SuStepanenkoGains")
    needs_constraint = True
    #: +1: force term ``+J_φᵀ λ_c`` (SPEC §3.6). −1 reproduces the seed's printed
    #: sign in this convention, which pulls the tool off the surface (for tests).
    force_sign: ClassVar[float] = 1.0

    def _reset(self, context: ControllerContext) -> None:
        self._l1, self._l2 = float(context.model.l1), float(context.model.l2)
        self._surface = context.constraint
        self._i = context.constraint.independent_joint
        self._dt = float(context.dt)
        self._rho = list(self.gains.rho0)  # ρ̂(t0)
        self._last: tuple[float, ...] | None = None

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        g = self.gains
        lam_gain = g.Lambda
        m, r = measurement, reference
        # reduced-dynamics L = Q and J_φ (SPEC §2)
        _, J1, J2, _, _, La, Lb, _, _ = constraint_geometry(self._surface, self._l1, self._l2,
                                                            m.q1, m.q2, m.dq1, m.dq2)
        qi, dq_ind, qdi, dqdi, ddqdi = (m.q1, m.dq1, r.q1, r.dq1, r.ddq1) if self._i == 0 \
            else (m.q2, m.dq2, r.q2, r.dq2, r.ddq2)

        e = qi - qdi  # eq. (15)
        de = dq_ind - dqdi
        s1 = de + lam_gain * e
        v_r = dqdi - lam_gain * e  # eq. (17)
        a_r = ddqdi - lam_gain * de

        r1, r2, r3 = self._rho
        abs_s1, abs_ar, abs_v = abs(s1), abs(a_r), abs(dq_ind) * abs(v_r)
        robust = (r1 * abs_ar + r2 * abs_v + r3) / (abs_s1 + g.epsilon)  # eqs. (16), (29)
        f_d = r.f_d
        dlam = m.normal_force - f_d
        lam_c = f_d - g.K_lambda * dlam  # eq. (18)
        kd1, kd2 = g.K_d
        L1, L2 = La * s1, Lb * s1
        fs = self.force_sign * lam_c
        u1 = -kd1 * L1 - L1 * robust + J1 * fs
        u2 = -kd2 * L2 - L2 * robust + J2 * fs

        # adaptation, eqs. (19)-(21), explicit Euler
        dt = self._dt
        eta1, eta2, eta3 = g.eta
        self._rho = [r1 + dt * eta1 * abs_s1 * abs_ar, r2 + dt * eta2 * abs_s1 * abs_v,
                     r3 + dt * eta3 * abs_s1]
        self._last = (e, de, s1, dlam, lam_c, r1, r2, r3)
        return np.array((u1, u2))

    def signals(self) -> dict[str, float]:
        """Signals of the last call: e_m (rad), de_m (rad/s), s1 (rad/s), λ − λ_d and λ_c (N), ρ̂."""
        if self._last is None:
            return {}
        e, de, s1, dlam, lam_c, r1, r2, r3 = self._last
        return {
            "e_m": e,
            "de_m": de,
            "s1": s1,
            "force_error": dlam,
            "lambda_c": lam_c,
            "rho1_hat": r1,
            "rho2_hat": r2,
            "rho3_hat": r3,
        }

