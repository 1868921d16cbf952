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

This module also holds the small helpers shared by the adaptive baselines
(``slotine_li``, ``parra_vega_free``, ...): the gain types of every ``Gains``
schema and the regressor of SPEC §1 written with plain floats, which for 2-DOF algebra is several
times faster than small numpy arrays (SPEC §6).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.base import BaseController, register
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.schema import Bool, StrictModel, real, vector

# ---------------------------------------------------------------------------
# gain types (the fields of every Gains schema of this package)
# ---------------------------------------------------------------------------
#: Largest gain of any kind accepted: far above every tuned value (computed torque's K_P is 60000).
MAX_GAIN = 1e7


def gain(unit: str = "", zero: bool = False) -> Any:
    """A finite scalar gain in ``(0, MAX_GAIN]`` (``[0, MAX_GAIN]`` with ``zero``)."""
    return real(0.0, MAX_GAIN, low_open=not zero, unit=unit)


def gain_vector(n: int = 2, unit: str = "", zero: bool = False) -> Any:
    """A diagonal gain: ``n`` entries in ``(0, MAX_GAIN]`` (``[0, ...]`` with ``zero``), or one for all."""
    return vector(n, 0.0, MAX_GAIN, low_open=not zero, unit=unit)


#: θ̂(0): ``None`` (start at the estimated model) or 7 finite base parameters (θ1..θ5, b1, b2).
InitialTheta = vector(7, -1e6, 1e6, broadcast=False, nullable=True)


def initial_estimate(gains: object, context: ControllerContext) -> list[float]:
    """θ̂(t0): ``gains.initial_theta`` when given (e.g. an identification run's estimate,
    seed 000 Remark 3), else the estimated model's ``context.model.theta()``."""
    given = getattr(gains, "initial_theta", None)
    return list(given) if given is not None else [float(x) for x in context.model.theta()]


# ---------------------------------------------------------------------------
# plain-float regressor (SPEC §1)
# ---------------------------------------------------------------------------
# Y(q, dq, v, a) (2×7), columns THETA_NAMES = (θ1..θ5, b1, b2):
#   row 1: [a1, a1+a2, c2(2a1+a2) − s2(dq2 v1 + (dq1+dq2) v2), g c1, g c12, v1, 0]
#   row 2: [0,  a1+a2, c2 a1 + s2 dq1 v1,                       0,    g c12, 0,  v2]
# Only four entries depend on (v, a) beyond v, a themselves: a1+a2, y13, y23,
# and the gravity entries g c1, g c12 depend on q only.


def y_entries(
    c2: float, s2: float, dq1: float, dq2: float, v1: float, v2: float, a1: float, a2: float
) -> tuple[float, float, float]:
    """The (v, a)-dependent entries ``(a1 + a2, y13, y23)`` of ``Y(q, dq, v, a)`` (SPEC §1)."""
    a12 = a1 + a2
    return (
        a12,
        c2 * (a1 + a12) - s2 * (dq2 * v1 + (dq1 + dq2) * v2),
        c2 * a1 + s2 * dq1 * v1,
    )


def y_theta(
    th: Sequence[float],
    gc1: float,
    gc12: float,
    c2: float,
    s2: float,
    dq1: float,
    dq2: float,
    v1: float,
    v2: float,
    a1: float,
    a2: float,
) -> tuple[float, float]:
    """``Y(q, dq, v, a) θ = H a + C(q, dq) v + G + B0 v`` (N m) with precomputed trig.

    ``gc1 = g cos q1`` and ``gc12 = g cos(q1 + q2)`` carry the gravity columns
    (pass 0 for both to drop them).
    """
    a12, y13, y23 = y_entries(c2, s2, dq1, dq2, v1, v2, a1, a2)
    return (
        th[0] * a1 + th[1] * a12 + th[2] * y13 + th[3] * gc1 + th[4] * gc12 + th[5] * v1,
        th[1] * a12 + th[2] * y23 + th[4] * gc12 + th[6] * v2,
    )


# ---------------------------------------------------------------------------
# controllers
# ---------------------------------------------------------------------------


class JointErrorController(BaseController):
    """A fixed-gain joint-space controller whose signals are its last errors.

    Subclasses store ``self._e = (Δq1, Δq2, Δdq1, Δdq2)`` in ``torque`` and set
    ``self._called``; ``_reset`` must clear both.
    """

    _called = False

    def signals(self) -> dict[str, float]:
        if not self._called:
            return {}
        e1, e2, de1, de2 = self._e
        return {"delta_q1": e1, "delta_q2": e2, "delta_dq1": de1, "delta_dq2": de2}


class PDGains(StrictModel):
    """Gains of :class:`PD`.

    ``K_P`` (N m/rad) and ``K_D`` (N m s/rad): diagonal, scalar or 2 entries.
    ``gravity_compensation`` adds ``Ĝ(q)`` of the estimated model.
    """

    K_P: gain_vector(unit="N m/rad")
    K_D: gain_vector(unit="N m s/rad")
    gravity_compensation: Bool


