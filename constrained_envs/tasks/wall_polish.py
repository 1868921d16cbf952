"""WallPolish — seed 001 §6: press on a wall and slide along it (SPEC §4.1).

Vertical x-z plane, gravity −z. The wall is the line ``x = wall_x`` of the
tool centre (the physical face lies ``tool_radius`` beyond it); the tool slides
in +z at ``path_speed`` while pressing with ``f_d(t) = force_mean +
force_amplitude sin(force_frequency t)`` N. It starts in contact with a z
error of ``start_offset_z`` m. q1 is the independent joint, q2 dependent
(|J_dep| = 0.8 |sin(q1 + q2)| ≥ 0.33 on the default path).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from pydantic import model_validator

from constrained_envs.model.constraints import PlaneConstraint
from constrained_envs.model.kinematics import inverse_kinematics
from constrained_envs.schema import choice, real
from constrained_envs.tasks.base import START_PENETRATION, ReferenceTable, Task
from constrained_envs.tasks.config import TaskConfig


class WallPolishConfig(TaskConfig):
    """WallPolish numbers: positions in m, speed m/s, forces N, frequency rad/s.
    ``dependent_joint`` 0 or 1 (q1 or q2), ``elbow`` +1 (q2 > 0) or -1."""

    wall_x: real(-10.0, 10.0, unit="m")
    path_start_z: real(-10.0, 10.0, unit="m")
    path_speed: real(-10.0, 10.0, unit="m/s")
    start_offset_z: real(-2.0, 2.0, unit="m")
    force_mean: real(0.0, 1000.0, low_open=True, unit="N")
    force_amplitude: real(-1000.0, 1000.0, unit="N")
    force_frequency: real(0.0, 100.0, unit="rad/s")
    dependent_joint: choice(0, 1)
    elbow: choice(1, -1)

    @model_validator(mode="after")
    def _presses(self) -> WallPolishConfig:
        if self.force_mean - abs(self.force_amplitude) <= 0:
            raise ValueError(f"force_mean - |force_amplitude| must be > 0 N (the tool must press), got "
                             f"{self.force_mean} - |{self.force_amplitude}|")
        return self


class WallPolishTask(Task):
    """Slide along a wall at constant speed while tracking a sinusoidal normal force."""

    name = "WallPolish"
    Config = WallPolishConfig
    reference_fields = ("wall_x", "path_start_z", "path_speed", "duration", "elbow", "arm.l1", "arm.l2")
    start_fields = ("wall_x", "path_start_z", "start_offset_z", "elbow", "arm.l1", "arm.l2")
    contact_desired = True

    @cached_property
    def surface(self) -> PlaneConstraint:
        c = self.config
        return PlaneConstraint(dependent_joint=c.dependent_joint, offset=0.0,
                               normal=(1.0, 0.0), distance=c.wall_x)

    def desired_force(self, t: np.ndarray) -> np.ndarray:
        """``f_d(t) = force_mean + force_amplitude sin(force_frequency t)`` (N), seed 001 §6."""
        c = self.config
        return c.force_mean + c.force_amplitude * np.sin(c.force_frequency * t)

    def reference_table(self, t: np.ndarray) -> ReferenceTable:
        c = self.config
        x = np.stack([np.full_like(t, c.wall_x), c.path_start_z + c.path_speed * t], axis=1)
        dx = np.tile([0.0, c.path_speed], (len(t), 1))
        return self.joint_space_table(t, x, dx, np.zeros_like(x), self.desired_force(t), c.elbow)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        p0 = np.array([c.wall_x + START_PENETRATION, c.path_start_z + c.start_offset_z])
        return inverse_kinematics(self.arm, p0, c.elbow), np.zeros(2)
