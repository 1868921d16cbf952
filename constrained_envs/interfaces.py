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
from operator import attrgetter
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from constrained_envs.model.constraints import Constraint
from constrained_envs.model.params import ArmParams


def _pair(first: str, second: str, doc: str) -> property:
    """A read-only property giving two float fields as a new array (2,)."""
    get = attrgetter(first, second)
    return property(lambda self: np.array(get(self)), doc=doc)


class Measurement(NamedTuple):
    """Sensor readings at time ``t`` (s), as plain floats.

    ``q1, q2`` (rad), ``dq1, dq2`` (rad/s); ``fx, fz`` the force (N,
    motion-plane frame) the environment exerts on the tool, averaged over the
    last physics step as the force/torque sensor reads it; ``normal_force``
    its component along the surface's inward normal, ``f_n = −∇φ·force ≥ 0``
    when pressing (0 with no surface). The fields are the first eight trace
    columns (:data:`constrained_envs.trace.TRACE_COLUMNS`). ``q``, ``dq`` and
    ``force`` give them as new arrays (2,); :meth:`from_arrays` builds one from
    arrays.
    """

    t: float
    q1: float
    q2: float
    dq1: float
    dq2: float
    fx: float
    fz: float
    normal_force: float

    @classmethod
    def from_arrays(cls, t: float, q, dq, force, normal_force: float) -> Measurement:
        """A measurement from ``q``, ``dq`` and ``force`` given as pairs (arrays or sequences)."""
        return cls(float(t), float(q[0]), float(q[1]), float(dq[0]), float(dq[1]), float(force[0]),
                   float(force[1]), float(normal_force))

    q = _pair("q1", "q2", "Joint angles (rad), a new array (2,).")
    dq = _pair("dq1", "dq2", "Joint velocities (rad/s), a new array (2,).")
    force = _pair("fx", "fz", "Tool force (N), a new array (2,).")


class Reference(NamedTuple):
    """Desired motion and force at time ``t`` (s), as plain floats.

    Joint space ``q, dq, ddq`` (rad, rad/s, rad/s²: fields ``q1, q2, dq1,
    dq2, ddq1, ddq2``); task space ``x, dx, ddx`` of the tool centre (m, m/s,
    m/s²: fields ``x1, x2, …``, the motion-plane x and z components); desired
    normal force ``f_d`` (N). ``q``, ``dq``, ``ddq``, ``x``, ``dx`` and ``ddx``
    give the pairs as new arrays (2,); :meth:`from_arrays` builds one from arrays.
    """

    t: float
    q1: float
    q2: float
    dq1: float
    dq2: float
    ddq1: float
    ddq2: float
    x1: float
    x2: float
    dx1: float
    dx2: float
    ddx1: float
    ddx2: float
    f_d: float

    @classmethod
    def from_arrays(cls, t: float, q, dq, ddq, x, dx, ddx, f_d: float) -> Reference:
        """A reference from the pairs ``q, dq, ddq, x, dx, ddx`` (arrays or sequences)."""
        pairs = (q, dq, ddq, x, dx, ddx)
        return cls(float(t), *(float(v[i]) for v in pairs for i in (0, 1)), float(f_d))

    q = _pair("q1", "q2", "Joint angles (rad), a new array (2,).")
    dq = _pair("dq1", "dq2", "Joint velocities (rad/s), a new array (2,).")
    ddq = _pair("ddq1", "ddq2", "Joint accelerations (rad/s²), a new array (2,).")
    x = _pair("x1", "x2", "Tool-centre position (m), a new array (2,).")
    dx = _pair("dx1", "dx2", "Tool-centre velocity (m/s), a new array (2,).")
    ddx = _pair("ddx1", "ddx2", "Tool-centre acceleration (m/s²), a new array (2,).")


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