@register
class PD(JointErrorController):
    """Joint PD, optionally with gravity compensation (SPEC §3.1, seed 004 Example 1)."""

    name = "pd"
    Gains = PDGains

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
        q, dq, qd, dqd = measurement.q, measurement.dq, reference.q, reference.dq
        q1, q2 = float(q[0]), float(q[1])
        e1, e2 = q1 - float(qd[0]), q2 - float(qd[1])
        de1, de2 = float(dq[0]) - float(dqd[0]), float(dq[1]) - float(dqd[1])
        u1 = -self._kp1 * e1 - self._kd1 * de1  # SPEC §3.1
        u2 = -self._kp2 * e2 - self._kd2 * de2
        if self._g5 != 0.0 or self._g4 != 0.0:  # + Ĝ(q), SPEC §1
            gc12 = self._g5 * math.cos(q1 + q2)
            u1 += self._g4 * math.cos(q1) + gc12
            u2 += gc12
        self._e = (e1, e2, de1, de2)
        self._called = True
        return np.array((u1, u2))


class PDFFGains(StrictModel):
    """Gains of :class:`PDFeedForward`: ``K_P`` (N m/rad), ``K_D`` (N m s/rad), diagonal."""

    K_P: gain_vector(unit="N m/rad")
    K_D: gain_vector(unit="N m s/rad")


@register
class PDFeedForward(JointErrorController):
    """PD + full-dynamics feed-forward with the fixed estimated model (seed 004 eq. (3)).

    ``u = Ĥ(q) ddq_d + Ĉ(q, dq) dq_d + B̂0 dq_d + Ĝ(q) − K_P Δq − K_D Δdq``
    ``  = Y(q, dq, dq_d, ddq_d) θ̂ − K_P Δq − K_D Δdq`` (SPEC §3.1).
    """

    name = "pd_ff"
    Gains = PDFFGains

    def _reset(self, context: ControllerContext) -> None:
        g = self.gains
        self._kp1, self._kp2 = g.K_P
        self._kd1, self._kd2 = g.K_D
        self._th = tuple(float(x) for x in context.model.theta())
        self._g = float(context.model.g)
        self._e = (0.0, 0.0, 0.0, 0.0)
        self._called = False

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        q, dq = measurement.q, measurement.dq
        q1, q2, dq1, dq2 = float(q[0]), float(q[1]), float(dq[0]), float(dq[1])
        vd1, vd2 = float(reference.dq[0]), float(reference.dq[1])
        ad1, ad2 = float(reference.ddq[0]), float(reference.ddq[1])
        e1, e2 = q1 - float(reference.q[0]), q2 - float(reference.q[1])
        de1, de2 = dq1 - vd1, dq2 - vd2
        g = self._g
        ff1, ff2 = y_theta(  # Y(q, dq, dq_d, ddq_d) θ̂, SPEC §3.1
            self._th, g * math.cos(q1), g * math.cos(q1 + q2), math.cos(q2), math.sin(q2),
            dq1, dq2, vd1, vd2, ad1, ad2,
        )
        self._e = (e1, e2, de1, de2)
        self._called = True
        return np.array(
            (ff1 - self._kp1 * e1 - self._kd1 * de1, ff2 - self._kp2 * e2 - self._kd2 * de2)
        )


class ComputedTorqueGains(StrictModel):
    """Gains of :class:`ComputedTorque`, diagonal, scalar or 2 entries.

    ``K_P`` (1/s²) and ``K_V`` (1/s) shape the error dynamics
    ``Δddq + K_V Δdq + K_P Δq = 0`` of the exact model, i.e. they are
    accelerations per error, not torques.
    """

    K_P: gain_vector(unit="1/s^2")
    K_V: gain_vector(unit="1/s")


@register
class ComputedTorque(JointErrorController):
    """Computed torque with the fixed estimated model (SPEC §3.1, seed 000 §6).

    ``u = Ĥ(q) (ddq_d − K_V Δdq − K_P Δq) + Ĉ(q, dq) dq + B̂0 dq + Ĝ(q)``
    ``  = Y(q, dq, dq, ddq_d − K_V Δdq − K_P Δq) θ̂``.
    """

    name = "computed_torque"
    Gains = ComputedTorqueGains

    def _reset(self, context: ControllerContext) -> None:
        g = self.gains
        self._kp1, self._kp2 = g.K_P
        self._kv1, self._kv2 = g.K_V
        self._th = tuple(float(x) for x in context.model.theta())
        self._g = float(context.model.g)
        self._e = (0.0, 0.0, 0.0, 0.0)
        self._called = False

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        q, dq = measurement.q, measurement.dq
        q1, q2, dq1, dq2 = float(q[0]), float(q[1]), float(dq[0]), float(dq[1])
        e1, e2 = q1 - float(reference.q[0]), q2 - float(reference.q[1])
        de1, de2 = dq1 - float(reference.dq[0]), dq2 - float(reference.dq[1])
        a1 = float(reference.ddq[0]) - self._kv1 * de1 - self._kp1 * e1  # seed 000 §6
        a2 = float(reference.ddq[1]) - self._kv2 * de2 - self._kp2 * e2
        g = self._g
        u1, u2 = y_theta(  # Y(q, dq, dq, a) θ̂, SPEC §3.1
            self._th, g * math.cos(q1), g * math.cos(q1 + q2), math.cos(q2), math.sin(q2),
            dq1, dq2, dq1, dq2, a1, a2,
        )
        self._e = (e1, e2, de1, de2)
        self._called = True
        return np.array((u1, u2))
