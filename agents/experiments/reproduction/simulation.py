"""Simulate one :class:`~agents.experiments.reproduction.runs.Run`: its trace, metrics row and derived numbers.

:func:`execute` runs one run (:func:`simulate`), saves its full-rate trace to
``traces/<run.key>.npz`` and returns a :class:`RunResult`: the ``metrics.csv``
row (``constrained_envs.metrics.METRIC_COLUMNS`` computed by
``episode_metrics`` for every simulation alike), the derived numbers the
claims need (:func:`~agents.experiments.reproduction.derived.derive`) and a
decimated trace for the figures. How ideal traces are made comparable with
PyBullet's: :data:`SIMULATION_CHOICES`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.experiments.reproduction.derived import derive, theta_hat
from agents.experiments.reproduction.runs import BILATERAL_TASKS, IDEAL_INTEGRATORS, SIMS, Run
from baselines import make_controller
from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.env_options import DEFAULT_SIM_HZ
from constrained_envs.ideal_plant import DelayedForce, simulate_ideal
from constrained_envs.metrics import METRIC_COLUMNS, episode_metrics
from constrained_envs.model.kinematics import tool_positions
from constrained_envs.tasks import Task, make_task

#: Physics step (s) of every simulation: the env's default ``sim_hz`` (1 kHz, the papers' sampling).
DT = 1.0 / DEFAULT_SIM_HZ
#: Controller signals drawn as sliding surfaces in the figures.
SLIDING_SIGNALS = ("S_qp", "S_qF", "S_q1", "S_q2", "s1", "s2", "S1", "S2", "S_cs")
#: Columns of ``metrics.csv``.
CSV_COLUMNS = ("experiment", "controller", "gain_set", "simulation", *METRIC_COLUMNS, "termination", "diverged",
               "wall_s")

#: How the simulations are made comparable (REPORT.md, "Documented choices").
SIMULATION_CHOICES = (
    "Ideal traces are converted to the env's trace format: `force = -n f_n` with `n = task.surface.gradient(p)` "
    "(zeros without a surface), `saturated` False (the ideal simulation does not clip torques).",
    "The ideal simulations apply the controller's torque unclipped; PyBullet clips it to the task's torque "
    "limit (see `torque_saturation_frac` in metrics.csv: e.g. computed torque on FineMotion).",
    "The surfaces of the tasks are tool-centre surfaces (the env checks collisions with `-φ(x) ≤ 0` of the "
    "tool centre), so the ideal simulation is given `tool_radius=0`; collisions of every simulation are taken "
    "from `episode_metrics` (`first_collision_time`, `min_clearance`).",
    "PyBullet runs end early on the env's terminations (force limit, unstable, workspace).",
)


@dataclass(frozen=True)
class RunResult:
    """What :func:`execute` returns for one run.

    ``row``: the ``metrics.csv`` row (keys :data:`CSV_COLUMNS`); ``derived``: the numbers the claims
    read (:func:`~agents.experiments.reproduction.derived.derive`); ``plot``: the decimated trace of
    the figures.
    """

    run: Run
    row: dict[str, Any]
    derived: dict[str, Any]
    plot: dict[str, Any]

    @property
    def completed(self) -> bool:
        """True when the run reached its time limit without diverging."""
        return run_completed(self.row)


def run_completed(row: dict[str, Any] | None) -> bool:
    """True when a run's metrics row reached the time limit without diverging."""
    return bool(row) and row["termination"] == "time_limit" and not row["diverged"]


