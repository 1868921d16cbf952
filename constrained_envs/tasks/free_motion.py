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

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from constrained_envs.tasks.base import ReferenceTable, Task, TaskConfig


@dataclass(frozen=True)
class FreeMotionConfig(TaskConfig):
    """Sinusoidal joint reference (rad, rad/s) and start angles (rad)."""

    offset: tuple[float, float] = (0.0, 0.0)
    amplitude: tuple[float, float] = (1.0, 1.0)
    frequency: tuple[float, float] = (1.0, 1.0)
    phase: tuple[float, float] = (1.5707963267948966, 0.0)
    initial_q: tuple[float, float] = (0.5, 0.5)


class FreeMotionTask(Task):
    """Track a sinusoidal joint reference from a wrong start, no surface."""

    name = "FreeMotion"
    Config = FreeMotionConfig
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
        return self.task_space_table(t, q, dq, ddq, zero, zero)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.config.initial_q, dtype=float), np.zeros(2)
