"""Throughput of the 7-joint Panda: physics, env steps, controllers and regressors (``constrained-bench`` rows).

Rows of :class:`~agents.experiments.bench.rows.Row` (``value`` the median over ``repeats``), CPU
seconds of this process (``time.process_time``, so a loaded machine inflates them less than wall time),
for the Panda tasks of the run (``--tasks``; all of them by default when the ``panda`` extra is installed):

* ``physics``/``raw_loop``: :meth:`PandaSimulation.advance` alone (gravity-compensating torque,
  reset every 1000 steps), physics steps/s;
* ``env``/``env_step_100hz``: ``PandaEnv.step`` at 100 Hz without a prior, env steps/s;
* ``controller``/<name>: µs per ``torque`` call on recorded (measurement, reference) pairs, and
  ``hook_env_steps_per_s`` of the env at 100 Hz with that controller as its 1 kHz prior, each on
  its own kind of task (:data:`CONTROLLER_TASKS`);
* ``regressor``: µs per call of the Slotine–Li regressor ``Y(q, dq, v, a)`` (v ≠ dq: two
  library calls), of ``Y(q, dq, dq, a)`` (one call) and of pinocchio's joint-torque regressor.

Targets (issue 22; reported, never asserted): env ≥ 2,000 steps/s per core at 100 Hz with a
1 kHz prior, every controller ≤ 60 µs per call.
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable

import numpy as np

from agents.experiments.bench.core import controller_call_us
from agents.experiments.bench.rows import Row, median_of
from constrained_envs.registration import PANDA_TASK_NAMES

TASKS = PANDA_TASK_NAMES
#: What the Panda rows need, and how to get it.
PANDA_EXTRA = "the panda extra (pinocchio, pink, daqp: pip install -e '.[panda]')"
#: Controllers with an n-joint form, and the task each is timed on (its own kind of task).
CONTROLLER_TASKS = {"pd": "PandaFreeMotion", "pd_ff": "PandaFreeMotion", "computed_torque": "PandaFreeMotion",
                    "slotine_li": "PandaFreeMotion", "parra_vega_free": "PandaFreeMotion",
                    "parra_vega_force": "PandaWallPolish", "parra_vega_fine": "PandaFineMotion"}
ENV_TARGET, CONTROLLER_TARGET_US = 2000.0, 60.0
_clock = time.process_time


def panda_available() -> bool:
    """Whether pinocchio (the ``panda`` extra) is installed."""
    return importlib.util.find_spec("pinocchio") is not None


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
        value = median_of(reps, _us_per_call, fn, calls)
        rows.append(Row("regressor", name, "Panda", "us_per_call", value, "us", reps))
    return rows


def bench_panda(quick: bool, tasks: tuple[str, ...] = TASKS, controllers: tuple[str, ...] | None = None
                ) -> list[Row]:
    """Every row of the module docstring for the Panda ``tasks`` and ``controllers`` (``None``: all);
    ``ValueError`` naming :data:`PANDA_EXTRA` when pinocchio is not installed."""
    if not panda_available():
        raise ValueError(f"the Panda rows need {PANDA_EXTRA}")
    reps = 3 if quick else 5
    phys, env_steps, calls = (3000, 300, 2000) if quick else (20000, 2000, 10000)
    rows = []
    for task in tasks:
        rows.append(Row("physics", "raw_loop", task, "physics_steps_per_s",
                        median_of(reps, physics_rate, task, phys), "1/s", reps))
        rows.append(Row("env", "env_step_100hz", task, "env_steps_per_s",
                        median_of(reps, env_rate, task, env_steps), "1/s", reps))
    for name, task in CONTROLLER_TASKS.items():
        if task not in tasks or (controllers is not None and name not in controllers):
            continue
        samples, context = controller_samples(name, task)
        rows.append(Row("controller", name, task, "us_per_call",
                        median_of(reps, controller_call_us, name, task, samples, context, calls), "us", reps))
        rows.append(Row("controller", name, task, "hook_env_steps_per_s",
                        median_of(reps, env_rate, task, env_steps // 2, prior=name), "1/s", reps))
    return rows + regressor_rows(reps, calls)


__all__ = ["CONTROLLER_TARGET_US", "CONTROLLER_TASKS", "ENV_TARGET", "PANDA_EXTRA", "TASKS", "bench_panda",
           "panda_available"]
