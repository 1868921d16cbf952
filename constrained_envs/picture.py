"""The env's state as a :class:`~constrained_envs.sim.drawing.Scene`: what one rendered frame shows.

The arm at its *true* joint angles, the episode's physical surface (with a
scenario's offset or tilt), the controller's growth surface when the task has
one, the desired tool-centre path over the whole episode, the contact point,
the force the sensor reads (with a scenario's sensor model) beside the desired
one, and a caption with the time, the forces and the tracking error.
"""

from __future__ import annotations

import math

import numpy as np

from constrained_envs.interfaces import Measurement, Reference
from constrained_envs.model.constraints import Constraint
from constrained_envs.sim.drawing import Scene, grown_surface
from constrained_envs.tasks import Task

#: Points of the desired path drawn over the episode.
PATH_POINTS = 400
#: Force (N) drawn at the reference arrow length when the task desires none.
DEFAULT_FORCE_SCALE = 20.0


def desired_path(task: Task, points: int = PATH_POINTS) -> tuple[np.ndarray, float]:
    """The desired tool-centre path (``points`` × 2, m) over the task's duration and the force (N)
    that sets the arrows' scale: the largest desired force, or :data:`DEFAULT_FORCE_SCALE`."""
    table = task.reference_table(np.linspace(0.0, task.config.duration, points))
    f_max = float(np.max(np.abs(np.asarray(table.f_d, dtype=float)))) if task.contact_desired else 0.0
    return np.asarray(table.x, dtype=float), (f_max if f_max > 0 else DEFAULT_FORCE_SCALE)


def scene_of(task: Task, surface: Constraint | None, true: Measurement, sensed: Measurement, ref: Reference,
             path: np.ndarray, force_scale: float, title: str | None = None) -> Scene:
    """The :class:`Scene` of one instant: ``true`` and ``sensed`` measurements, the reference ``ref``,
    ``surface`` the episode's physical surface (or ``None``); ``title`` opens the caption."""
    l1, l2 = task.arm.l1, task.arm.l2
    tool = (l1 * math.cos(true.q1) + l2 * math.cos(true.q1 + true.q2),
            l1 * math.sin(true.q1) + l2 * math.sin(true.q1 + true.q2))
    error_mm = 1e3 * math.hypot(tool[0] - ref.x1, tool[1] - ref.x2)
    guide, desired, force_text = None, None, f"force {sensed.normal_force + 0.0:6.1f} N"
    nominal = task.controller_constraint
    if nominal is not None and nominal.offset > 0 and task.surface is not None:
        guide = grown_surface(task.surface, nominal.offset)
    if task.contact_desired and surface is not None:
        nx, nz = surface.normal_at(*tool)
        desired = (-ref.f_d * nx, -ref.f_d * nz)  # the surface pushes the tool towards the robot
        force_text += f" (desired {ref.f_d:.1f} N, error {sensed.normal_force - ref.f_d:+.2f} N)"
    caption = tuple(line for line in (title, f"t = {true.t:5.2f} s", force_text,
                                      f"tool error {error_mm:6.1f} mm") if line)
    return Scene(l1=l1, l2=l2, q=(true.q1, true.q2), tool_radius=task.config.tool_radius, surface=surface,
                 guide=guide, path=path, target=(ref.x1, ref.x2), force=(sensed.fx, sensed.fz),
                 desired_force=desired, contact=surface is not None and true.normal_force > 0.0,
                 force_scale=force_scale, caption=caption)


__all__ = ["DEFAULT_FORCE_SCALE", "PATH_POINTS", "desired_path", "scene_of"]
