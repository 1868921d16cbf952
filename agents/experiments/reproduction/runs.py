"""The papers' experiments as runs: controller, gains, task and simulation of each (SPEC §4).

Every paper experiment is a list of :class:`Run` s: one controller with its
paper gains (``gain_set="paper"`` where the YAML file has labelled sets), the
task's parameter errors and durations, simulated three ways (:data:`SIMS`):

* ``ideal_rk4``: :func:`constrained_envs.ideal_plant.simulate_ideal` (the papers' DAE;
  bilateral for :data:`BILATERAL_TASKS`, free motion otherwise), the
  controller sampled at ``sim_hz`` with its torque held and the plant
  integrated by RK4 over each period: the continuous-time system the papers'
  claims are about;
* ``ideal_euler``: the same DAE and controller with one semi-implicit Euler
  step per period, the integrator PyBullet uses (SPEC §6);
* ``pybullet``: :class:`constrained_envs.env.ConstrainedArmEnv` with the
  controller as the prior and ``residual_scale=0`` (action zeros).

ideal-Euler vs PyBullet isolates contact and force sensing (same
integration); ideal-RK4 vs ideal-Euler isolates the integration (same
contact model). The identification and its follow-up (seed 000 Remark 3) are
described in :data:`RUN_CHOICES`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from constrained_envs.tasks import make_task

#: Ideal simulations and their ``simulate_ideal`` integrator.
IDEAL_INTEGRATORS = {"ideal_rk4": "rk4", "ideal_euler": "euler"}
SIMS = (*IDEAL_INTEGRATORS, "pybullet")
#: Tasks whose ideal simulation is bilateral (the tool is held on the surface).
BILATERAL_TASKS = ("WallPolish", "CircleConstraint")
#: Identification grid: (amplitude rad, base frequency rad/s); joint 2 runs at 1.3 × the base frequency.
IDENT_GRID = ((0.3, 1.0), (0.3, 2.0), (0.6, 1.0), (0.6, 2.0))
IDENT_FREQUENCY_RATIO = 1.3
#: Arm fields copied from WallPolish into the identification task.
_ARM_FIELDS = ("l1", "l2", "lc1", "lc2", "m1", "m2", "I1", "I2", "b1", "b2", "g")
#: FineMotion runs go on after a collision (the claims are about when it collides).
_NO_COLLISION_STOP = {"terminate_on_collision": False}

#: The choices the run definitions make (REPORT.md, "Documented choices").
RUN_CHOICES = (
    "PyBullet FineMotion runs use `terminate_on_collision=False`, but the force limit still ends them.",
    "Identification (seed 000 Remark 3): `slotine_li` with its FreeMotion gains on `FreeMotion` with the "
    "WallPolish arm, error and torque limits, `q_d,i = q0_i + a sin(ω_i t)` around the WallPolish start "
    f"posture (ω2 = {IDENT_FREQUENCY_RATIO:g} ω1 so the joints are not in phase), started on the reference. "
    "The \"best guess\" is the mean of the final θ̂ over the runs (per simulation). Its use (experiment "
    "`IdentifiedStart`): the constrained controllers on WallPolish (`parra_vega_force`, stable set) and "
    "FineMotion (`parra_vega_fine`, sliding) run twice, from the estimated model and from that best guess "
    "(gain `initial_theta`), everything else equal.",
)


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
        """File stem of the run's trace (``traces/<key>.npz``)."""
        return f"{self.experiment}_{self.label}_{self.sim}"

    @property
    def simulation(self) -> str:
        """The ``simulation`` column of ``metrics.csv``: ``sim``, with ``+delayed_force`` when so."""
        return self.sim + ("+delayed_force" if self.delayed_force else "")


@dataclass(frozen=True)
class FollowUp:
    """A constrained controller started from the identified θ̂ and from the model (experiment IdentifiedStart)."""

    label: str
    controller: str
    task: str
    gain_set: str | None
    overrides: dict[str, Any]
    task_overrides: dict[str, Any]

    def runs(self, sim: str, theta: Sequence[float]) -> list[Run]:
        """The run from the estimated model and the run from ``theta`` (gain ``initial_theta``)."""
        common = {"gain_set": self.gain_set, "task_overrides": dict(self.task_overrides)}
        return [Run("IdentifiedStart", f"{self.label}_model", self.controller, self.task, sim,
                    overrides=dict(self.overrides), **common),
                Run("IdentifiedStart", f"{self.label}_identified", self.controller, self.task, sim,
                    overrides={**self.overrides, "initial_theta": tuple(theta)}, **common)]


#: The follow-ups of the identification, in report order.
IDENTIFIED_FOLLOW_UPS = (
    FollowUp("parra_vega_force_stable", "parra_vega_force", "WallPolish", "stable", {}, {}),
    FollowUp("parra_vega_fine_sliding", "parra_vega_fine", "FineMotion", None, {"stabilizer": "sliding"},
             _NO_COLLISION_STOP),
)


def identification_label(amplitude: float, frequency: float) -> str:
    return f"slotine_li_a{amplitude:g}_w{frequency:g}"


#: Labels of the identification runs, in run order.
IDENTIFICATION_LABELS = tuple(identification_label(a, w) for a, w in IDENT_GRID)


