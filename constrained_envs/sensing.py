"""The sensor model: what a controller and the observation read instead of the true state.

In the nominal world the sensors are ideal: the physics-step loop hands on
the true reading (:mod:`constrained_envs.physics_loop` builds no
:class:`Sensor`, the identity). A scenario acting in the loop gets a
:class:`Sensor` built from its episode plan
(:class:`~constrained_envs.scenarios.runtime.EpisodePlan`): per physics step,
the tool force passes a first-order low-pass, a pure delay
(:class:`DelayLine`), a bias, white noise and a quantiser; the joint angles
and velocities get encoder and velocity noise; the normal force is
recomputed with the controllers' (nominal) surface at the sensed angles.
:class:`DelayLine` is also the ideal simulation's sampled force sensor
(:class:`constrained_envs.ideal_plant.DelayedForce`). Units: N, rad, rad/s, s.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from constrained_envs.interfaces import Measurement
from constrained_envs.model.constraints import Constraint, PlaneConstraint
from constrained_envs.model.planar import tool_point
from constrained_envs.trace import Trace

#: ``f_n(q1, q2, fx, fz)`` (N): the normal component of a tool force (N) at joint angles (rad).
NormalForce = Callable[[float, float, float, float], float]


def normal_force_of(surface: Constraint | None, l1: float, l2: float) -> NormalForce:
    """``f_n = −∇φ(p(q))·F`` (N) of a tool force ``F`` for ``surface`` (0 without one);
    a plane's normal is constant, a circle's is taken at the tool position of ``q``."""
    if surface is None:
        return lambda q1, q2, fx, fz: 0.0
    if isinstance(surface, PlaneConstraint):
        n0, n1 = surface.normal_at(0.0, 0.0)
        return lambda q1, q2, fx, fz: -(n0 * fx + n1 * fz)
    normal_at = surface.normal_at

    def normal_force(q1: float, q2: float, fx: float, fz: float) -> float:
        n0, n1 = normal_at(*tool_point(l1, l2, q1, q2))
        return -(n0 * fx + n1 * fz)

    return normal_force


class DelayLine:
    """A pure delay of ``steps`` samples: :meth:`push` returns the sample pushed ``steps``
    calls earlier; the first sample after :meth:`clear` fills the line, so it is also
    returned by the first ``steps`` calls (a sensor that has read nothing older), unless
    :meth:`clear` was given the sample to fill it with."""

    __slots__ = ("steps", "_buffer", "_count")

    def __init__(self, steps: int) -> None:
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"DelayLine.steps must be an integer >= 0, got {steps!r}")
        self.steps = steps
        self.clear()

    def clear(self, fill: Any = None) -> None:
        """Forget every sample; with ``fill``, the next ``steps`` pushes return it."""
        self._buffer: list[Any] | None = None if fill is None else [fill] * (self.steps + 1)
        self._count = 0

    def push(self, sample: Any) -> Any:
        """Store ``sample``; return the one ``steps`` pushes old (ring buffer of ``steps + 1``)."""
        n = self.steps + 1
        if self._buffer is None:
            self._buffer = [sample] * n
        i = self._count
        self._buffer[i % n] = sample
        self._count = i + 1
        return self._buffer[(i + 1) % n]


class Sensor:
    """The degraded sensors of one episode (see the module docstring).

    ``plan`` is the episode's :class:`~constrained_envs.scenarios.runtime.EpisodePlan`
    (``alpha``, ``delay``, ``bias``, ``resolution`` and the noise tables, one row
    per reading); ``normal_force`` the controllers' :func:`normal_force_of`;
    ``dt`` the physics step (s); ``record`` a :data:`~constrained_envs.trace.SENSED_COLUMNS`
    trace that receives every reading, or ``None``.
    """

    def __init__(self, plan: Any, normal_force: NormalForce, dt: float, record: Trace | None = None) -> None:
        self.alpha, self.bias, self.resolution = plan.alpha, plan.bias, plan.resolution
        self.delay = DelayLine(plan.delay) if plan.delay else None
        self._tables = (plan.force_noise, plan.encoder_noise, plan.velocity_noise)
        self._normal_force = normal_force
        self.dt = dt
        self.record = record
        self._filtered = (0.0, 0.0)
        self._rows_start = 0
        self._force_noise = self._encoder_noise = self._velocity_noise = None

    def load(self, k: int, n: int) -> None:
        """Noise of the readings after physics steps ``k + 1 … k + n`` as plain-float rows."""
        self._rows_start = k + 1
        self._force_noise, self._encoder_noise, self._velocity_noise = (
            None if table is None else table[k + 1:k + 1 + n].tolist() for table in self._tables)

    def start(self, q1: float, q2: float, w1: float, w2: float, fx: float, fz: float) -> Measurement:
        """Initialise the filter and delay with the reset reading; its sensed :class:`Measurement` (row 0)."""
        self._filtered = (fx, fz)
        if self.delay is not None:
            self.delay.clear(fill=(fx, fz))
        self.load(-1, 1)
        if self.record is not None:
            self.record.length = 0
        return self.read(0, q1, q2, w1, w2, fx, fz)

    def read(self, k: int, q1: float, q2: float, w1: float, w2: float, fx: float, fz: float) -> Measurement:
        """The sensed :class:`Measurement` after physics step ``k`` from the true readings (in order:
        force low-pass → delay → bias → noise → quantisation; encoder noise on q, velocity noise on dq)."""
        alpha = self.alpha
        if alpha is not None:
            yx, yz = self._filtered
            yx += alpha * (fx - yx)
            yz += alpha * (fz - yz)
            self._filtered = (yx, yz)
        else:
            yx, yz = fx, fz
        if self.delay is not None:
            yx, yz = self.delay.push((yx, yz))
        bx, bz = self.bias
        yx += bx
        yz += bz
        j = k - self._rows_start
        if self._force_noise is not None:
            nx, nz = self._force_noise[j]
            yx += nx
            yz += nz
        r = self.resolution
        if r:
            yx, yz = round(yx / r) * r, round(yz / r) * r
        if self._encoder_noise is not None:
            e1, e2 = self._encoder_noise[j]
            q1, q2 = q1 + e1, q2 + e2
        if self._velocity_noise is not None:
            v1, v2 = self._velocity_noise[j]
            w1, w2 = w1 + v1, w2 + v2
        m = Measurement(k * self.dt, q1, q2, w1, w2, yx, yz, self._normal_force(q1, q2, yx, yz))
        if self.record is not None:
            self.record.append(m[1:])
        return m


class VectorSensor:
    """:class:`Sensor` for an arm of any number of joints with a 3-axis force reading (numpy arrays): the
    same plan fields, in the same order (force low-pass → delay → bias → noise → quantisation; encoder
    noise on q, velocity noise on dq), the plan's tables one row per reading. ``normal`` the unit
    normal (3,) of the controllers' plane (``f_n = −n·f``) or ``None`` (``f_n = 0``); :meth:`read`
    returns ``(q, dq, force, f_n)`` as arrays and a float. Units: N, rad, rad/s."""

    def __init__(self, plan: Any, normal: Any) -> None:
        self.alpha, self.resolution = plan.alpha, plan.resolution
        self.bias = np.asarray(plan.bias, dtype=float)
        self.delay = DelayLine(plan.delay) if plan.delay else None
        self.force_noise, self.encoder_noise, self.velocity_noise = \
            plan.force_noise, plan.encoder_noise, plan.velocity_noise
        self.normal = None if normal is None else np.asarray(normal, dtype=float)
        self._filtered = None

    def start(self, q: Any, dq: Any, force: Any) -> tuple[Any, Any, Any, float]:
        """Initialise the filter and delay with the reset reading; its sensed reading (row 0)."""
        f = np.array(force, dtype=float)
        self._filtered = f
        if self.delay is not None:
            self.delay.clear(fill=f)
        return self.read(0, q, dq, force)

    def read(self, k: int, q: Any, dq: Any, force: Any) -> tuple[Any, Any, Any, float]:
        """The sensed ``(q, dq, force, f_n)`` after physics step ``k`` from the true readings."""
        y = np.array(force, dtype=float)
        if self.alpha is not None:
            y = self._filtered = self._filtered + self.alpha * (y - self._filtered)
        if self.delay is not None:
            y = self.delay.push(y)
        y = y + self.bias
        if self.force_noise is not None:
            y = y + self.force_noise[k]
        if self.resolution:
            y = np.round(y / self.resolution) * self.resolution
        q, dq = np.array(q, dtype=float), np.array(dq, dtype=float)
        if self.encoder_noise is not None:
            q = q + self.encoder_noise[k]
        if self.velocity_noise is not None:
            dq = dq + self.velocity_noise[k]
        f_n = 0.0 if self.normal is None else -float(self.normal @ y)
        return q, dq, y, f_n


__all__ = ["DelayLine", "NormalForce", "Sensor", "VectorSensor", "normal_force_of"]
