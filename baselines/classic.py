"""Non-adaptive comparison controllers of seeds 000 and 004 (SPEC §3.1).

* ``pd``: ``u = −K_P Δq − K_D Δdq (+ Ĝ(q))``.
* ``pd_ff``: PD + full-dynamics feed-forward, Coriolis at the measured velocity
  (seed 004 eq. (3) with fixed θ̂): ``u = Y(q, dq, dq_d, ddq_d) θ̂ − K_P Δq − K_D Δdq``.
* ``computed_torque``: ``u = Y(q, dq, dq, ddq_d − K_V Δdq − K_P Δq) θ̂`` (seed 000
  §6 places the poles at −240, −250: ``K_P = 60000``, ``K_V = 490``).

``θ̂ = context.model.theta()`` is the controller's *estimated* model (SPEC §3),
fixed over the episode. Joint space, angles in rad, torques in N m;
``Δq = q − q_d``. Every baseline of this package returns its torque unclipped:
the environment applies ``context.torque_limit``.
"""

from __future__ import annotations

import math

import numpy as np

from baselines.base import BaseController, lazy_schema, register
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model.planar import regressor_entries, regressor_times


class JointErrorController(BaseController):
    """A fixed-gain joint-space controller whose signals are its last errors.

    Subclasses store ``self._e = (Δq1, Δq2, Δdq1, Δdq2)`` in ``torque`` and set
    ``self._called``; ``_reset`` must clear both (:meth:`_reset_gains` does).
    """

    _called = False

    def _reset_gains(self, context: ControllerContext, position: tuple[float, float],
                     rate: tuple[float, float]) -> None:
        """Keep the position and rate gains, θ̂ and gravity of the estimated model; clear the errors."""
        self._kp1, self._kp2 = position
        self._k1, self._k2 = rate
        self._th = tuple(float(x) for x in context.model.theta())
        self._g = float(context.model.g)
        self._e = (0.0, 0.0, 0.0, 0.0)
        self._called = False

    def signals(self) -> dict[str, float]:
        if not self._called:
            return {}
        e1, e2, de1, de2 = self._e
        return {"delta_q1": e1, "delta_q2": e2, "delta_dq1": de1, "delta_dq2": de2}


@register
class PD(JointErrorController):
    """Joint PD, optionally with gravity compensation (SPEC §3.1, seed 004 Example 1)."""

    name = "pd"
    Gains = lazy_schema("baselines.gains", "PDGains")

    def _reset(self, context: ControllerContext) -> None:
        g = self.gains
        self._kp1, self._kp2 = g.K_P
        self._kd1, self._kd2 = g.K_D
        th = context.model.theta()
        grav = context.model.g if g.gravity_compensation else 0.0
        self._g4, self._g5 = grav * float(th[3]), grav * float(th[4])
        self._e = (0.0, 0.0, 0.0, 0.0)
        self._called = False

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        m, r = measurement, reference
        q1, q2 = m.q1, m.q2
        e1, e2 = q1 - r.q1, q2 - r.q2
        de1, de2 = m.dq1 - r.dq1, m.dq2 - r.dq2
        u1 = -self._kp1 * e1 - self._kd1 * de1  # SPEC §3.1
        u2 = -self._kp2 * e2 - self._kd2 * de2
        if self._g5 != 0.0 or self._g4 != 0.0:  # + Ĝ(q), SPEC §1
            gc12 = self._g5 * math.cos(q1 + q2)
            u1 += self._g4 * math.cos(q1) + gc12
            u2 += gc12
        self._e = (e1, e2, de1, de2)
        self._called = True
        return np.array((u1, u2))


@register
class PDFeedForward(JointErrorController):
    """PD + full-dynamics feed-forward with the fixed estimated model (seed 004 eq. (3)).

    ``u = Ĥ(q) ddq_d + Ĉ(q, dq) dq_d + B̂0 dq_d + Ĝ(q) − K_P Δq − K_D Δdq``
    ``  = Y(q, dq, dq_d, ddq_d) θ̂ − K_P Δq − K_D Δdq`` (SPEC §3.1).
    """

    name = "pd_ff"
    Gains = lazy_schema("baselines.gains", "PDFFGains")

    def _reset(self, context: ControllerContext) -> None:
        self._reset_gains(context, self.gains.K_P, self.gains.K_D)

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        m, r = measurement, reference
        q1, q2, dq1, dq2 = m.q1, m.q2, m.dq1, m.dq2
        vd1, vd2, ad1, ad2 = r.dq1, r.dq2, r.ddq1, r.ddq2
        e1, e2 = q1 - r.q1, q2 - r.q2
        de1, de2 = dq1 - vd1, dq2 - vd2
        g = self._g
        y = regressor_entries(math.cos(q2), math.sin(q2), dq1, dq2, vd1, vd2, ad1, ad2)
        ff1, ff2 = regressor_times(y, g * math.cos(q1), g * math.cos(q1 + q2), vd1, vd2, ad1, self._th)  # SPEC §3.1
        self._e = (e1, e2, de1, de2)
        self._called = True
        return np.array(
            (ff1 - self._kp1 * e1 - self._k1 * de1, ff2 - self._kp2 * e2 - self._k2 * de2)
        )


@register
class ComputedTorque(JointErrorController):
    """Computed torque with the fixed estimated model (SPEC §3.1, seed 000 §6).

    ``u = Ĥ(q) (ddq_d − K_V Δdq − K_P Δq) + Ĉ(q, dq) dq + B̂0 dq + Ĝ(q)``
    ``  = Y(q, dq, dq, ddq_d − K_V Δdq − K_P Δq) θ̂``.
    """

    name = "computed_torque"
    Gains = lazy_schema("baselines.gains", "ComputedTorqueGains")

    def _reset(self, context: ControllerContext) -> None:
        self._reset_gains(context, self.gains.K_P, self.gains.K_V)

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        m, r = measurement, reference
        q1, q2, dq1, dq2 = m.q1, m.q2, m.dq1, m.dq2
        e1, e2 = q1 - r.q1, q2 - r.q2
        de1, de2 = dq1 - r.dq1, dq2 - r.dq2
        a1 = r.ddq1 - self._k1 * de1 - self._kp1 * e1  # seed 000 §6
        a2 = r.ddq2 - self._k2 * de2 - self._kp2 * e2
        g = self._g
        y = regressor_entries(math.cos(q2), math.sin(q2), dq1, dq2, dq1, dq2, a1, a2)
        u1, u2 = regressor_times(y, g * math.cos(q1), g * math.cos(q1 + q2), dq1, dq2, a1, self._th)  # SPEC §3.1
        self._e = (e1, e2, de1, de2)
        self._called = True
        return np.array((u1, u2))
