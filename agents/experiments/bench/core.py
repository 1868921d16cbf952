"""The simulator's cost: the raw physics loop, ``env.step`` beside the raw loop on the same trajectory,
controllers per call with and inside the env, construction time and memory.

Times are CPU seconds of this process (``time.process_time``), so a loaded
machine inflates them less than wall time, and every figure compared with
another is measured side by side in the same round. Targets (reported, never
asserted, issue 11): the env at 100 Hz without a prior ≤
:data:`ENV_OVERHEAD_TARGET` × the raw physics loop of the same trajectory (the
median of the rounds' ratios), controllers ≤ :data:`CONTROLLER_TARGET_US` µs per call.

The raw loop sets the torques, steps and reads the joints and contacts with
PyBullet's own calls. ``overhead_ratio`` compares the env with the raw loop
replaying the same trajectory (zero torque from the task's start, reset
where the env's episodes ended: contact and collisions cost PyBullet more
than free swinging); ``overhead_ratio_free_raw`` compares it with the
free-running raw loop of the ``physics`` row (the definition before issue 11).
"""

from __future__ import annotations

import gc
import statistics
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.experiments.bench.rows import Row, median_of
from baselines import controller_names, make_controller
from constrained_envs.registration import TASK_NAMES

if TYPE_CHECKING:
    from constrained_envs.env import ConstrainedArmEnv

ENV_OVERHEAD_TARGET = 2.0
CONTROLLER_TARGET_US = 8.0
_clock = time.process_time

def _make_env(task: str, **kwargs: Any) -> ConstrainedArmEnv:
    """``ConstrainedArmEnv(task, **kwargs)``, imported here: importing this module (e.g. for its targets,
    by the report) loads neither PyBullet nor gymnasium."""
    from constrained_envs.env import ConstrainedArmEnv

    return ConstrainedArmEnv(task, **kwargs)


def _raw_loop(sim, steps: int) -> float:
    """CPU seconds of ``steps`` raw physics steps at zero torque in ``sim``'s client: set torques,
    step, read joint states and contact points (the env's PyBullet calls, nothing else)."""
    import pybullet

    cid, body, surf = sim.client_id, sim.body_id, sim.surface_id
    tau = [0.0, 0.0]
    set_motors, step, states, contacts = (pybullet.setJointMotorControlArray, pybullet.stepSimulation,
                                          pybullet.getJointStates, pybullet.getContactPoints)
    t0 = _clock()
    for _ in range(steps):
        set_motors(body, (0, 1), pybullet.TORQUE_CONTROL, forces=tau, physicsClientId=cid)
        step(physicsClientId=cid)
        states(body, (0, 1, 2), physicsClientId=cid)
        if surf >= 0:
            contacts(body, surf, physicsClientId=cid)
    return _clock() - t0


def raw_physics_rate(task: str, steps: int) -> float:
    """Physics steps/s of the raw loop running free from the task's start (its arm swings and falls)."""
    env = _make_env(task)
    env.reset(seed=0)
    rate = steps / _raw_loop(env.sim, steps)
    env.close()
    return rate


def _timed_episodes(env: ConstrainedArmEnv, env_steps: int) -> tuple[float, list[int]]:
    """CPU seconds of ``env_steps`` zero-action steps of ``env`` (reset when an episode ends, resets
    not timed) and the physics steps of each episode run (the last one unfinished)."""
    env.reset(seed=0)
    a = np.zeros(2)
    elapsed, lengths = 0.0, []
    for _ in range(env_steps):
        t0 = _clock()
        _, _, term, trunc, _ = env.step(a)
        elapsed += _clock() - t0
        if term or trunc:
            lengths.append(env.physics_step)
            env.reset()
    return elapsed, [*lengths, env.physics_step]


def env_and_raw_rates(task: str, control_hz: int, env_steps: int) -> tuple[float, float]:
    """Physics steps/s of the env (zero action, no prior) and of the raw loop replaying its
    trajectory: zero torque from the same start, reset at the same physics steps (not timed)."""
    env = _make_env(task, control_hz=control_hz)
    elapsed, lengths = _timed_episodes(env, env_steps)
    q0, dq0 = env.task.initial_state()
    raw = 0.0
    for n in lengths:
        env.sim.reset(q0, dq0)
        raw += _raw_loop(env.sim, n)
    env.close()
    return sum(lengths) / elapsed, sum(lengths) / raw


