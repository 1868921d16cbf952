"""Paper-reproduction experiments (SPEC §3–§4): runs, traces and derived numbers.

Every paper experiment is a list of :class:`Run` s: one controller with its
paper gains (``gain_set="paper"`` where the YAML file has labelled sets), the
task's parameter errors and durations, simulated

* ``ideal_rk4``: :func:`baselines.ideal_sim.simulate_ideal` (the papers' DAE;
  bilateral for WallPolish / CircleConstraint, free motion otherwise), the
  controller sampled at 1 kHz with its torque held and the plant integrated by
  RK4 over each period: the continuous-time system the papers' claims are
  about;
* ``ideal_euler``: the same DAE and controller with one semi-implicit Euler
  step per period, the integrator PyBullet uses (SPEC §6), and
* ``pybullet``: :class:`constrained_envs.env.ConstrainedArmEnv` with the
  controller as the prior and ``residual_scale=0`` (action zeros).

ideal-Euler vs PyBullet isolates contact and force sensing (same
integration); ideal-RK4 vs ideal-Euler isolates the integration (same
contact model).

:func:`execute` runs one :class:`Run`, saves its trace to
``traces/<experiment>_<controller>_<sim>.npz`` and returns the metrics row
(``constrained_envs.metrics.METRIC_COLUMNS`` computed by ``episode_metrics``
for both simulations), the derived numbers the claims need (:func:`derive`)
and a decimated trace for the figures. Claims, verdicts, figures and
REPORT.md live in :mod:`baselines.reproduction_report`.

Documented choices
------------------
* Ideal traces are converted to the env's trace format: ``force = -n f_n``
  with ``n = task.surface.gradient(p)`` (zeros without a surface),
  ``saturated`` False (the ideal simulation does not clip torques).
* The surfaces of the tasks are tool-centre surfaces (the env checks
  collisions with ``-φ(x) ≤ 0`` of the tool centre), so the ideal simulation is
  given ``tool_radius=0``; collisions of both simulations are taken from
  ``episode_metrics`` (``first_collision_time``, ``min_clearance``).
* PyBullet FineMotion runs use ``terminate_on_collision=False``.
* Identification (seed 000 Remark 3): ``slotine_li`` with its FreeMotion
  gains on ``FreeMotion`` with the WallPolish arm, error and torque limits,
  ``q_d,i = q0_i + a sin(ω_i t)`` around the WallPolish start posture (ω2 =
  1.3 ω1 so the joints are not in phase), started on the reference. The
  "best guess" is the mean of the final θ̂ over the runs (per simulation).
  Its use (experiment ``IdentifiedStart``): the constrained controllers on
  WallPolish (``parra_vega_force``, stable set) and FineMotion
  (``parra_vega_fine``, sliding) run twice, from the estimated model and from
  that best guess (gain ``initial_theta``), everything else equal.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from baselines import make_controller
from baselines.base import THETA_HAT_KEYS
from baselines.ideal_sim import DelayedForce, simulate_ideal
from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.metrics import METRIC_COLUMNS, episode_metrics
from constrained_envs.model.kinematics import forward_kinematics_batch
from constrained_envs.tasks import make_task

DT = 1e-3
#: Ideal simulations and their ``simulate_ideal`` integrator.
IDEAL_INTEGRATORS = {"ideal_rk4": "rk4", "ideal_euler": "euler"}
SIMS = (*IDEAL_INTEGRATORS, "pybullet")
#: Tasks whose ideal simulation is bilateral (the tool is held on the surface).
BILATERAL_TASKS = ("WallPolish", "CircleConstraint")
#: Identification grid: (amplitude rad, base frequency rad/s).
IDENT_GRID = ((0.3, 1.0), (0.3, 2.0), (0.6, 1.0), (0.6, 2.0))
#: Times (s) at which WallPolish errors are reported.
WALL_TIMES = (1.0, 2.0, 3.0)
#: Start time (s) after which FreeMotion's max |S_q| is taken (SPEC §3.3: 0.1–0.25 s reaching phase).
SQ_AFTER = 0.25
#: Window (s) of the exponential fit of log|Δq| (FreeMotion).
FIT_WINDOW = (1.0, 5.0)


@dataclass(frozen=True)
class Run:
    """One controller on one task in one simulation."""

    experiment: str
    label: str                 # controller label used in file names and tables
    controller: str
    task: str
    sim: str                   # one of SIMS
    gain_set: str | None = None
    overrides: dict[str, Any] = field(default_factory=dict)
    task_overrides: dict[str, Any] = field(default_factory=dict)
    delayed_force: bool = False  # ideal only: force sensed one physics step late
    duration: float | None = None  # None: the task's duration

    @property
    def key(self) -> str:
        return f"{self.experiment}_{self.label}_{self.sim}"


def _wall_ident_overrides(amplitude: float, frequency: float) -> dict[str, Any]:
    wall = make_task("WallPolish")
    q0, _ = wall.initial_state()
    arm = {k: getattr(wall.arm, k) for k in ("l1", "l2", "lc1", "lc2", "m1", "m2", "I1", "I2", "b1", "b2", "g")}
    return {
        "arm": arm, "model_error": dict(wall.config.model_error),
        "torque_limit": tuple(wall.config.torque_limit),
        "offset": tuple(float(v) for v in q0), "amplitude": (amplitude, amplitude),
        "frequency": (frequency, 1.3 * frequency), "phase": (0.0, 0.0),
        "initial_q": tuple(float(v) for v in q0),
    }


#: Follow-ups of the identification: (label, controller, task, gain set, overrides, task overrides).
IDENTIFIED_FOLLOW_UPS = (
    ("parra_vega_force_stable", "parra_vega_force", "WallPolish", "stable", {}, {}),
    ("parra_vega_fine_sliding", "parra_vega_fine", "FineMotion", None, {"stabilizer": "sliding"},
     {"terminate_on_collision": False}),
)


def identified_theta(results: list[dict[str, Any]], sim: str) -> list[float] | None:
    """Mean final θ̂ of the Identification runs of ``sim`` (seed 000 Remark 3's best guess)."""
    ends = [r["derived"]["theta_hat_end"] for r in results
            if r["run"].experiment == "Identification" and r["run"].sim == sim
            and "theta_hat_end" in r["derived"]]
    return np.mean(ends, axis=0).tolist() if ends else None


def identified_runs(results: list[dict[str, Any]]) -> list[Run]:
    """The IdentifiedStart runs: each follow-up from the model and from the identified θ̂."""
    runs = []
    for sim in SIMS:
        theta = identified_theta(results, sim)
        if theta is None:
            continue
        for label, ctrl, task, gain_set, ov, tov in IDENTIFIED_FOLLOW_UPS:
            runs.append(Run("IdentifiedStart", f"{label}_model", ctrl, task, sim, gain_set=gain_set,
                            overrides=dict(ov), task_overrides=dict(tov)))
            runs.append(Run("IdentifiedStart", f"{label}_identified", ctrl, task, sim, gain_set=gain_set,
                            overrides={**ov, "initial_theta": tuple(theta)}, task_overrides=dict(tov)))
    return runs


def experiment_runs() -> dict[str, list[Run]]:
    """Every paper experiment and its runs (both simulations)."""
    exps: dict[str, list[Run]] = {}

    def both(exp, label, ctrl, task, **kw):
        return [Run(exp, label, ctrl, task, sim, **kw) for sim in SIMS]

    pt = []
    pt += both("PayloadTracking", "pd", "pd", "PayloadTracking")
    pt += both("PayloadTracking", "pd_ff", "pd_ff", "PayloadTracking")
    pt += both("PayloadTracking", "adaptive_nosliding", "slotine_li", "PayloadTracking",
               overrides={"sliding": False})
    pt += both("PayloadTracking", "slotine_li", "slotine_li", "PayloadTracking")
    exps["PayloadTracking"] = pt
    exps["PayloadSines"] = both("PayloadSines", "slotine_li", "slotine_li", "PayloadTracking",
                                task_overrides={"reference": "sum_of_sines"})
    exps["PayloadLine"] = both("PayloadLine", "slotine_li_cartesian", "slotine_li", "PayloadTracking",
                               overrides={"space": "cartesian"}, task_overrides={"reference": "line"})
    ident = []
    for a, w in IDENT_GRID:
        ident += both("Identification", f"slotine_li_a{a:g}_w{w:g}", "slotine_li", "FreeMotion",
                      task_overrides=_wall_ident_overrides(a, w))
    exps["Identification"] = ident
    exps["FreeMotion"] = (both("FreeMotion", "parra_vega_free", "parra_vega_free", "FreeMotion")
                          + both("FreeMotion", "slotine_li", "slotine_li", "FreeMotion"))
    wp = both("WallPolish", "parra_vega_force_paper", "parra_vega_force", "WallPolish", gain_set="paper")
    wp.append(Run("WallPolish", "parra_vega_force_paper_delayedforce", "parra_vega_force", "WallPolish",
                  "ideal_rk4", gain_set="paper", delayed_force=True))
    wp += both("WallPolish", "parra_vega_force_stable", "parra_vega_force", "WallPolish", gain_set="stable")
    exps["WallPolish"] = wp
    exps["CircleConstraint"] = both("CircleConstraint", "su_stepanenko", "su_stepanenko", "CircleConstraint")
    fm = []
    for label, ctrl, ov in (("parra_vega_fine_sliding", "parra_vega_fine", {"stabilizer": "sliding"}),
                            ("parra_vega_fine_baumgarte", "parra_vega_fine", {"stabilizer": "baumgarte"}),
                            ("computed_torque", "computed_torque", {}),
                            ("slotine_li", "slotine_li", {})):
        fm += both("FineMotion", label, ctrl, "FineMotion", overrides=ov,
                   task_overrides={"terminate_on_collision": False})
    exps["FineMotion"] = fm
    return exps


# --- running -------------------------------------------------------------------------------
class _Recorder:
    """Controller wrapper that records ``signals()`` after every ``torque`` call (PyBullet runs)."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.rows: list[dict[str, float]] = []

    @property
    def gains(self) -> Any:
        return getattr(self.inner, "gains", None)

    def reset(self, context: Any) -> None:
        self.rows = []
        self.inner.reset(context)

    def torque(self, measurement: Any, reference: Any) -> np.ndarray:
        u = self.inner.torque(measurement, reference)
        self.rows.append(self.inner.signals())
        return u

    def signals(self) -> dict[str, float]:
        return self.inner.signals()


def _stack_signals(rows: list[dict[str, float]]) -> dict[str, np.ndarray]:
    keys = sorted({k for r in rows for k in r})
    return {k: np.array([r.get(k, math.nan) for r in rows], dtype=float) for k in keys}


def _make_task(run: Run):
    ov = dict(run.task_overrides)
    if run.duration is not None:
        ov["duration"] = run.duration
    return make_task(run.task, **ov)


def simulate(run: Run) -> tuple[Any, dict[str, np.ndarray], dict[str, np.ndarray], dict[str, Any]]:
    """(task, env-format trace, signals per physics step, extra) of one run."""
    task = _make_task(run)
    ctrl = make_controller(run.controller, task=run.task, gain_set=run.gain_set, **run.overrides)
    extra: dict[str, Any] = {}
    if run.sim not in SIMS:
        raise ValueError(f"Run.sim must be one of {list(SIMS)}, got {run.sim!r}")
    if run.delayed_force and run.sim not in IDEAL_INTEGRATORS:
        raise ValueError(f"Run.delayed_force needs an ideal simulation, got sim {run.sim!r}")
    if run.sim in IDEAL_INTEGRATORS:
        if run.delayed_force:
            ctrl = DelayedForce(ctrl)
        q0, dq0 = task.initial_state()
        bil = run.task in BILATERAL_TASKS
        tr = simulate_ideal(task.arm, task.surface, ctrl,
                            task.context(DT), task.reference, q0, dq0, task.config.duration, dt=DT,
                            bilateral=bil, tool_radius=0.0, integrator=IDEAL_INTEGRATORS[run.sim])
        n = len(tr["t"])
        if task.surface is not None:
            normals = np.array([task.surface.gradient(p) for p in tr["x"]])
            force = -normals * tr["f_n"][:, None]
        else:
            force = np.zeros((n, 2))
        trace = {"t": tr["t"], "q": tr["q"], "dq": tr["dq"], "force": force,
                 "f_n": tr["f_n"] if bil else np.zeros(n), "tau": tr["tau"],
                 "saturated": np.zeros(n, dtype=bool)}
        signals = tr["signals"]
        extra["diverged"] = bool(tr["diverged"])
        extra["termination"] = "diverged" if extra["diverged"] else "time_limit"
    else:
        rec = _Recorder(ctrl)
        env = ConstrainedArmEnv(task, prior=rec, residual_scale=0.0, record_trace=True)
        env.reset(seed=0)
        info: dict[str, Any] = {}
        done = False
        while not done:
            _, _, term, trunc, info = env.step(np.zeros(2))
            done = term or trunc
        env.close()
        trace = info["trace"]
        # trace row k >= 1 is after the prior call k-1; align signals to rows (row 0: NaN).
        sig = _stack_signals(rec.rows)
        n = len(trace["t"])
        signals = {}
        for k, v in sig.items():
            col = np.full(n, np.nan)
            m = min(len(v), n - 1)
            col[1:1 + m] = v[:m]
            signals[k] = col
        extra["termination"] = info.get("termination") or "time_limit"
        extra["diverged"] = extra["termination"] == "unstable"
    return task, trace, signals, extra


def theta_hat(signals: dict[str, np.ndarray]) -> np.ndarray | None:
    """θ̂ per step (n, 7) from a controller's signals (keys ``THETA_HAT_KEYS``)."""
    if all(k in signals for k in THETA_HAT_KEYS):
        return np.stack([signals[k] for k in THETA_HAT_KEYS], axis=1)
    return None


def _first_finite_row(a: np.ndarray) -> int:
    ok = np.flatnonzero(np.all(np.isfinite(a), axis=1))
    return int(ok[0]) if len(ok) else 0


def _last_finite_row(a: np.ndarray) -> int:
    ok = np.flatnonzero(np.all(np.isfinite(a), axis=1))
    return int(ok[-1]) if len(ok) else len(a) - 1


def _at(t: np.ndarray, y: np.ndarray, when: float) -> float:
    if len(t) == 0 or when > t[-1] + 1e-9:
        return math.nan
    return float(y[int(np.argmin(np.abs(t - when)))])


def _absmax(y: np.ndarray) -> float:
    y = y[np.isfinite(y)]
    return float(np.max(np.abs(y))) if len(y) else math.nan


def derive(run: Run, task: Any, trace: dict[str, np.ndarray], signals: dict[str, np.ndarray]) -> dict[str, Any]:
    """Numbers the claims need, computed from the full-rate trace."""
    t, q = trace["t"], trace["q"]
    ref = task.reference_table(t)
    x, _, _ = forward_kinematics_batch(task.arm, q, np.zeros_like(q), np.zeros_like(q))
    dq_err = q - ref.q
    jerr = np.linalg.norm(dq_err, axis=1)
    d: dict[str, Any] = {"t_end": float(t[-1])}
    d["joint_err_max_deg"] = float(np.degrees(np.max(jerr)))
    d["joint_err_componentwise_max_deg"] = float(np.degrees(np.max(np.abs(dq_err))))
    d["joint_err_final_rad"] = float(jerr[-1])
    d["task_err_componentwise_max"] = float(np.max(np.abs(x - ref.x)))
    th = theta_hat(signals)
    true = task.arm.theta()
    if th is not None:
        i0, i1 = _first_finite_row(th), _last_finite_row(th)
        # θ̂(0): the estimated model, except parra_vega_free (zero start: first recorded row,
        # which is after one update step).
        start = th[i0] if run.controller == "parra_vega_free" else task.estimated_arm.theta()
        th = th.copy()
        th[i0] = start
        d["theta_true"] = true.tolist()
        d["theta_hat_start"] = th[i0].tolist()
        d["theta_hat_end"] = th[i1].tolist()
        d["theta_err_start"] = np.abs(th[i0] - true).tolist()
        d["theta_err_end"] = np.abs(th[i1] - true).tolist()
        lc2 = task.arm.lc2
        d["m2_hat_start"] = float(th[i0, 4] / lc2)
        d["m2_hat_end"] = float(th[i1, 4] / lc2)
        d["m2_true"] = float(task.arm.m2)
    exp = run.experiment
    if exp == "FreeMotion":
        sel = (t >= FIT_WINDOW[0]) & (t <= FIT_WINDOW[1]) & (jerr > 0)
        if np.count_nonzero(sel) > 10:
            slope = np.polyfit(t[sel], np.log(jerr[sel]), 1)[0]
            d["conv_rate"] = float(-slope)
        d["joint_err_at_2s_deg"] = float(np.degrees(_at(t, jerr, 2.0)))
        if "S_q1" in signals:
            late = t > SQ_AFTER
            d["max_abs_Sq_after"] = max(_absmax(signals["S_q1"][late]), _absmax(signals["S_q2"][late]))
            d["max_abs_Sq_all"] = max(_absmax(signals["S_q1"]), _absmax(signals["S_q2"]))
    if exp == "WallPolish":
        dz = np.abs(x[:, 1] - ref.x[:, 1])
        df = np.abs(trace["f_n"] - ref.f_d)
        d["dz0"] = float(dz[0])
        for w in WALL_TIMES:
            d[f"dz_{w:g}s"] = _at(t, dz, w)
            d[f"df_{w:g}s"] = _at(t, df, w)
        d["dz_final"], d["df_final"] = float(dz[-1]), float(df[-1])
        d["completed"] = bool(abs(t[-1] - task.config.duration) < 2 * DT + 1e-9)
        for key in ("S_qp", "S_qF"):
            if key in signals:
                d[f"max_abs_{key}"] = _absmax(signals[key])
    if exp == "CircleConstraint":
        post = t >= 1.0
        d["q1_err_max_deg"] = float(np.degrees(np.max(np.abs(dq_err[:, 0]))))
        fe = np.abs(trace["f_n"] - ref.f_d)
        d["force_err_max_after1s"] = float(np.max(fe[post])) if np.any(post) else math.nan
        d["force_err_max_after1s_paper_units"] = float(task.to_paper_units(d["force_err_max_after1s"]))
    return d


def run_completed(row: dict[str, Any] | None) -> bool:
    """True when a run's metrics row reached the time limit without diverging."""
    return bool(row) and row["termination"] == "time_limit" and not row["diverged"]


def execute(run: Run, out_dir: str | Path, decimate: int = 10) -> dict[str, Any]:
    """Run, save the trace npz, return metrics row + derived numbers + decimated trace."""
    t0 = time.perf_counter()
    task, trace, signals, extra = simulate(run)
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
    x, _, _ = forward_kinematics_batch(task.arm, trace["q"], np.zeros_like(trace["q"]), np.zeros_like(trace["q"]))
    s = slice(None, None, decimate)
    th = theta_hat(signals)
    plot = {
        "t": trace["t"][s], "joint_err": np.linalg.norm(trace["q"] - ref.q, axis=1)[s],
        "task_err": np.linalg.norm(x - ref.x, axis=1)[s], "f_n": trace["f_n"][s], "f_d": ref.f_d[s],
        "tau": trace["tau"][s],
        "theta_hat": th[s] if th is not None else None,
        "theta_true": task.arm.theta(),
        "sliding": {k: v[s] for k, v in signals.items()
                    if k in ("S_qp", "S_qF", "S_q1", "S_q2", "s1", "s2", "S1", "S2", "S_cs")},
        "clearance": (-task.surface.surface_values(x))[s] if task.surface is not None else None,
    }
    row = {"experiment": run.experiment, "controller": run.label, "gain_set": run.gain_set or "default",
           "simulation": run.sim + ("+delayed_force" if run.delayed_force else ""),
           **{k: metrics[k] for k in METRIC_COLUMNS},
           "termination": extra["termination"], "diverged": extra["diverged"], "wall_s": round(wall, 2)}
    return {"run": run, "row": row, "derived": derived, "plot": plot}
