"""Throughput of the 7-joint Panda: physics, env steps, controllers and regressors (rows for ``constrained-bench``).

    python -m agents.experiments.panda_bench [--quick] [--out DIR]

Rows have the columns of ``constrained-bench`` (``group, name, task, metric, value, unit,
repeats``; ``value`` the median over ``repeats``), CPU seconds of this process
(``time.process_time``, so a loaded machine inflates them less than wall time):

* ``physics``/``raw_loop``: :meth:`PandaSimulation.advance` alone (gravity-compensating torque,
  reset every 1000 steps), physics steps/s;
* ``env``/``env_step_100hz``: ``PandaEnv.step`` at 100 Hz without a prior, env steps/s;
* ``controller``/<name>: µs per ``torque`` call on recorded (measurement, reference) pairs, and
  ``hook_env_steps_per_s`` of the env at 100 Hz with that controller as its 1 kHz prior;
* ``regressor``: µs per call of the Slotine–Li regressor ``Y(q, dq, v, a)`` (v ≠ dq: two
  library calls), of ``Y(q, dq, dq, a)`` (one call) and of pinocchio's joint-torque regressor.

Targets (issue 22; reported, never asserted): env ≥ 2,000 steps/s per core at 100 Hz with a
1 kHz prior, every controller ≤ 60 µs per call. Writes ``bench_panda.csv`` and
``bench_panda.md`` into ``--out`` (default ``results/bench_panda``).
"""

from __future__ import annotations

import argparse
import csv
import io
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import astuple, dataclass
from pathlib import Path

import numpy as np

from agents.atomic import atomic_write_text

COLUMNS = ("group", "name", "task", "metric", "value", "unit", "repeats")
TASKS = ("PandaWallPolish", "PandaFineMotion", "PandaFreeMotion")
#: Controllers with an n-joint form, and the task each is timed on (its own kind of task).
CONTROLLER_TASKS = {"pd": "PandaFreeMotion", "pd_ff": "PandaFreeMotion", "computed_torque": "PandaFreeMotion",
                    "slotine_li": "PandaFreeMotion", "parra_vega_free": "PandaFreeMotion",
                    "parra_vega_force": "PandaWallPolish", "parra_vega_fine": "PandaFineMotion"}
ENV_TARGET, CONTROLLER_TARGET_US = 2000.0, 60.0
_clock = time.process_time


@dataclass
class Row:
    group: str
    name: str
    task: str
    metric: str
    value: float
    unit: str
    repeats: int


def _median(repeats: int, fn: Callable[..., float], *args: object, **kwargs: object) -> float:
    return statistics.median(fn(*args, **kwargs) for _ in range(repeats))


def physics_rate(task: str, steps: int) -> float:
    """Physics steps per CPU second of the raw :meth:`PandaSimulation.advance` loop."""
    from constrained_envs.panda.tasks import make_panda_task
    from constrained_envs.sim.panda_sim import PandaSimulation

    t = make_panda_task(task)
    q0, dq0 = t.initial_state()
    tau = t.robot.gravity(q0).tolist()
    with PandaSimulation(t.description, t.surface) as sim:
        sim.reset(q0, dq0)
        start = _clock()
        for k in range(steps):
            if k % 1000 == 999:
                sim.reset(q0, dq0)
            sim.advance(tau)
        return steps / (_clock() - start)


def env_rate(task: str, env_steps: int, prior: str | None = None) -> float:
    """Env steps per CPU second at 100 Hz (zero action; reset when an episode ends, reset excluded)."""
    from constrained_envs.panda.env import PandaEnv

    env = PandaEnv(task, prior=prior)
    action = np.zeros(env.task.n, np.float32)
    env.reset(seed=0)
    elapsed, done = 0.0, 0
    while done < env_steps:
        start = _clock()
        *_, term, trunc, _ = env.step(action)
        elapsed += _clock() - start
        done += 1
        if term or trunc:
            env.reset(seed=0)
    env.close()
    return env_steps / elapsed


