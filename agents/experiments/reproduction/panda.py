"""The papers' claims on the 7-joint Franka Panda in 3-D (PyBullet), each a computed verdict with its numbers.

Runs (every controller at the gains of ``configs/panda_baselines/``, every task value from
``configs/tasks/Panda*.yaml``; the payload comparison overrides two task fields, named in its run):

* PandaWallPolish, ``parra_vega_force`` (its ``stable`` set, and the paper's β = 5);
* PandaFineMotion, ``parra_vega_fine``, ``computed_torque`` and ``slotine_li``, all under the task's
  −10 % model error;
* PandaFreeMotion with a payload the controllers do not know and the start on the reference (seed
  004's setting): ``pd``, ``pd_ff``, ``slotine_li``; and PandaFreeMotion as configured (wrong start,
  unknown friction, seed 002): ``parra_vega_free``.

Claims and rules: the rules of :mod:`~agents.experiments.reproduction.rules`
(:class:`ConvergesBy`, :class:`DoesNotComplete`, :class:`NeverCollides`, :class:`AllLower`,
:class:`Below`) and :class:`Touches`. Outputs under ``out``: ``metrics.csv`` (one row per run, the
episode metrics of :mod:`constrained_envs.metrics`), ``REPORT.md`` (the claims table),
``panda_runs.png`` (the runs' errors against time) and ``panda_frame.png`` (a rendered frame of the
wall-polishing arm). No number in the report is typed by hand.
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from agents.atomic import atomic_write_bytes, atomic_write_text
from agents.experiments.reproduction.rules import (
    NOT,
    REP,
    AllLower,
    Below,
    ConvergesBy,
    DoesNotComplete,
    NeverCollides,
)
from baselines.base import make_controller
from constrained_envs.panda.env import PandaEnv

#: Time (s) at which WallPolish's errors are judged, and the fraction of the start error / mean force.
WALL_TIME, WALL_FRACTION = 3.0, 0.05
#: The payload comparison's task fields (seed 004: an unknown load, the start on the reference).
PAYLOAD = {"payload_mass": 2.0, "start_offset": 0.0}
#: Post-transient max joint error (rad) below which free motion "converges".
FREE_THRESHOLD = 0.02


@dataclass(frozen=True)
class Touches:
    """The run touches the surface (value: its first collision time, ``None``: never)."""

    label: ClassVar[str] = "touches"
    DESCRIPTION: ClassVar[str] = "\"touches\" ⇒ reproduced iff the tool touches the surface (a first collision time)."

    def verdict(self, first: float | None) -> str:
        return REP if first is not None else NOT


@dataclass(frozen=True)
class PandaRun:
    """One episode: ``label``, task, controller (``gain_set``), task overrides."""

    label: str
    task: str
    controller: str
    gain_set: str | None = None
    overrides: dict[str, Any] = field(default_factory=dict)


RUNS = (
    PandaRun("wall_parra_vega_force", "PandaWallPolish", "parra_vega_force"),
    PandaRun("wall_parra_vega_force_paper", "PandaWallPolish", "parra_vega_force", gain_set="paper"),
    PandaRun("fine_parra_vega_fine", "PandaFineMotion", "parra_vega_fine"),
    PandaRun("fine_computed_torque", "PandaFineMotion", "computed_torque"),
    PandaRun("fine_slotine_li", "PandaFineMotion", "slotine_li"),
    PandaRun("payload_pd", "PandaFreeMotion", "pd", overrides=PAYLOAD),
    PandaRun("payload_pd_ff", "PandaFreeMotion", "pd_ff", overrides=PAYLOAD),
    PandaRun("payload_slotine_li", "PandaFreeMotion", "slotine_li", overrides=PAYLOAD),
    PandaRun("free_parra_vega_free", "PandaFreeMotion", "parra_vega_free"),
)


@dataclass
class PandaResult:
    """What a run gave: its episode metrics, whether it completed, and its error curves."""

    run: PandaRun
    metrics: dict[str, Any]
    completed: bool
    curves: dict[str, np.ndarray]


def execute(run: PandaRun) -> PandaResult:
    """Run one episode with the controller as the env's prior (action 0) and record its trace."""
    prior = make_controller(run.controller, task=run.task, gain_set=run.gain_set)
    env = PandaEnv(run.task, prior=prior, record_trace=True, **run.overrides)
    env.reset(seed=0)
    done = False
    while not done:
        *_, term, trunc, info = env.step(np.zeros(env.task.n, np.float32))
        done = term or trunc
    env.close()
    trace, task = info["trace"], env.task
    ref = task.reference_table(trace["t"])
    x = task.tool_positions(trace["q"])
    curves = {"t": trace["t"], "task_err": np.linalg.norm(x - ref.x, axis=1),
              "joint_err": np.linalg.norm(trace["q"] - ref.q, axis=1), "force_err": np.abs(trace["f_n"] - ref.f_d)}
    if task.surface is not None:
        curves["clearance"] = -task.surface.surface_values(x)
    metrics = info["episode_metrics"]
    return PandaResult(run, metrics, metrics["termination"] == "time_limit", curves)


