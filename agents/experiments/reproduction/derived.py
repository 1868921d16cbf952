"""The numbers the claims read, derived from a run's full-rate trace and its controller's signals.

:func:`derive` returns a flat dict per run: joint and task errors for every
run; the parameter estimates θ̂ (start, end, error to the true θ, m̂2) for
controllers that adapt them; and per experiment the quantities its claims
need (FreeMotion: the convergence rate over :data:`FIT_WINDOW` and max |S_q|
after :data:`SQ_AFTER`; WallPolish: |Δz| and |Δf| at :data:`WALL_TIMES`;
CircleConstraint: errors after the task's transient). What ``θ̂(0)`` is:
:data:`DERIVED_CHOICES`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from agents.experiments.reproduction.runs import Run
from baselines.base import THETA_HAT_KEYS
from constrained_envs.model.kinematics import tool_positions
from constrained_envs.tasks import Task

#: Times (s) at which WallPolish errors are reported; the convergence claim is judged at the last.
WALL_TIMES = (1.0, 2.0, 3.0)
#: Start time (s) after which FreeMotion's max |S_q| is taken (SPEC §3.3: 0.1–0.25 s reaching phase).
SQ_AFTER = 0.25
#: Window (s) of the exponential fit of log|Δq| (FreeMotion).
FIT_WINDOW = (1.0, 5.0)
#: Time (s) at which FreeMotion's joint error is shown beside its convergence rate.
FREE_ERROR_AT = 2.0

#: How the estimates are read (REPORT.md, "Documented choices").
DERIVED_CHOICES = (
    "`θ̂(0)` in the tables is the task's estimated model (parra_vega_free: its first recorded estimate, "
    "started at zero). Identification: the best guess is the mean of the final θ̂ over the runs.",
)


def theta_hat(signals: dict[str, np.ndarray]) -> np.ndarray | None:
    """θ̂ per step (n, 7) from a controller's signals (keys ``THETA_HAT_KEYS``), or ``None``."""
    if all(k in signals for k in THETA_HAT_KEYS):
        return np.stack([signals[k] for k in THETA_HAT_KEYS], axis=1)
    return None


def _finite_rows(a: np.ndarray) -> tuple[int, int]:
    """Indices of the first and last all-finite rows (0 and the last row when there is none)."""
    ok = np.flatnonzero(np.all(np.isfinite(a), axis=1))
    return (int(ok[0]), int(ok[-1])) if len(ok) else (0, len(a) - 1)


def _at(t: np.ndarray, y: np.ndarray, when: float) -> float:
    if len(t) == 0 or when > t[-1] + 1e-9:
        return math.nan
    return float(y[int(np.argmin(np.abs(t - when)))])


def _absmax(y: np.ndarray) -> float:
    y = y[np.isfinite(y)]
    return float(np.max(np.abs(y))) if len(y) else math.nan


def _estimates(run: Run, task: Task, th: np.ndarray) -> dict[str, Any]:
    """θ̂ at start and end, their errors to the true θ and m̂2 = θ̂5 / lc2 (kg)."""
    true = task.arm.theta()
    i0, i1 = _finite_rows(th)
    # θ̂(0): the estimated model, except parra_vega_free (zero start: first recorded row,
    # which is after one update step).
    start = th[i0] if run.controller == "parra_vega_free" else task.estimated_arm.theta()
    th = th.copy()
    th[i0] = start
    lc2 = task.arm.lc2
    return {
        "theta_true": true.tolist(), "theta_hat_start": th[i0].tolist(), "theta_hat_end": th[i1].tolist(),
        "theta_err_start": np.abs(th[i0] - true).tolist(), "theta_err_end": np.abs(th[i1] - true).tolist(),
        "m2_hat_start": float(th[i0, 4] / lc2), "m2_hat_end": float(th[i1, 4] / lc2),
    }


def _free_motion(t: np.ndarray, jerr: np.ndarray, signals: dict[str, np.ndarray]) -> dict[str, Any]:
    d: dict[str, Any] = {}
    sel = (t >= FIT_WINDOW[0]) & (t <= FIT_WINDOW[1]) & (jerr > 0)
    if np.count_nonzero(sel) > 10:
        d["conv_rate"] = float(-np.polyfit(t[sel], np.log(jerr[sel]), 1)[0])
    d["joint_err_at_deg"] = float(np.degrees(_at(t, jerr, FREE_ERROR_AT)))
    if "S_q1" in signals:
        late = t > SQ_AFTER
        d["max_abs_Sq_after"] = max(_absmax(signals["S_q1"][late]), _absmax(signals["S_q2"][late]))
    return d


def _wall_polish(t: np.ndarray, dz: np.ndarray, df: np.ndarray, signals: dict[str, np.ndarray]) -> dict[str, Any]:
    d: dict[str, Any] = {"dz0": float(dz[0])}
    for w in WALL_TIMES:
        d[f"dz_{w:g}s"] = _at(t, dz, w)
        d[f"df_{w:g}s"] = _at(t, df, w)
    d["dz_final"], d["df_final"] = float(dz[-1]), float(df[-1])
    for key in ("S_qp", "S_qF"):
        if key in signals:
            d[f"max_abs_{key}"] = _absmax(signals[key])
    return d


def derive(run: Run, task: Task, trace: dict[str, np.ndarray], signals: dict[str, np.ndarray]) -> dict[str, Any]:
    """Numbers the claims need, computed from the full-rate trace (every physics step)."""
    t, q = trace["t"], trace["q"]
    ref = task.reference_table(t)
    x = tool_positions(task.arm, q)
    dq_err = q - ref.q
    jerr = np.linalg.norm(dq_err, axis=1)
    d: dict[str, Any] = {
        "t_end": float(t[-1]),
        "joint_err_componentwise_max_deg": float(np.degrees(np.max(np.abs(dq_err)))),
        "joint_err_final_rad": float(jerr[-1]),
        "task_err_componentwise_max": float(np.max(np.abs(x - ref.x))),
    }
    th = theta_hat(signals)
    if th is not None:
        d.update(_estimates(run, task, th))
    if run.experiment == "FreeMotion":
        d.update(_free_motion(t, jerr, signals))
    if run.experiment == "WallPolish":
        d.update(_wall_polish(t, np.abs(x[:, 1] - ref.x[:, 1]), np.abs(trace["f_n"] - ref.f_d), signals))
    if run.experiment == "CircleConstraint":
        post = t >= task.config.transient_time
        d["q1_err_max_deg"] = float(np.degrees(np.max(np.abs(dq_err[:, 0]))))
        fe = np.abs(trace["f_n"] - ref.f_d)
        d["force_err_max_post"] = float(np.max(fe[post])) if np.any(post) else math.nan
        d["force_err_max_post_paper_units"] = float(task.to_paper_units(d["force_err_max_post"]))
    return d


__all__ = ["DERIVED_CHOICES", "FIT_WINDOW", "FREE_ERROR_AT", "SQ_AFTER", "WALL_TIMES", "derive", "theta_hat"]
