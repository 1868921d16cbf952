"""Per-episode metrics (SPEC §5), computed from a physics-rate trace.

Both the PyBullet environment and the ideal-constraint simulation record one
row per physics step (so maxima are taken at 1 kHz, not at the control rate)
into a :class:`Trace`; :func:`episode_metrics` turns it into one flat dict of
floats whose keys are :data:`METRIC_COLUMNS` (stable, documented names):

=========================  ===================================================
column                     meaning (SI units: rad, m, N, N m, s)
=========================  ===================================================
physics_steps, sim_time    rows of the trace and simulated seconds
joint_err_rms/max/final    ``|q − q_d|`` (rad): RMS, max, last row
joint_err_rms/max_post     the same after ``transient_time`` (None if the episode ended before it)
task_err_rms/max/final     ``|x − x_d|`` of the tool centre (m)
task_err_rms/max_post      the same after ``transient_time``
force_err_rms/max(_post)   ``|f_n − f_d|`` (N); None when no force is desired
force_max                  largest normal force (N)
out_of_contact_frac        fraction of rows with ``f_n ≤ 1e-3`` N when contact is desired, else None
collision_steps            rows that touch a surface the tool must not touch (FineMotion's mirror):
                           a contact row or a clearance row (below); 0 when contact is desired
contact_collision_steps    rows where the simulation reports contact with that surface (summed
                           ``normalForce`` ``contact_f_n`` > 0: PyBullet solves a contact one step
                           ahead, so it can push at a clearance > 0); None for a trace without
                           ``contact_f_n`` (the ideal simulation has no contact solver)
clearance_collision_steps  rows with the tool's kinematic clearance ≤ 0
first_collision_time       time (s) of the first collision row (either kind), None if none
min_clearance              smallest tool-to-surface distance (m) when contact is not desired, else None
constraint_violation_max   ``max |φ'|`` (m) of the controller's constraint, None without one
torque_rms                 RMS of the applied torque vector norm (N m)
torque_saturation_frac     fraction of rows where the commanded torque hit a limit
chattering                 mean ``|τ_k − τ_{k−1}|`` per physics step (N m)
=========================  ===================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from constrained_envs.model.kinematics import forward_kinematics_batch
from constrained_envs.tasks.base import Task

METRIC_COLUMNS = (
    "physics_steps", "sim_time",
    "joint_err_rms", "joint_err_max", "joint_err_final", "joint_err_rms_post", "joint_err_max_post",
    "task_err_rms", "task_err_max", "task_err_final", "task_err_rms_post", "task_err_max_post",
    "force_err_rms", "force_err_max", "force_err_rms_post", "force_err_max_post", "force_max",
    "out_of_contact_frac", "collision_steps", "contact_collision_steps", "clearance_collision_steps",
    "first_collision_time", "min_clearance",
    "constraint_violation_max", "torque_rms", "torque_saturation_frac", "chattering",
)

_TASK_SURFACE = object()

#: Normal force (N) below which the tool counts as out of contact.
CONTACT_THRESHOLD = 1e-3


#: Rows a :class:`Trace` starts with (65.5 s at 1 kHz, 6.3 MB); it doubles when full.
TRACE_CHUNK_ROWS = 1 << 16


class Trace:
    """Physics-rate trace of one episode (row k = after physics step k).

    Row 0 is the initial state. One float buffer with the columns of
    :data:`TRACE_COLUMNS`: time (s), ``q`` (rad), ``dq`` (rad/s), the sensed
    tool ``force`` (N, plane frame), the normal force ``f_n`` (N), the applied
    (clipped) torque ``tau`` that led to the row (N m), ``saturated`` (1.0
    when the command was clipped) and ``contact_f_n``, the summed
    ``normalForce`` (N) of the simulation's tool-surface contact points.

    ``capacity`` is the most rows an episode can hold; the buffer starts with
    ``min(capacity, TRACE_CHUNK_ROWS)`` rows and doubles (up to ``capacity``)
    when full, so memory follows the rows written, not the episode's length.
    ``width`` (default ``len(TRACE_COLUMNS)``) serves other per-row records.
    """

    def __init__(self, capacity: int, width: int | None = None) -> None:
        self.capacity = int(capacity)
        width = len(TRACE_COLUMNS) if width is None else width
        self.buffer = np.zeros((min(self.capacity, TRACE_CHUNK_ROWS), width))
        self.length = 0

    def append(self, row: tuple[float, ...]) -> None:
        """Store one row given in the order of :data:`TRACE_COLUMNS` (or of ``width`` values)."""
        try:
            self.buffer[self.length] = row
        except IndexError:
            self._grow()
            self.buffer[self.length] = row
        self.length += 1

    def _grow(self) -> None:
        """Double the buffer (at most to ``capacity``); ``IndexError`` when it is full."""
        n = len(self.buffer)
        if n >= self.capacity:
            raise IndexError(f"the trace is full ({self.capacity} rows)")
        grown = np.empty((min(2 * n, self.capacity), self.buffer.shape[1]))
        grown[:n] = self.buffer
        self.buffer = grown

    def rows(self, start: int, stop: int) -> dict[str, np.ndarray]:
        """Rows ``start:stop`` as named views."""
        b = self.buffer[start:stop]
        return {"t": b[:, 0], "q": b[:, 1:3], "dq": b[:, 3:5], "force": b[:, 5:7], "f_n": b[:, 7],
                "tau": b[:, 8:10], "saturated": b[:, 10] > 0.5, "contact_f_n": b[:, 11]}

    def arrays(self) -> dict[str, np.ndarray]:
        """The filled rows as a dict of arrays (views)."""
        return self.rows(0, self.length)


#: Column order of :class:`Trace` rows.
TRACE_COLUMNS = ("t", "q1", "q2", "dq1", "dq2", "fx", "fz", "f_n", "tau1", "tau2", "saturated", "contact_f_n")


def episode_metrics(task: Task, trace: dict[str, np.ndarray], surface: Any = _TASK_SURFACE) -> dict[str, float | None]:
    """SPEC §5 metrics of one episode from a trace dict (keys as :meth:`Trace.arrays`;
    ``contact_f_n`` may be absent for a simulation without contact solver, see
    ``contact_collision_steps``).

    ``surface`` is the true physical surface for the clearance and collision
    columns (default ``task.surface``; a scenario's moved or tilted surface).
    """
    t, q, f_n, tau = trace["t"], trace["q"], trace["f_n"], trace["tau"]
    n = len(t)
    ref = task.reference_table(t)
    x, _, _ = forward_kinematics_batch(task.arm, q, np.zeros_like(q), np.zeros_like(q))
    joint_err = _row_norms(q - ref.q)
    task_err = _row_norms(x - ref.x)
    post = t >= task.config.transient_time
    out: dict[str, float] = {"physics_steps": float(n), "sim_time": float(t[-1] - t[0])}
    for name, err in (("joint_err", joint_err), ("task_err", task_err)):
        out.update(_error_stats(name, err, post))
        out[f"{name}_final"] = float(err[-1])
    nan = float("nan")
    if task.contact_desired:
        force_err = np.abs(f_n - ref.f_d)
        out.update(_error_stats("force_err", force_err, post))
        out["out_of_contact_frac"] = float(np.mean(f_n <= CONTACT_THRESHOLD))
    else:
        out.update({k: nan for k in ("force_err_rms", "force_err_max", "force_err_rms_post",
                                     "force_err_max_post", "out_of_contact_frac")})
    out["force_max"] = float(np.max(f_n)) if n else 0.0
    constraint = task.controller_constraint
    if surface is _TASK_SURFACE:
        surface = task.surface
    if surface is not None and not task.contact_desired:
        clearance = -surface.surface_values(x)
        kinematic = clearance <= 0.0
        contact_f_n = trace.get("contact_f_n")  # absent: no contact solver (the ideal simulation)
        touch = contact_f_n > 0.0 if contact_f_n is not None else np.zeros(n, dtype=bool)
        hits = np.flatnonzero(kinematic | touch)
        out["collision_steps"] = float(len(hits))
        out["contact_collision_steps"] = float(np.count_nonzero(touch)) if contact_f_n is not None else nan
        out["clearance_collision_steps"] = float(np.count_nonzero(kinematic))
        out["first_collision_time"] = float(t[hits[0]]) if len(hits) else nan
        out["min_clearance"] = float(clearance.min())
    else:
        out.update({"collision_steps": 0.0, "contact_collision_steps": 0.0, "clearance_collision_steps": 0.0,
                    "first_collision_time": nan, "min_clearance": nan})
    if constraint is not None:
        phi = constraint.surface_values(x) + constraint.offset
        out["constraint_violation_max"] = float(np.max(np.abs(phi)))
    else:
        out["constraint_violation_max"] = nan
    out["torque_rms"] = _rms(_row_norms(tau[1:])) if n > 1 else 0.0
    out["torque_saturation_frac"] = float(np.mean(trace["saturated"][1:])) if n > 1 else 0.0
    out["chattering"] = _rescaled(_mean_step_change, tau[1:]) if n > 2 else 0.0
    # Not-applicable values are None (an empty CSV cell, NaN in pandas), so that two equal
    # episodes give equal dicts (NaN != NaN).
    return {k: (None if v != v else v) for k, v in out.items()}


def _error_stats(name: str, err: np.ndarray, post: np.ndarray) -> dict[str, float]:
    """RMS and max of ``err``, and of its post-transient rows (NaN → None when the
    episode ended before the transient time: there is no post-transient error)."""
    tail = err[post]
    nan = float("nan")
    return {
        f"{name}_rms": _rms(err),
        f"{name}_max": float(np.max(err)),
        f"{name}_rms_post": _rms(tail) if len(tail) else nan,
        f"{name}_max_post": float(np.max(tail)) if len(tail) else nan,
    }


# Overflow-safe forms (a blow-up or an absurd torque limit must not make a metric inf):
# each is the plain numpy formula, bit for bit, unless that overflows on finite input.
def _row_norms(a: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row of ``a`` (N×2); ``np.hypot`` where the squares overflow."""
    with np.errstate(over="ignore"):
        out = np.linalg.norm(a, axis=1)
    over = np.isinf(out) & np.all(np.isfinite(a), axis=1)
    if over.any():
        out[over] = np.hypot(a[over, 0], a[over, 1])
    return out


def _rescaled(f: Callable[[np.ndarray], float], x: np.ndarray) -> float:
    """``f(x)``, or ``m · f(x / m)`` (``m = max |x|``) when it overflows on finite ``x``;
    ``f`` is positively homogeneous of degree 1 (an RMS, a mean of norms)."""
    with np.errstate(over="ignore"):
        value = f(x)
    if math.isinf(value) and np.all(np.isfinite(x)):
        m = float(np.max(np.abs(x)))
        value = m * f(x / m)
    return value


def _rms(x: np.ndarray) -> float:
    """Root mean square of ``x`` (overflow-safe)."""
    return _rescaled(lambda y: float(np.sqrt(np.mean(y**2))), x)


def _mean_step_change(tau: np.ndarray) -> float:
    """Mean ``|τ_k − τ_{k−1}|`` over consecutive rows of ``tau`` (N×2)."""
    return float(np.mean(_row_norms(np.diff(tau, axis=0))))