def _at(r: PandaResult, key: str, time: float) -> float:
    c = r.curves
    return float(c[key][min(int(np.searchsorted(c["t"], time)), len(c["t"]) - 1)])


def wall_numbers(r: PandaResult) -> dict[str, float]:
    """Start, judged-time and final position and force errors (m, N) of a WallPolish run."""
    c = r.curves
    return {"dz0": float(c["task_err"][0]), f"dz_{WALL_TIME:g}s": _at(r, "task_err", WALL_TIME),
            f"df_{WALL_TIME:g}s": _at(r, "force_err", WALL_TIME), "dz_final": float(c["task_err"][-1]),
            "df_final": float(c["force_err"][-1])}


@dataclass(frozen=True)
class PandaClaim:
    """A claim: statement, source, rule, and what it measures in the results (value, text)."""

    statement: str
    source: str
    rule: Any
    measure: Callable[[dict[str, PandaResult]], tuple[Any, str]]


def _wall(res):
    d = wall_numbers(res["wall_parra_vega_force"])
    return d, (f"|Δx| {1e3 * d['dz0']:.3g} → {1e3 * d[f'dz_{WALL_TIME:g}s']:.3g} mm at {WALL_TIME:g} s; "
               f"|Δf| {d[f'df_{WALL_TIME:g}s']:.3g} N at {WALL_TIME:g} s")


def _first(res, label):
    t = res[label].metrics["first_collision_time"]
    return t, "never" if t is None else f"first touch at {t:.3g} s"


def _never(res):
    m = res["fine_parra_vega_fine"].metrics
    return m["collision_steps"], f"{m['collision_steps']:g} steps, min clearance {1e3 * m['min_clearance']:.3g} mm"


def _payload(res):
    sl, others = res["payload_slotine_li"].metrics, [res["payload_pd"].metrics, res["payload_pd_ff"].metrics]
    better = [sl[k] < o[k] for o in others for k in ("joint_err_max", "joint_err_rms_post")]
    text = ", ".join(f"{name} {math.degrees(m['joint_err_max']):.3g}° / {math.degrees(m['joint_err_rms_post']):.3g}°"
                     for name, m in (("PD", others[0]), ("PD+FF", others[1]), ("Slotine–Li", sl)))
    return better, f"max / post-transient RMS |Δq|: {text}"


def claims(mean_force: float) -> tuple[PandaClaim, ...]:
    """The claims in report order (``mean_force``: PandaWallPolish's mean desired force, N)."""
    return (
        PandaClaim("PandaWallPolish: the normal force converges to f_d(t) and the tool tracks the path on the plane",
                   "seed 001 §6 in 3-D", ConvergesBy(WALL_TIME, WALL_FRACTION, mean_force), _wall),
        PandaClaim("PandaWallPolish: the paper's β = 5 does not survive a force sampled one step late",
                   "SPEC §3.4", DoesNotComplete(),
                   lambda res: (res["wall_parra_vega_force_paper"].completed,
                                res["wall_parra_vega_force_paper"].metrics["termination"])),
        PandaClaim("PandaFineMotion: the fine-motion controller never touches the mirror", "seed 000 §6",
                   NeverCollides(), _never),
        PandaClaim("PandaFineMotion: computed torque touches the mirror under the same model error", "seed 000 §6",
                   Touches(), lambda res: _first(res, "fine_computed_torque")),
        PandaClaim("PandaFineMotion: Slotine–Li touches the mirror under the same model error", "seed 000 §6",
                   Touches(), lambda res: _first(res, "fine_slotine_li")),
        PandaClaim("PandaFreeMotion with an unknown 2 kg payload: Slotine–Li tracks the joints better than PD "
                   "and PD+FF", "seed 004 §4", AllLower(), _payload),
        PandaClaim("PandaFreeMotion from a wrong start under unknown friction: Parra-Vega's free-motion controller "
                   "converges", "seed 002 §4.1", Below(FREE_THRESHOLD, f"{FREE_THRESHOLD:g} rad post-transient max"),
                   lambda res: (res["free_parra_vega_free"].metrics["joint_err_max_post"],
                                f"{res['free_parra_vega_free'].metrics['joint_err_max_post']:.3g} rad")),
    )


METRIC_KEYS = ("termination", "steps", "joint_err_max", "joint_err_rms_post", "task_err_max", "task_err_rms_post",
               "force_err_rms_post", "force_err_max_post", "collision_steps", "first_collision_time", "min_clearance",
               "torque_rms", "torque_saturation_frac", "chattering")


