"""What an n-joint env hands a controller: measurement, reference and context with arrays (any n).

The fields carry the names of the planar arm's
:class:`~constrained_envs.interfaces.Measurement` / ``Reference`` properties
(``q``, ``dq``, ``force``, ``normal_force``; ``q, dq, ddq, x, dx, ddx, f_d``), so
a controller written for n joints reads either. Frames: the robot's base frame
(m, N); joints in rad; numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from constrained_envs.robots.base import RobotModel
from constrained_envs.robots.constraint import TaskPlane


class JointMeasurement(NamedTuple):
    """Sensor readings at ``t`` (s): ``q`` (rad), ``dq`` (rad/s), ``force`` on the tool (N, base frame,
    the wrist sensor with the sensed bodies' weight compensated), ``normal_force`` ``f_n = −n·force``."""

    t: float
    q: np.ndarray
    dq: np.ndarray
    force: np.ndarray
    normal_force: float


class JointReference(NamedTuple):
    """Desired motion and force at ``t`` (s): joint ``q, dq, ddq`` (n,), tool-centre ``x, dx, ddx`` (3,),
    normal force ``f_d`` (N)."""

    t: float
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    ddx: np.ndarray
    f_d: float


@dataclass(frozen=True)
class PandaContext:
    """What a controller knows for an episode: ``robot`` its *estimated* arm (θ̂ with the task's model
    error), ``constraint`` the controllers' plane (``None`` in free motion), ``dt`` the call period (s),
    ``torque_limit`` (n,, N m), ``t0`` the start time (s)."""

    task: str
    robot: RobotModel
    constraint: TaskPlane | None
    dt: float
    torque_limit: np.ndarray
    t0: float = 0.0


__all__ = ["JointMeasurement", "JointReference", "PandaContext"]
