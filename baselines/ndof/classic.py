"""PD, PD + feed-forward and computed torque for any number of joints (SPEC §3.1).

* ``pd``: ``u = −K_P Δq − K_D Δdq (+ ĝ(q))``.
* ``pd_ff``: ``u = Y(q, dq, dq_d, ddq_d) θ̂ − K_P Δq − K_D Δdq`` (seed 004 eq. 3, Coriolis at the
  measured velocity).
* ``computed_torque``: ``u = Y(q, dq, dq, ddq_d − K_V Δdq − K_P Δq) θ̂`` (seed 000 §6).

θ̂ is the context's estimated arm, fixed. Joint space (rad, N m), ``Δq = q − q_d``;
torques unclipped (the env applies the limit). The planar arm's plain-float
versions (:mod:`baselines.classic`) are tested equal to these at 1e-12.
"""

from __future__ import annotations

import numpy as np

from baselines.base import BaseController, lazy_schema, register_ndof
from baselines.ndof.common import diagonal, robot_of


class JointErrors(BaseController):
    """A fixed-model joint-space controller: its signals are the last joint errors ``delta_q<i>``,
    ``delta_dq<i>``; ``_reset_model`` keeps the estimated arm and θ̂."""

    _e: tuple[np.ndarray, np.ndarray] | None = None

    def _reset_model(self, context) -> None:
        self.robot = robot_of(context)
        self._theta = self.robot.theta()
        self._e = None

    def _errors(self, m, r) -> tuple[np.ndarray, np.ndarray]:
        e, de = np.asarray(m.q) - r.q, np.asarray(m.dq) - r.dq
        self._e = (e, de)
        return e, de

    def signals(self) -> dict[str, float]:
        if self._e is None:
            return {}
        e, de = self._e
        out = {f"delta_q{i + 1}": float(v) for i, v in enumerate(e)}
        out.update({f"delta_dq{i + 1}": float(v) for i, v in enumerate(de)})
        return out


@register_ndof
class PD(JointErrors):
    """Joint PD, optionally with the estimated gravity ĝ(q)."""

    name = "pd"
    Gains = lazy_schema("baselines.ndof.gains", "PDGainsN")

    def _reset(self, context) -> None:
        self._reset_model(context)
        n = self.robot.n
        self._kp, self._kd = diagonal(self.gains.K_P, n, "pd.K_P"), diagonal(self.gains.K_D, n, "pd.K_D")

    def torque(self, measurement, reference) -> np.ndarray:
        e, de = self._errors(measurement, reference)
        u = -self._kp * e - self._kd * de
        if self.gains.gravity_compensation:
            u = u + self.robot.gravity(measurement.q)
        return u


@register_ndof
class PDFeedForward(JointErrors):
    """PD + full-dynamics feed-forward with the fixed estimated arm (seed 004 eq. 3)."""

    name = "pd_ff"
    Gains = lazy_schema("baselines.ndof.gains", "PDFFGainsN")

    def _reset(self, context) -> None:
        self._reset_model(context)
        n = self.robot.n
        self._kp, self._kd = diagonal(self.gains.K_P, n, "pd_ff.K_P"), diagonal(self.gains.K_D, n, "pd_ff.K_D")

    def torque(self, measurement, reference) -> np.ndarray:
        e, de = self._errors(measurement, reference)
        q, dq = np.asarray(measurement.q), np.asarray(measurement.dq)
        ff = self.robot.regressor(q, dq, reference.dq, reference.ddq) @ self._theta
        return ff - self._kp * e - self._kd * de


@register_ndof
class ComputedTorque(JointErrors):
    """Computed torque with the fixed estimated arm: ``Δddq + K_V Δdq + K_P Δq = 0`` for an exact model."""

    name = "computed_torque"
    Gains = lazy_schema("baselines.ndof.gains", "ComputedTorqueGainsN")

    def _reset(self, context) -> None:
        self._reset_model(context)
        n = self.robot.n
        self._kp = diagonal(self.gains.K_P, n, "computed_torque.K_P")
        self._kv = diagonal(self.gains.K_V, n, "computed_torque.K_V")

    def torque(self, measurement, reference) -> np.ndarray:
        e, de = self._errors(measurement, reference)
        q, dq = np.asarray(measurement.q), np.asarray(measurement.dq)
        a = reference.ddq - self._kv * de - self._kp * e
        return self.robot.regressor(q, dq, dq, a) @ self._theta


__all__ = ["PD", "ComputedTorque", "PDFeedForward"]
