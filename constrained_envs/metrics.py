"""Per-episode metrics (SPEC §5), computed from a physics-rate trace.

Both the PyBullet environment and the ideal-constraint simulation record one
row per physics step (so maxima are taken at 1 kHz, not at the control rate;
:mod:`constrained_envs.trace`); :func:`episode_metrics` turns such a trace
into one flat dict of floats whose keys are :data:`METRIC_COLUMNS` (stable,
documented names):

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

from constrained_envs.tasks.base import ReferenceTable, Task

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


def episode_metrics(task: Task, trace: dict[str, np.ndarray], surface: Any = _TASK_SURFACE,
                    reference: ReferenceTable | None = None) -> dict[str, float | None]:
    """SPEC §5 metrics of one episode from a trace dict (keys as
    :meth:`constrained_envs.trace.Trace.arrays`; ``contact_f_n`` may be absent for a
    simulation without contact solver, see ``contact_collision_steps``).

    ``surface`` is the true physical surface for the clearance and collision
    columns (default ``task.surface``; a scenario's moved or tilted surface).
    ``reference`` is the task's reference at the trace's times when the caller
    holds it already (default: computed, ``task.reference_table(trace["t"])``).
    """
    with np.errstate(over="ignore"):  # the overflow-safe forms below handle an overflow
        out = _metrics(task, trace, surface, reference)
    # Not-applicable values are None (an empty CSV cell, NaN in pandas), so that two equal
    # episodes give equal dicts (NaN != NaN).
    return {k: (None if v != v else v) for k, v in out.items()}


def _metrics(task: Task, trace: dict[str, np.ndarray], surface: Any, reference: ReferenceTable | None
             ) -> dict[str, float]:
    """The metrics of :func:`episode_metrics` with NaN where not applicable."""
    t, q, f_n, tau = trace["t"], trace["q"], trace["f_n"], trace["tau"]
    n = len(t)
    ref = task.reference_table(t) if reference is None else reference
    x = task.tool_positions(q)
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
        out["out_of_contact_frac"] = _mean(f_n <= CONTACT_THRESHOLD)
    else:
        out.update({k: nan for k in ("force_err_rms", "force_err_max", "force_err_rms_post",
                                     "force_err_max_post", "out_of_contact_frac")})
    out["force_max"] = _max(f_n)  # a trace has at least its reset row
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
        out["constraint_violation_max"] = _max(np.abs(phi))
    else:
        out["constraint_violation_max"] = nan
    out["torque_rms"] = _rms(_row_norms(tau[1:])) if n > 1 else 0.0
    out["torque_saturation_frac"] = _mean(trace["saturated"][1:]) if n > 1 else 0.0
    out["chattering"] = _rescaled(_mean_step_change, tau[1:]) if n > 2 else 0.0
    return out


def _error_stats(name: str, err: np.ndarray, post: np.ndarray) -> dict[str, float]:
    """RMS and max of ``err``, and of its post-transient rows (NaN → None when the
    episode ended before the transient time: there is no post-transient error)."""
    tail = err[post]
    nan = float("nan")
    return {
        f"{name}_rms": _rms(err),
        f"{name}_max": _max(err),
        f"{name}_rms_post": _rms(tail) if len(tail) else nan,
        f"{name}_max_post": _max(tail) if len(tail) else nan,
    }


# The reductions as their ufuncs (``np.mean``, ``np.max`` and ``np.linalg.norm(axis=1)`` compute
# exactly these, through several Python layers: an episode's metrics are ~50 of them).
def _mean(x: np.ndarray) -> float:
    """``np.mean(x)`` (float64 accumulation, booleans counted)."""
    return float(np.add.reduce(x, axis=None, dtype=np.float64) / x.size)


def _max(x: np.ndarray) -> float:
    """``np.max(x)``."""
    return float(np.maximum.reduce(x, axis=None))


# Overflow-safe forms (a blow-up or an absurd torque limit must not make a metric inf): each
# is the plain numpy formula, bit for bit, unless that overflows on finite input (the caller
# ignores numpy's overflow warnings).
def _row_norms(a: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row of ``a`` (N×2), ``np.linalg.norm(a, axis=1)``; ``np.hypot``
    where the squares overflow."""
    out = np.sqrt(np.add.reduce(a * a, axis=1))
    inf = np.isinf(out)
    if inf.any():  # rare: only then look for finite rows whose squares overflowed
        over = inf & np.all(np.isfinite(a), axis=1)
        out[over] = np.hypot(a[over, 0], a[over, 1])
    return out


def _rescaled(f: Callable[[np.ndarray], float], x: np.ndarray) -> float:
    """``f(x)``, or ``m · f(x / m)`` (``m = max |x|``) when it overflows on finite ``x``;
    ``f`` is positively homogeneous of degree 1 (an RMS, a mean of norms)."""
    value = f(x)
    if math.isinf(value) and np.all(np.isfinite(x)):
        m = _max(np.abs(x))
        value = m * f(x / m)
    return value


def _rms(x: np.ndarray) -> float:
    """Root mean square of ``x`` (overflow-safe)."""
    return _rescaled(lambda y: math.sqrt(_mean(y * y)), x)


def _mean_step_change(tau: np.ndarray) -> float:
    """Mean ``|τ_k − τ_{k−1}|`` over consecutive rows of ``tau`` (N×2)."""
    return _mean(_row_norms(tau[1:] - tau[:-1]))