def env_step_rate(task: str, control_hz: int, env_steps: int, prior: str | None = None) -> float:
    """Env steps/s with zero action (reset when an episode ends, reset time excluded)."""
    kwargs = {"prior": prior, "residual_scale": 0.0} if prior else {}
    env = _make_env(task, control_hz=control_hz, **kwargs)
    elapsed, _ = _timed_episodes(env, env_steps)
    env.close()
    return env_steps / elapsed


def controller_samples(task: str) -> tuple[list, object]:
    """(measurement, reference) pairs of a short zero-action rollout of the task at 1 kHz (what a prior
    would be given, read through the env's public ``measurement`` and ``physics_step``) and its context."""
    env = _make_env(task, control_hz=1000)
    env.reset(seed=0)
    samples = []
    for _ in range(200):
        samples.append((env.measurement, env.reference.at(env.physics_step)))
        _, _, term, trunc, _ = env.step(np.zeros(2))
        if term or trunc:
            break
    context = env.controller_context()
    env.close()
    return samples, context


def controller_call_us(name: str, task: str, samples: list, context: object, calls: int) -> float | None:
    """CPU microseconds per ``torque`` call on ``samples`` (:func:`controller_samples`); ``None`` when
    the controller cannot serve the task."""
    controller = make_controller(name, task=task)
    try:
        controller.reset(context)
    except ValueError:
        return None  # the controller cannot serve this task
    n = len(samples)
    t0 = _clock()
    for i in range(calls):
        m, r = samples[i % n]
        controller.torque(m, r)
    return (_clock() - t0) / calls * 1e6


def construction(task: str, count: int) -> tuple[float, float]:
    """Seconds to construct one env and resident memory per live instance (MB).

    One env is built and closed first, so imports and allocator pools are not counted.
    """
    _make_env(task).close()
    gc.collect()
    rss0 = _rss_mb()
    t0 = _clock()
    envs = [_make_env(task) for _ in range(count)]
    seconds = (_clock() - t0) / count
    per_env = (_rss_mb() - rss0) / count
    for env in envs:
        env.close()
    return seconds, per_env


def _rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return float(line.split()[1]) / 1024.0
    return float("nan")


def bench_core(quick: bool, tasks: tuple[str, ...] = TASK_NAMES,
               controllers: tuple[str, ...] | None = None) -> list[Row]:
    """Physics, env, controller and construction rows."""
    reps = 3 if quick else 5
    phys_steps = 3000 if quick else 20000
    rows: list[Row] = []
    for task in tasks:
        free = median_of(reps, raw_physics_rate, task, phys_steps)
        rows.append(Row("physics", "raw_loop", task, "physics_steps_per_s", free, "1/s", reps))
        for hz in (100, 1000):
            sub = 1000 // hz
            rounds = [env_and_raw_rates(task, hz, phys_steps // sub) for _ in range(reps)]
            rate = statistics.median(e for e, _ in rounds)
            name = f"env_step_{hz}hz"
            rows.append(Row("env", name, task, "env_steps_per_s", rate / sub, "1/s", reps))
            rows.append(Row("env", name, task, "physics_steps_per_s", rate, "1/s", reps))
            rows.append(Row("env", name, task, "raw_same_trajectory_physics_steps_per_s",
                            statistics.median(r for _, r in rounds), "1/s", reps))
            rows.append(Row("env", name, task, "overhead_ratio", statistics.median(r / e for e, r in rounds), "x",
                            reps))
            rows.append(Row("env", name, task, "overhead_ratio_free_raw", free / rate, "x", reps))
        seconds, mb = construction(task, 5 if quick else 20)
        rows.append(Row("construction", "env_init", task, "seconds_per_env", seconds, "s", 1))
        rows.append(Row("construction", "env_init", task, "rss_per_env", mb, "MB", 1))
    calls = 2000 if quick else 10000
    samples = {task: controller_samples(task) for task in tasks}
    for name in controllers if controllers is not None else controller_names():
        for task in tasks:
            us = [controller_call_us(name, task, *samples[task], calls) for _ in range(reps)]
            if us[0] is None:
                continue
            rows.append(Row("controller", name, task, "us_per_call", statistics.median(us), "us", reps))
            rate = median_of(reps, env_step_rate, task, 100, phys_steps // 10, prior=name)
            rows.append(Row("controller", name, task, "hook_env_steps_per_s", rate, "1/s", reps))
            rows.append(Row("controller", name, task, "hook_physics_steps_per_s", rate * 10, "1/s", reps))
    return rows


__all__ = ["CONTROLLER_TARGET_US", "ENV_OVERHEAD_TARGET", "bench_core", "construction", "controller_call_us",
           "controller_samples", "env_and_raw_rates", "env_step_rate", "raw_physics_rate"]
