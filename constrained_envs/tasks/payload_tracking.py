"""PayloadTracking — seed 004 §4: a horizontal arm carrying a large unknown load (SPEC §4.4).

No gravity in the motion plane. True arm: l1 = l2 = 1 m, link 1 known
(m1 = 0.9 kg, lc1 = 0.5 m, I1 = 0.075 kg m²), link 2 with its load
(m2 = 3.0 kg, lc2 = 1.0 m, I2 = 0.4 kg m²); the controllers' estimate
(m2 = 1.9 kg, lc2 = 0.895 m, I2 = 0.378 kg m²) reproduces the paper's base
parameters (6.7, 3.4, 3.0) true and (4.1, 1.9, 1.7) estimated (SPEC §4.4).

``reference`` selects the paper's example:
- ``point_to_point`` (Examples 1–2): fifth-order joint motion from ``q_start``
  to ``q_goal`` (deg) in ``move_time`` s, then hold (the paper does not give
  the profile; SPEC §4.4 takes 1 s);
- ``sum_of_sines`` (Example 3): a persistently exciting
  ``q_d,i = Σ_k a_ik sin(ω_ik t)`` (our choice of amplitudes and frequencies,
  below; the paper does not print them) around ``q_goal``;
- ``line`` (Example 4): the tool moves on a straight line from ``line_start``
  to ``line_goal`` (m) with a fifth-order time law in ``move_time`` s (the
  paper's A and B are only drawn; ours avoid the singular straight arm).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from pydantic import model_validator

from constrained_envs.schema import choice, pair, real
from constrained_envs.tasks.base import ReferenceTable, Task, smooth_step_profile
from constrained_envs.tasks.config import MAX_DURATION, TaskConfig

REFERENCES = ("point_to_point", "sum_of_sines", "line")
#: Sum-of-sines reference (our choice): per joint, amplitudes (rad) and frequencies (rad/s).
SINE_AMPLITUDES = ((0.6, 0.3, 0.2), (0.6, 0.3, 0.2))
SINE_FREQUENCIES = ((1.1, 2.9, 4.7), (1.7, 3.7, 5.3))


class PayloadTrackingConfig(TaskConfig):
    """Reference choice and its points (deg for joints, m for the line), move time (s)."""

    reference: choice(*REFERENCES)
    q_start_deg: pair(-360.0, 360.0, unit="deg")
    q_goal_deg: pair(-360.0, 360.0, unit="deg")
    move_time: real(0.0, MAX_DURATION, low_open=True, unit="s")
    line_start: pair(-10.0, 10.0, unit="m")
    line_goal: pair(-10.0, 10.0, unit="m")

    @model_validator(mode="after")
    def _moves_within_duration(self) -> PayloadTrackingConfig:
        if self.move_time > self.duration:
            raise ValueError(f"move_time must be <= duration ({self.duration} s), got {self.move_time}")
        return self


class PayloadTrackingTask(Task):
    """Joint or Cartesian tracking with a heavy, badly known load; no surface."""

    name = "PayloadTracking"
    Config = PayloadTrackingConfig
    reference_fields = ("reference", "q_start_deg", "q_goal_deg", "move_time", "line_start", "line_goal",
                        "duration", "arm.l1", "arm.l2")
    start_fields = reference_fields
    contact_desired = False

    @property
    def check_singularity(self) -> bool:  # the joint motions start on the straight arm
        return self.config.reference == "line"

    @cached_property
    def surface(self) -> None:
        return None

    def reference_table(self, t: np.ndarray) -> ReferenceTable:
        c = self.config
        zero = np.zeros_like(t)
        if c.reference == "line":
            a, b = np.asarray(c.line_start, dtype=float), np.asarray(c.line_goal, dtype=float)
            s, ds, dds = smooth_step_profile(t, c.move_time)
            x = a + np.outer(s, b - a)
            return self.joint_space_table(t, x, np.outer(ds, b - a), np.outer(dds, b - a), zero, 1)  # elbow up (q2 > 0)
        q0, q1 = np.radians(c.q_start_deg), np.radians(c.q_goal_deg)
        if c.reference == "point_to_point":
            s, ds, dds = smooth_step_profile(t, c.move_time)
            q, dq, ddq = q0 + np.outer(s, q1 - q0), np.outer(ds, q1 - q0), np.outer(dds, q1 - q0)
        else:
            amp, w = np.asarray(SINE_AMPLITUDES), np.asarray(SINE_FREQUENCIES)
            arg = t[:, None, None] * w[None]
            q = q1 + (amp * np.sin(arg)).sum(-1)
            dq = (amp * w * np.cos(arg)).sum(-1)
            ddq = -(amp * w * w * np.sin(arg)).sum(-1)
        return self.task_space_table(t, q, dq, ddq, zero)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        ref = self.reference(0.0)
        return ref.q.copy(), ref.dq.copy()

