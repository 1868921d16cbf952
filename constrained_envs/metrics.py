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
collision_steps            rows with clearance ≤ 0 when contact is *not* desired (FineMotion), else 0
first_collision_time       time (s) of the first such row, None if none
min_clearance              smallest tool-to-surface distance (m) when contact is not desired, else None
constraint_violation_max   ``max |φ'|`` (m) of the controller's constraint, None without one
torque_rms                 RMS of the applied torque vector norm (N m)
torque_saturation_frac     fraction of rows where the commanded torque hit a limit
chattering                 mean ``|τ_k − τ_{k−1}|`` per physics step (N m)
=========================  ===================================================
"""

from __future__ import annotations

from typing import Any

import numpy as np

from constrained_envs.model.kinematics import forward_kinematics_batch
from constrained_envs.tasks.base import Task

METRIC_COLUMNS = (
    "physics_steps", "sim_time",
    "joint_err_rms", "joint_err_max", "joint_err_final", "joint_err_rms_post", "joint_err_max_post",
    "task_err_rms", "task_err_max", "task_err_final", "task_err_rms_post", "task_err_max_post",
    "force_err_rms", "force_err_max", "force_err_rms_post", "force_err_max_post", "force_max",
    "out_of_contact_frac", "collision_steps", "first_collision_time", "min_clearance",
    "constraint_violation_max", "torque_rms", "torque_saturation_frac", "chattering",
)

_TASK_SURFACE = object()

#: Normal force (N) below which the tool counts as out of contact.
CONTACT_THRESHOLD = 1e-3


class Trace:
    """Preallocated physics-rate trace of one episode (row k = after physics step k).

    Row 0 is the initial state. One float buffer with the columns of
    :data:`TRACE_COLUMNS`: time (s), ``q`` (rad), ``dq`` (rad/s), the sensed
    tool ``force`` (N, plane frame), the normal force ``f_n`` (N), the applied
    (clipped) torque ``tau`` that led to the row (N m) and ``saturated``
    (1.0 when the command was clipped).
    """

    def __init__(self, capacity: int) -> None:
        self.buffer = np.zeros((capacity, len(TRACE_COLUMNS)))
        self.length = 0

    def append(self, row: tuple[float, ...]) -> None:
        """Store one row given in the order of :data:`TRACE_COLUMNS`."""
        self.buffer[self.length] = row
        self.length += 1

    def rows(self, start: int, stop: int) -> dict[str, np.ndarray]:
        """Rows ``start:stop`` as named views."""
        b = self.buffer[start:stop]
        return {"t": b[:, 0], "q": b[:, 1:3], "dq": b[:, 3:5], "force": b[:, 5:7], "f_n": b[:, 7],
                "tau": b[:, 8:10], "saturated": b[:, 10] > 0.5}

    def arrays(self) -> dict[str, np.ndarray]:
        """The filled rows as a dict of arrays (views)."""
        return self.rows(0, self.length)


#: Column order of :class:`Trace` rows.
TRACE_COLUMNS = ("t", "q1", "q2", "dq1", "dq2", "fx", "fz", "f_n", "tau1", "tau2", "saturated")


def episode_metrics(task: Task, trace: dict[str, np.ndarray], surface: Any = _TASK_SURFACE) -> dict[str, float | None]:
    """SPEC §5 metrics of one episode from a trace dict (keys as :meth:`Trace.arrays`).

    ``surface`` is the true physical surface for the clearance and collision
    columns (default ``task.surface``; a scenario's moved or tilted surface).
    """
    t, q, f_n, tau = trace["t"], trace["q"], trace["f_n"], trace["tau"]
    n = len(t)
    ref = task.reference_table(t)
    x, _, _ = forward_kinematics_batch(task.arm, q, np.zeros_like(q), np.zeros_like(q))
    joint_err = np.linalg.norm(q - ref.q, axis=1)
    task_err = np.linalg.norm(x - ref.x, axis=1)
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
        hits = np.flatnonzero(clearance <= 0.0)
        out["collision_steps"] = float(len(hits))
        out["first_collision_time"] = float(t[hits[0]]) if len(hits) else nan
        out["min_clearance"] = float(clearance.min())
    else:
        out.update({"collision_steps": 0.0, "first_collision_time": nan, "min_clearance": nan})
    if constraint is not None:
        phi = constraint.surface_values(x) + constraint.offset
        out["constraint_violation_max"] = float(np.max(np.abs(phi)))
    else:
        out["constraint_violation_max"] = nan
    tau_norm = np.linalg.norm(tau[1:], axis=1)
    out["torque_rms"] = float(np.sqrt(np.mean(tau_norm**2))) if n > 1 else 0.0
    out["torque_saturation_frac"] = float(np.mean(trace["saturated"][1:])) if n > 1 else 0.0
    out["chattering"] = float(np.mean(np.linalg.norm(np.diff(tau[1:], axis=0), axis=1))) if n > 2 else 0.0
    # Not-applicable values are None (an empty CSV cell, NaN in pandas), so that two equal
    # episodes give equal dicts (NaN != NaN).
    return {k: (None if v != v else v) for k, v in out.items()}


def _error_stats(name: str, err: np.ndarray, post: np.ndarray) -> dict[str, float]:
    """RMS and max of ``err``, and of its post-transient rows (NaN → None when the
    episode ended before the transient time: there is no post-transient error)."""
    tail = err[post]
    nan = float("nan")
    return {
        f"{name}_rms": float(np.sqrt(np.mean(err**2))),
        f"{name}_max": float(np.max(err)),
        f"{name}_rms_post": float(np.sqrt(np.mean(tail**2))) if len(tail) else nan,
        f"{name}_max_post": float(np.max(tail)) if len(tail) else nan,
    }
