"""FineMotion — seed 000 §6: slide 1 mm in front of a mirror without touching it (SPEC §4.3).

Vertical x-z plane, gravity −z. The mirror is the line ``x = mirror_x`` of the
tool centre; controllers get the *growth surface* ``φ' = φ + δ`` lying
``growth_offset`` (δ) in front of it. The tool starts on the growth surface
with a z error of ``start_offset_z`` and should slide in +z at ``path_speed``.
Touching the mirror (clearance ≤ 0) is a collision.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from constrained_envs.model.constraints import PlaneConstraint
from constrained_envs.model.kinematics import inverse_kinematics
from constrained_envs.schema import Bool, choice, real
from constrained_envs.tasks.base import ReferenceTable, Task
from constrained_envs.tasks.config import TaskConfig


class FineMotionConfig(TaskConfig):
    """FineMotion numbers (m, m/s). ``terminate_on_collision=False`` counts
    collision steps instead of ending the episode."""

    mirror_x: real(-10.0, 10.0, unit="m")
    growth_offset: real(0.0, 0.05, low_open=True, high_open=True, unit="m")
    path_start_z: real(-10.0, 10.0, unit="m")
    path_speed: real(-10.0, 10.0, unit="m/s")
    start_offset_z: real(-2.0, 2.0, unit="m")
    dependent_joint: choice(0, 1)
    elbow: choice(1, -1)
    terminate_on_collision: Bool


class FineMotionTask(Task):
    """Track a path on a virtual surface δ in front of a real one without contact."""

    name = "FineMotion"
    Config = FineMotionConfig
    reference_fields = ("mirror_x", "growth_offset", "path_start_z", "path_speed", "duration", "elbow",
                        "arm.l1", "arm.l2")
    start_fields = ("mirror_x", "growth_offset", "path_start_z", "start_offset_z", "elbow", "arm.l1", "arm.l2")
    contact_desired = False

    @cached_property
    def surface(self) -> PlaneConstraint:
        c = self.config
        return PlaneConstraint(dependent_joint=c.dependent_joint, offset=0.0,
                               normal=(1.0, 0.0), distance=c.mirror_x)

    @cached_property
    def controller_constraint(self) -> PlaneConstraint:
        c = self.config
        return PlaneConstraint(dependent_joint=c.dependent_joint, offset=c.growth_offset,
                               normal=(1.0, 0.0), distance=c.mirror_x)

    @property
    def terminates_on_collision(self) -> bool:
        return self.config.terminate_on_collision

    def surface_error(self, phi: float | None) -> float | None:
        """``|φ + δ|`` (m): how far the tool centre is off the growth surface, on either side."""
        return None if phi is None else abs(phi + self.config.growth_offset)

    def reference_table(self, t: np.ndarray) -> ReferenceTable:
        c = self.config
        x = np.stack([np.full_like(t, c.mirror_x - c.growth_offset),
                      c.path_start_z + c.path_speed * t], axis=1)
        dx = np.tile([0.0, c.path_speed], (len(t), 1))
        zero = np.zeros_like(t)
        return self.joint_space_table(t, x, dx, np.zeros_like(x), zero, c.elbow)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        p0 = np.array([c.mirror_x - c.growth_offset, c.path_start_z + c.start_offset_z])
        return inverse_kinematics(self.arm, p0, c.elbow), np.zeros(2)
