"""CircleConstraint — seed 003 §V: move on a circle while pressing on it (SPEC §4.2).

Vertical plane, gravity in the plane. The circle of radius ``r`` is centred on
joint 1's axis with the tool outside it pressing inward (SPEC §6: the
physical surface is a static sphere of radius ``r − tool_radius``). On the
circle ``|p|`` depends on q2 alone, so q2 stays at ``q2_deg`` and q1 is the
independent coordinate: ``q1_d(t) = q1_start + amplitude (1 − cos(frequency t))``.
The desired normal force is ``desired_force`` N; the paper states it as
λ = 10 for ψ = x² + y² − r², i.e. ``f_n = 2 r λ`` (:meth:`to_paper_units`).

The arm has point masses at the link ends (the paper's D_ij), so I1 = I2 = 0:
SPEC §4.2 shows that J = 5 as link inertias contradicts the printed D_ij.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from constrained_envs.model.constraints import CircleConstraint
from constrained_envs.schema import real
from constrained_envs.tasks.base import START_PENETRATION, ReferenceTable, Task
from constrained_envs.tasks.config import TaskConfig


class CircleConstraintConfig(TaskConfig):
    """Angles in degrees, frequency in rad/s, force in N."""

    q1_start_deg: real(-360.0, 360.0, unit="deg")
    q2_deg: real(-180.0, 180.0, unit="deg")
    amplitude_deg: real(-360.0, 360.0, unit="deg")
    frequency: real(0.0, 100.0, unit="rad/s")
    desired_force: real(0.0, 1000.0, low_open=True, unit="N")


class CircleConstraintTask(Task):
    """Track q1 along a circle centred on joint 1 with a constant normal force."""

    name = "CircleConstraint"
    Config = CircleConstraintConfig
    reference_fields = ("q1_start_deg", "q2_deg", "amplitude_deg", "frequency", "duration")
    start_fields = ("q1_start_deg", "q2_deg", "arm.l1", "arm.l2")
    contact_desired = True

    @property
    def radius(self) -> float:
        """Radius (m) of the tool-centre circle: |p| at q2 = q2_deg."""
        a = self.arm
        return math.sqrt(a.l1**2 + a.l2**2 + 2 * a.l1 * a.l2 * math.cos(math.radians(self.config.q2_deg)))

    def to_paper_units(self, force: float) -> float:
        """Normal force (N) as seed 003's multiplier λ of ψ = x² + y² − r²."""
        return force / (2.0 * self.radius)

    @cached_property
    def surface(self) -> CircleConstraint:
        return CircleConstraint(dependent_joint=1, offset=0.0, radius=self.radius)

    def reference_table(self, t: np.ndarray) -> ReferenceTable:
        c = self.config
        amp, w = math.radians(c.amplitude_deg), c.frequency
        q = np.stack([math.radians(c.q1_start_deg) + amp * (1.0 - np.cos(w * t)),
                      np.full_like(t, math.radians(c.q2_deg))], axis=1)
        dq = np.stack([amp * w * np.sin(w * t), np.zeros_like(t)], axis=1)
        ddq = np.stack([amp * w * w * np.cos(w * t), np.zeros_like(t)], axis=1)
        f = np.full_like(t, c.desired_force)
        return self.task_space_table(t, q, dq, ddq, f)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        c, a = self.config, self.arm
        rho = self.radius - START_PENETRATION  # start just inside the surface (SPEC §6)
        q2 = math.acos((rho**2 - a.l1**2 - a.l2**2) / (2 * a.l1 * a.l2))
        return np.array([math.radians(c.q1_start_deg), q2]), np.zeros(2)