class _Recorder:
    """Controller wrapper that records ``signals()`` after every ``torque`` call (PyBullet runs)."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.rows: list[dict[str, float]] = []

    def reset(self, context: Any) -> None:
        self.rows = []
        self.inner.reset(context)

    def torque(self, measurement: Any, reference: Any) -> np.ndarray:
        u = self.inner.torque(measurement, reference)
        self.rows.append(self.inner.signals())
        return u

    def signals(self) -> dict[str, float]:
        return self.inner.signals()


def _make_task(run: Run) -> Task:
    overrides = dict(run.task_overrides)
    if run.duration is not None:
        overrides["duration"] = run.duration
    return make_task(run.task, **overrides)


def _simulate_ideal(run: Run, task: Task, ctrl: Any) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], str]:
    """(env-format trace, signals per physics step, termination) of an ideal simulation."""
    if run.delayed_force:
        ctrl = DelayedForce(ctrl)
    q0, dq0 = task.initial_state()
    bilateral = run.task in BILATERAL_TASKS
    tr = simulate_ideal(task.arm, task.surface, ctrl, task.context(DT), task.reference, q0, dq0,
                        task.config.duration, dt=DT, bilateral=bilateral, tool_radius=0.0,
                        integrator=IDEAL_INTEGRATORS[run.sim])
    n = len(tr["t"])
    if task.surface is not None:
        force = -np.array([task.surface.gradient(p) for p in tr["x"]]) * tr["f_n"][:, None]
    else:
        force = np.zeros((n, 2))
    trace = {"t": tr["t"], "q": tr["q"], "dq": tr["dq"], "force": force,
             "f_n": tr["f_n"] if bilateral else np.zeros(n), "tau": tr["tau"],
             "saturated": np.zeros(n, dtype=bool)}
    return trace, tr["signals"], "diverged" if tr["diverged"] else "time_limit"


def _simulate_pybullet(task: Task, ctrl: Any) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], str]:
    """(trace, signals aligned to the trace rows, termination) of the env with ``ctrl`` as its prior."""
    rec = _Recorder(ctrl)
    env = ConstrainedArmEnv(task, prior=rec, residual_scale=0.0, record_trace=True)
    env.reset(seed=0)
    info: dict[str, Any] = {}
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(2))
        done = terminated or truncated
    env.close()
    trace = info["trace"]
    # trace row k >= 1 is after the prior call k-1; align signals to rows (row 0: NaN).
    n = len(trace["t"])
    keys = sorted({k for r in rec.rows for k in r})
    signals = {}
    for k in keys:
        v = np.array([r.get(k, math.nan) for r in rec.rows], dtype=float)
        col = np.full(n, np.nan)
        m = min(len(v), n - 1)
        col[1:1 + m] = v[:m]
        signals[k] = col
    return trace, signals, info.get("termination") or "time_limit"


def simulate(run: Run) -> tuple[Task, dict[str, np.ndarray], dict[str, np.ndarray], str]:
    """(task, env-format trace, signals per physics step, termination) of one run.

    The termination is ``time_limit``, ``diverged`` (ideal) or the env's (PyBullet).
    """
    if run.sim not in SIMS:
        raise ValueError(f"Run.sim must be one of {list(SIMS)}, got {run.sim!r}")
    if run.delayed_force and run.sim not in IDEAL_INTEGRATORS:
        raise ValueError(f"Run.delayed_force needs an ideal simulation, got sim {run.sim!r}")
    task = _make_task(run)
    ctrl = make_controller(run.controller, task=run.task, gain_set=run.gain_set, **run.overrides)
    if run.sim in IDEAL_INTEGRATORS:
        return task, *_simulate_ideal(run, task, ctrl)
    return task, *_simulate_pybullet(task, ctrl)


def _plot_trace(task: Task, trace: dict[str, np.ndarray], signals: dict[str, np.ndarray], ref: Any,
                decimate: int) -> dict[str, Any]:
    """Every ``decimate``-th row of what the figures draw."""
    x = tool_positions(task.arm, trace["q"])
    s = slice(None, None, decimate)
    th = theta_hat(signals)
    return {
        "t": trace["t"][s], "joint_err": np.linalg.norm(trace["q"] - ref.q, axis=1)[s],
        "task_err": np.linalg.norm(x - ref.x, axis=1)[s], "f_n": trace["f_n"][s], "f_d": ref.f_d[s],
        "tau": trace["tau"][s],
        "theta_hat": th[s] if th is not None else None,
        "theta_true": task.arm.theta(),
        "sliding": {k: v[s] for k, v in signals.items() if k in SLIDING_SIGNALS},
        "clearance": (-task.surface.surface_values(x))[s] if task.surface is not None else None,
    }


def execute(run: Run, out_dir: str | Path, decimate: int = 10) -> RunResult:
    """Simulate ``run``, save its trace to ``<out_dir>/traces/<run.key>.npz``, return its :class:`RunResult`."""
    t0 = time.perf_counter()
    task, trace, signals, termination = simulate(run)
    wall = time.perf_counter() - t0
    metrics = episode_metrics(task, trace)
    derived = derive(run, task, trace, signals)
    out = Path(out_dir) / "traces"
    out.mkdir(parents=True, exist_ok=True)
    ref = task.reference_table(trace["t"])
    arrays = {k: np.asarray(v) for k, v in trace.items()}
    arrays.update({"q_d": ref.q, "x_d": ref.x, "f_d": ref.f_d})
    arrays.update({f"sig_{k}": v for k, v in signals.items()})
    np.savez_compressed(out / f"{run.key}.npz", **arrays)
    diverged = termination in ("diverged", "unstable")  # ideal: the DAE blew up; PyBullet: the env's `unstable`
    row = {"experiment": run.experiment, "controller": run.label, "gain_set": run.gain_set or "default",
           "simulation": run.simulation, **{k: metrics[k] for k in METRIC_COLUMNS},
           "termination": termination, "diverged": diverged, "wall_s": round(wall, 2)}
    return RunResult(run, row, derived, _plot_trace(task, trace, signals, ref, decimate))


__all__ = ["CSV_COLUMNS", "DT", "SIMULATION_CHOICES", "RunResult", "execute", "run_completed", "simulate"]
