"""FreeMotion — seed 002 §4.1: joint tracking in free motion with friction (SPEC §4.4).

Vertical plane, gravity −z, viscous joint friction ``b = (2, 2)`` N m s,
uniform links (the paper gives only m1 = 4 kg and m2 = 2 kg; lengths from
SPEC §4.1, ``lc = l/2``, ``I = m l²/12``: a documented choice). The reference
is ``q_d,i(t) = offset_i + amplitude_i sin(frequency_i t + phase_i)`` (rad),
by default ``q_d = (cos t, sin t)``; the arm starts away from it at
``initial_q`` with zero velocity. The same task with other amplitudes and
frequencies gives the identification runs of seed 000 Remark 3.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from constrained_envs.schema import pair
from constrained_envs.tasks.base import ReferenceTable, Task
from constrained_envs.tasks.config import TaskConfig


class FreeMotionConfig(TaskConfig):
    """Sinusoidal joint reference (rad, rad/s) and start angles (rad), per joint."""

    offset: pair(-10.0, 10.0, unit="rad")
    amplitude: pair(-10.0, 10.0, unit="rad")
    frequency: pair(0.0, 100.0, unit="rad/s")
    phase: pair(-10.0, 10.0, unit="rad")
    initial_q: pair(-10.0, 10.0, unit="rad")


class FreeMotionTask(Task):
    """Track a sinusoidal joint reference from a wrong start, no surface."""

    name = "FreeMotion"
    Config = FreeMotionConfig
    reference_fields = ("offset", "amplitude", "frequency", "phase", "duration")
    start_fields = ("initial_q",)
    contact_desired = False
    check_singularity = False

    @cached_property
    def surface(self) -> None:
        return None

    def reference_table(self, t: np.ndarray) -> ReferenceTable:
        c = self.config
        off, amp, w, ph = (np.asarray(v, dtype=float) for v in (c.offset, c.amplitude, c.frequency, c.phase))
        arg = np.outer(t, w) + ph
        q = off + amp * np.sin(arg)
        dq = amp * w * np.cos(arg)
        ddq = -amp * w * w * np.sin(arg)
        zero = np.zeros_like(t)
        return self.task_space_table(t, q, dq, ddq, zero)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.config.initial_q, dtype=float), np.zeros(2)