def metrics_csv(results: Sequence[PandaResult]) -> str:
    """One row per run: label, task, controller, gain set, then :data:`METRIC_KEYS` (``repr`` floats)."""
    def cell(v: Any) -> str:
        return "" if v is None else repr(float(v)) if isinstance(v, (int, float)) else str(v)

    lines = [",".join(("label", "task", "controller", "gain_set", *METRIC_KEYS))]
    for r in results:
        run = r.run
        lines.append(",".join((run.label, run.task, run.controller, run.gain_set or "default",
                               *(cell(r.metrics[k]) for k in METRIC_KEYS))))
    return "\n".join(lines) + "\n"


def report(results: dict[str, PandaResult], judged: Sequence[tuple[PandaClaim, str, str]]) -> str:
    """REPORT.md: the claims table, the rules used and the runs."""
    def cell(text: str) -> str:
        return text.replace("|", "\\|")  # a table cell's own bars (|Δx|) escaped

    rows = ["| claim | source | rule | measured | verdict |", "| --- | --- | --- | --- | --- |"]
    rows += [f"| {c.statement} | {c.source} | {cell(c.rule.label)} | {cell(text)} | **{v}** |" for c, text, v in judged]
    rules = dict(sorted({c.rule.label: type(c.rule).DESCRIPTION for c, _, _ in judged}.items()))
    runs = [f"- `{r.run.label}`: {r.run.task}, `{r.run.controller}`"
            + (f" (gain set {r.run.gain_set})" if r.run.gain_set else "")
            + (f", task overrides {r.run.overrides}" if r.run.overrides else "")
            + f" — {r.metrics['termination']} after {r.metrics['steps']} env steps" for r in results.values()]
    return "\n".join([
        "# The papers' claims on the 7-joint Franka Panda (PyBullet, 1 kHz, 3-D)", "",
        "Made by `constrained-reproduce-panda` (agents/experiments/reproduction/panda.py); every number is "
        "measured in the runs below (metrics.csv), every gain read from configs/panda_baselines/, every task "
        "value from configs/tasks/Panda*.yaml. The arm: configs/robots/panda.yaml (Gaz et al. 2019).", "",
        *rows, "", "Rules:", "", *[f"- `{label}`: {text}" for label, text in rules.items()], "", "Runs:", "",
        *runs, "",
        "![errors of the runs](panda_runs.png)", ""])


def figure(results: dict[str, PandaResult]) -> bytes:
    """PNG: WallPolish position and force errors, FineMotion clearance, the payload runs' joint errors."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6), constrained_layout=True)
    w = results["wall_parra_vega_force"].curves
    ax[0].semilogy(w["t"], np.maximum(w["task_err"], 1e-9), label="|Δx| (m)")
    ax[0].semilogy(w["t"], np.maximum(w["force_err"], 1e-9), label="|f_n − f_d| (N)")
    ax[0].set_title("PandaWallPolish, parra_vega_force")
    for label in ("fine_parra_vega_fine", "fine_computed_torque", "fine_slotine_li"):
        c = results[label].curves
        ax[1].plot(c["t"], 1e3 * c["clearance"], label=results[label].run.controller)
    ax[1].axhline(0.0, color="k", lw=0.8)
    ax[1].set_title("PandaFineMotion: clearance (mm)")
    for label in ("payload_pd", "payload_pd_ff", "payload_slotine_li"):
        c = results[label].curves
        ax[2].plot(c["t"], np.degrees(c["joint_err"]), label=results[label].run.controller)
    ax[2].set_title("PandaFreeMotion + 2 kg payload: |Δq| (°)")
    for a in ax:
        a.set_xlabel("t (s)")
        a.legend(fontsize=8)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def frame_png() -> bytes:
    """A rendered frame (rgb_array) of PandaWallPolish under its force controller at t = 1 s."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    env = PandaEnv("PandaWallPolish", prior=make_controller("parra_vega_force", task="PandaWallPolish"),
                   render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(100):
        env.step(np.zeros(7, np.float32))
    image = env.sim.render(640, 480, target=env._loop.reference(env.physics_step).x)
    env.close()
    buf = io.BytesIO()
    plt.imsave(buf, image, format="png", metadata={"Software": None})
    return buf.getvalue()


def reproduce_panda(out: Path) -> list[tuple[PandaClaim, str, str]]:
    """Run every :data:`RUNS`, judge :func:`claims`, write the outputs into ``out``; the judged claims."""
    from constrained_envs.panda.tasks import make_panda_task

    results = {run.label: execute(run) for run in RUNS}
    judged = []
    for c in claims(make_panda_task("PandaWallPolish").config.force_mean):
        value, text = c.measure(results)
        judged.append((c, text, c.rule.verdict(value)))
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "metrics.csv", metrics_csv(list(results.values())))
    atomic_write_text(out / "REPORT.md", report(results, judged))
    atomic_write_bytes(out / "panda_runs.png", figure(results))
    atomic_write_bytes(out / "panda_frame.png", frame_png())
    return judged


__all__ = ["PAYLOAD", "RUNS", "PandaClaim", "PandaRun", "Touches", "claims", "execute", "reproduce_panda"]