def controller_samples(name: str, task: str) -> tuple[list, object]:
    """(measurement, reference) pairs of 200 physics steps of ``task`` with ``name`` as the prior, and the context."""
    from constrained_envs.panda.env import PandaEnv

    env = PandaEnv(task, prior=name, control_hz=1000)
    env.reset(seed=0)
    samples = []
    for _ in range(200):
        samples.append((env.measurement, env._loop.reference(env.physics_step)))
        *_, term, trunc, _ = env.step(np.zeros(env.task.n, np.float32))
        if term or trunc:
            break
    context = env.controller_context()
    env.close()
    return samples, context


def controller_us(name: str, task: str, samples: list, context: object, calls: int) -> float:
    """CPU µs per ``torque`` call on ``samples`` (a fresh controller at the task's gains)."""
    from baselines import make_controller

    controller = make_controller(name, task=task)
    controller.reset(context)
    n = len(samples)
    start = _clock()
    for i in range(calls):
        m, r = samples[i % n]
        controller.torque(m, r)
    return (_clock() - start) / calls * 1e6


def _us_per_call(fn: Callable[[], object], calls: int) -> float:
    start = _clock()
    for _ in range(calls):
        fn()
    return (_clock() - start) / calls * 1e6


def regressor_rows(reps: int, calls: int) -> list[Row]:
    """µs per call of the Panda's regressors at random states."""
    from constrained_envs.panda.tasks import make_panda_task

    robot = make_panda_task("PandaFreeMotion").robot
    rng = np.random.default_rng(0)
    q, dq, v, a = (rng.uniform(-1, 1, robot.n) for _ in range(4))
    cases = {"slotine_li_regressor": lambda: robot.regressor(q, dq, v, a),
             "regressor_v_is_dq": lambda: robot.regressor(q, dq, dq, a),
             "joint_torque_regressor": lambda: robot.torque_regressor(q, dq, a)}
    rows = []
    for name, fn in cases.items():
        rows.append(Row("regressor", name, "Panda", "us_per_call", _median(reps, _us_per_call, fn, calls), "us", reps))
    return rows


def bench_panda(quick: bool) -> list[Row]:
    """Every row of the module docstring."""
    reps = 3 if quick else 5
    phys, env_steps, calls = (3000, 300, 2000) if quick else (20000, 2000, 10000)
    rows = []
    for task in TASKS:
        rows.append(Row("physics", "raw_loop", task, "physics_steps_per_s",
                        _median(reps, physics_rate, task, phys), "1/s", reps))
        rows.append(Row("env", "env_step_100hz", task, "env_steps_per_s",
                        _median(reps, env_rate, task, env_steps), "1/s", reps))
    for name, task in CONTROLLER_TASKS.items():
        samples, context = controller_samples(name, task)
        rows.append(Row("controller", name, task, "us_per_call",
                        _median(reps, controller_us, name, task, samples, context, calls), "us", reps))
        rows.append(Row("controller", name, task, "hook_env_steps_per_s",
                        _median(reps, env_rate, task, env_steps // 2, prior=name), "1/s", reps))
    return rows + regressor_rows(reps, calls)


def markdown(rows: list[Row], command: str) -> str:
    """The rows as a Markdown table, with the targets."""
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    lines = [f"Panda throughput (`{command}`; CPU time of one process, median of repeats; load average at the "
             f"end {load} on {os.cpu_count()} cores). Targets: env ≥ "
             f"{ENV_TARGET:g} steps/s at 100 Hz with a 1 kHz prior, controllers ≤ {CONTROLLER_TARGET_US:g} µs/call.",
             "", "| group | name | task | metric | value | unit |", "| --- | --- | --- | --- | ---: | --- |"]
    lines += [f"| {r.group} | {r.name} | {r.task} | {r.metric} | {r.value:.4g} | {r.unit} |" for r in rows]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer steps and repeats (a smoke test)")
    ap.add_argument("--out", type=Path, default=Path("results") / "bench_panda", help="output directory")
    args = ap.parse_args(argv)
    rows = bench_panda(args.quick)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS)
    writer.writerows(astuple(r) for r in rows)
    command = "python -m agents.experiments.panda_bench" + (" --quick" if args.quick else "")
    text = markdown(rows, command)
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "bench_panda.csv", buf.getvalue())
    atomic_write_text(args.out / "bench_panda.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
