"""What an environment hands a controller: the seam between env and controller.

Each physics step the environment builds a :class:`Measurement` (what the
robot's sensors read) and a :class:`Reference` (what the task asks for at that
time). Once per episode it builds a :class:`ControllerContext`: the task's
constraint geometry, the controller's *estimated* arm model (with the task's
parameter error, never the simulator's true values), the physics step and the
torque limits. A :class:`Controller` is reset with the context and then maps
``(measurement, reference)`` to joint torques. It never sees ``info``, the
simulator or the true parameters.

Frames and units: the motion plane ``(x, z)`` with joint 1 at the origin
(SPEC §1); angles in rad, positions in m, forces in N, torques in N m,
time in s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from constrained_envs.model.constraints import Constraint
from constrained_envs.model.params import ArmParams


@dataclass(frozen=True, slots=True)
class Measurement:
    """Sensor readings at time ``t``.

    ``force`` is the force (N, motion-plane frame) the environment exerts on
    the tool, averaged over the last physics step as the force/torque sensor
    reads it; ``normal_force`` is its component along the surface's inward
    normal, ``f_n = −∇φ·force ≥ 0`` when pressing (0 with no surface).
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    force: np.ndarray
    normal_force: float


@dataclass(frozen=True, slots=True)
class Reference:
    """Desired motion and force at time ``t``.

    Joint space ``q, dq, ddq`` (rad, rad/s, rad/s²); task space ``x, dx, ddx``
    (tool centre, m, m/s, m/s²); desired normal force ``f_d`` (N) and its
    integral from the episode start ``f_d_integral`` (N s).
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    ddx: np.ndarray
    f_d: float
    f_d_integral: float


@dataclass(frozen=True, slots=True)
class ControllerContext:
    """What a controller knows for a whole episode.

    ``model`` is the controller's estimated arm (parameter error applied);
    ``constraint`` is the task's surface (``None`` in free motion) including
    the growth offset for fine motion; ``dt`` the physics step (s) at which
    ``torque`` is called; ``torque_limit`` the per-joint limit (N m);
    ``t0`` the start time (s).
    """

    task: str
    model: ArmParams
    constraint: Constraint | None
    dt: float
    torque_limit: np.ndarray
    t0: float = 0.0


@runtime_checkable
class Controller(Protocol):
    """A stateful joint-torque controller called at every physics step."""

    def reset(self, context: ControllerContext) -> None:
        """Clear every integrator and estimate; take the episode's context."""

    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        """Joint torques (2,) in N m; advances internal states by ``context.dt``."""

    def signals(self) -> dict[str, float]:
        """Internal signals of the last call for logging (sliding surfaces, estimates, ...)."""


def measurement_from_row(row: tuple[float, ...]) -> Measurement:
    """A :class:`Measurement` from the first eight trace columns."""
    t, q1, q2, w1, w2, fx, fz, fn = row[:8]
    return Measurement(t, np.array((q1, q2)), np.array((w1, w2)), np.array((fx, fz)), fn)