def _wall_ident_overrides(amplitude: float, frequency: float) -> dict[str, Any]:
    wall = make_task("WallPolish")
    q0, _ = wall.initial_state()
    return {
        "arm": {k: getattr(wall.arm, k) for k in _ARM_FIELDS}, "model_error": dict(wall.config.model_error),
        "torque_limit": tuple(wall.config.torque_limit),
        "offset": tuple(float(v) for v in q0), "amplitude": (amplitude, amplitude),
        "frequency": (frequency, IDENT_FREQUENCY_RATIO * frequency), "phase": (0.0, 0.0),
        "initial_q": tuple(float(v) for v in q0),
    }


def mean_final_theta(derived: Sequence[dict[str, Any] | None]) -> np.ndarray | None:
    """Mean final θ̂ over the runs that have estimates (seed 000 Remark 3's best guess), or ``None``."""
    ends = [d["theta_hat_end"] for d in derived if d and "theta_hat_end" in d]
    return np.mean(ends, axis=0) if ends else None


def identification_estimates(derived: Sequence[dict[str, Any] | None]) -> dict[str, Any] | None:
    """The first identification run's estimates with the mean final θ̂ of all as the end, or ``None``."""
    ds = [d for d in derived if d and "theta_hat_end" in d]
    theta = mean_final_theta(ds)
    if theta is None:
        return None
    return {**ds[0], "theta_hat_end": theta.tolist(),
            "theta_err_end": np.abs(theta - np.array(ds[0]["theta_true"])).tolist()}


def identified_runs(results: Sequence[Any]) -> list[Run]:
    """The IdentifiedStart runs: each follow-up from the model and from the identified θ̂ of its simulation.

    ``results`` are :class:`~agents.experiments.reproduction.simulation.RunResult` s.
    """
    runs = []
    for sim in SIMS:
        theta = mean_final_theta([r.derived for r in results
                                  if r.run.experiment == "Identification" and r.run.sim == sim])
        if theta is None:
            continue
        for follow_up in IDENTIFIED_FOLLOW_UPS:
            runs += follow_up.runs(sim, theta.tolist())
    return runs


def experiment_runs() -> dict[str, list[Run]]:
    """Every paper experiment and its runs (each in every simulation of :data:`SIMS`)."""
    def every_sim(exp: str, label: str, ctrl: str, task: str, **kw: Any) -> list[Run]:
        return [Run(exp, label, ctrl, task, sim, **kw) for sim in SIMS]

    exps: dict[str, list[Run]] = {}
    exps["PayloadTracking"] = [
        *every_sim("PayloadTracking", "pd", "pd", "PayloadTracking"),
        *every_sim("PayloadTracking", "pd_ff", "pd_ff", "PayloadTracking"),
        *every_sim("PayloadTracking", "adaptive_nosliding", "slotine_li", "PayloadTracking",
                   overrides={"sliding": False}),
        *every_sim("PayloadTracking", "slotine_li", "slotine_li", "PayloadTracking"),
    ]
    exps["PayloadSines"] = every_sim("PayloadSines", "slotine_li", "slotine_li", "PayloadTracking",
                                     task_overrides={"reference": "sum_of_sines"})
    exps["PayloadLine"] = every_sim("PayloadLine", "slotine_li_cartesian", "slotine_li", "PayloadTracking",
                                    overrides={"space": "cartesian"}, task_overrides={"reference": "line"})
    exps["Identification"] = [run for a, w in IDENT_GRID
                              for run in every_sim("Identification", identification_label(a, w), "slotine_li",
                                                   "FreeMotion", task_overrides=_wall_ident_overrides(a, w))]
    exps["FreeMotion"] = [*every_sim("FreeMotion", "parra_vega_free", "parra_vega_free", "FreeMotion"),
                          *every_sim("FreeMotion", "slotine_li", "slotine_li", "FreeMotion")]
    exps["WallPolish"] = [
        *every_sim("WallPolish", "parra_vega_force_paper", "parra_vega_force", "WallPolish", gain_set="paper"),
        Run("WallPolish", "parra_vega_force_paper_delayedforce", "parra_vega_force", "WallPolish", "ideal_rk4",
            gain_set="paper", delayed_force=True),
        *every_sim("WallPolish", "parra_vega_force_stable", "parra_vega_force", "WallPolish", gain_set="stable"),
    ]
    exps["CircleConstraint"] = every_sim("CircleConstraint", "su_stepanenko", "su_stepanenko", "CircleConstraint")
    exps["FineMotion"] = [
        run for label, ctrl, ov in (("parra_vega_fine_sliding", "parra_vega_fine", {"stabilizer": "sliding"}),
                                    ("parra_vega_fine_baumgarte", "parra_vega_fine", {"stabilizer": "baumgarte"}),
                                    ("computed_torque", "computed_torque", {}),
                                    ("slotine_li", "slotine_li", {}))
        for run in every_sim("FineMotion", label, ctrl, "FineMotion", overrides=ov,
                             task_overrides=dict(_NO_COLLISION_STOP))
    ]
    return exps


__all__ = ["BILATERAL_TASKS", "IDENTIFICATION_LABELS", "IDENTIFIED_FOLLOW_UPS", "IDENT_GRID", "IDEAL_INTEGRATORS",
           "RUN_CHOICES", "SIMS", "FollowUp", "Run", "experiment_runs", "identification_estimates", "identified_runs",
           "mean_final_theta"]
