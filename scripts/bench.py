"""Throughput benchmarks: raw physics limit, env.step, controllers, construction, training.

    python scripts/bench.py [--quick] [--out results/bench] [--doc docs/benchmarks.md]

Prints a table and writes ``<out>/bench.csv`` (columns: ``group, name, task,
metric, value, unit, repeats``; ``value`` is the median over ``repeats``) and
regenerates the Markdown page ``--doc`` with the machine described. Every
figure compared with another is measured in the same run. Targets (reported,
never asserted): env overhead ratio ≤ 1.3 over the raw loop, controllers
≤ 20 µs per call.
"""

from __future__ import annotations

import argparse
import csv
import gc
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from baselines import controller_names, make_controller  # noqa: E402
from constrained_envs.env import ConstrainedArmEnv  # noqa: E402
from constrained_envs.tasks import TASK_NAMES  # noqa: E402

COLUMNS = ("group", "name", "task", "metric", "value", "unit", "repeats")
ENV_OVERHEAD_TARGET = 1.3
CONTROLLER_TARGET_US = 20.0


@dataclass
class Row:
    group: str
    name: str
    task: str
    metric: str
    value: float
    unit: str
    repeats: int


def median_of(repeats: int, fn: Callable[..., float], *args: object, **kwargs: object) -> float:
    """Median of ``repeats`` calls ``fn(*args, **kwargs)`` (each returns one measurement)."""
    return statistics.median(fn(*args, **kwargs) for _ in range(repeats))


def raw_physics_rate(task: str, steps: int) -> float:
    """Physics steps/s of a bare loop on the env's own scene: set torques, step, read joints and contacts."""
    env = ConstrainedArmEnv(task)
    env.reset(seed=0)
    cid, body, surf = env.sim.client_id, env.sim.body_id, env.sim.surface_id
    tau = [0.0, 0.0]
    set_motors, step, states, contacts = (pybullet.setJointMotorControlArray, pybullet.stepSimulation,
                                          pybullet.getJointStates, pybullet.getContactPoints)
    t0 = time.perf_counter()
    for _ in range(steps):
        set_motors(body, (0, 1), pybullet.TORQUE_CONTROL, forces=tau, physicsClientId=cid)
        step(physicsClientId=cid)
        states(body, (0, 1, 2), physicsClientId=cid)
        if surf >= 0:
            contacts(body, surf, physicsClientId=cid)
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


def env_step_rate(task: str, control_hz: int, env_steps: int, prior: str | None = None) -> float:
    """Env steps/s with zero action (reset when an episode ends, reset time excluded)."""
    kwargs = {"prior": prior, "residual_scale": 0.0} if prior else {}
    env = ConstrainedArmEnv(task, control_hz=control_hz, **kwargs)
    env.reset(seed=0)
    a = np.zeros(2)
    elapsed, done = 0.0, 0
    while done < env_steps:
        t0 = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        elapsed += time.perf_counter() - t0
        done += 1
        if term or trunc:
            env.reset()
    env.close()
    return done / elapsed


def controller_call_us(name: str, task: str, calls: int) -> float | None:
    """Microseconds per ``torque`` call on measurements/references of a short rollout of the task."""
    env = ConstrainedArmEnv(task, control_hz=1000)
    env.reset(seed=0)
    samples = []
    for _ in range(200):
        samples.append((env._measurement, env.reference.at(env._k)))
        _, _, term, trunc, _ = env.step(np.zeros(2))
        if term or trunc:
            break
    controller = make_controller(name, task=task)
    try:
        controller.reset(env.task.context(env.dt))
    except ValueError:
        env.close()
        return None  # the controller cannot serve this task
    env.close()
    n = len(samples)
    t0 = time.perf_counter()
    for i in range(calls):
        m, r = samples[i % n]
        controller.torque(m, r)
    return (time.perf_counter() - t0) / calls * 1e6


def construction(task: str, count: int) -> tuple[float, float]:
    """Seconds to construct one env and resident memory per live instance (MB).

    One env is built and closed first, so imports and allocator pools are not counted.
    """
    ConstrainedArmEnv(task).close()
    gc.collect()
    rss0 = _rss_mb()
    t0 = time.perf_counter()
    envs = [ConstrainedArmEnv(task) for _ in range(count)]
    seconds = (time.perf_counter() - t0) / count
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
        raw = median_of(reps, raw_physics_rate, task, phys_steps)
        rows.append(Row("physics", "raw_loop", task, "physics_steps_per_s", raw, "1/s", reps))
        for hz in (100, 1000):
            n = phys_steps // (1000 // hz)
            rate = median_of(reps, env_step_rate, task, hz, n)
            sub = 1000 // hz
            rows.append(Row("env", f"env_step_{hz}hz", task, "env_steps_per_s", rate, "1/s", reps))
            rows.append(Row("env", f"env_step_{hz}hz", task, "physics_steps_per_s", rate * sub, "1/s", reps))
            rows.append(Row("env", f"env_step_{hz}hz", task, "overhead_ratio", raw / (rate * sub), "x", reps))
        seconds, mb = construction(task, 5 if quick else 20)
        rows.append(Row("construction", "env_init", task, "seconds_per_env", seconds, "s", 1))
        rows.append(Row("construction", "env_init", task, "rss_per_env", mb, "MB", 1))
    calls = 2000 if quick else 10000
    for name in controllers if controllers is not None else controller_names():
        for task in tasks:
            us = controller_call_us(name, task, calls)
            if us is None:
                continue
            us = statistics.median([us] + [controller_call_us(name, task, calls) for _ in range(reps - 1)])
            rows.append(Row("controller", name, task, "us_per_call", us, "us", reps))
            rate = median_of(reps, env_step_rate, task, 100, phys_steps // 10, prior=name)
            rows.append(Row("controller", name, task, "hook_physics_steps_per_s", rate * 10, "1/s", reps))
    return rows


def training_rate(algo: str, n_envs: int, timesteps: int) -> float:
    """SB3 training env steps/s on WallPolish with the project's config for ``algo``.

    Warm-up (SAC ``learning_starts``) is shortened to a tenth of the run so the
    figure is dominated by gradient steps, as in a real run.
    """
    from agents.factory import make_model, make_training_env
    from agents.run_dir import resolve_config

    cfg = resolve_config(algo, "constrained_envs/WallPolish-v0", n_timesteps=timesteps, n_envs=n_envs,
                         vec_env="subproc" if n_envs > 1 else "dummy")
    hyper = dict(cfg.hyperparameters)
    if "learning_starts" in hyper:
        hyper["learning_starts"] = timesteps // 10
    venv = make_training_env(cfg.env_id, cfg.env_kwargs, n_envs=n_envs, normalize=cfg.normalize,
                             vec_env=cfg.vec_env)
    model = make_model(algo, venv, hyper)
    t0 = time.perf_counter()
    model.learn(total_timesteps=timesteps)
    rate = model.num_timesteps / (time.perf_counter() - t0)
    venv.close()
    return rate


def bench_training(quick: bool) -> list[Row]:
    """SAC and PPO training throughput with 1 and 2 envs (median of 3 repeats; 1 with ``--quick``)."""
    reps = 1 if quick else 3
    rows = []
    for algo, steps in (("sac", 600 if quick else 3000), ("ppo", 4096 if quick else 16384)):
        for n_envs in (1, 2):
            rate = median_of(reps, training_rate, algo, n_envs, steps)
            rows.append(Row("training", algo, "WallPolish", f"env_steps_per_s_{n_envs}env", rate, "1/s", reps))
    return rows


def evaluation_rate(workers: int, seeds: int) -> float:
    """Evaluation episodes/s: every baseline on every task it serves (agents/evaluation.run_jobs)."""
    import tempfile

    from agents.evaluation import run_jobs
    from agents.specs import parse_policy, plan_jobs

    specs = [parse_policy(name) for name in controller_names()]
    jobs, _ = plan_jobs(specs, list(TASK_NAMES), list(range(seeds)), 1, "nominal")
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        report = run_jobs(jobs, out, workers=workers, progress=False)
        elapsed = time.perf_counter() - t0
    return report.written / elapsed


def bench_evaluation(quick: bool) -> list[Row]:
    """Evaluation throughput with 1 and 2 worker processes and the scaling ratio (median of 3 repeats)."""
    seeds, reps = (1, 1) if quick else (2, 3)
    one, two = median_of(reps, evaluation_rate, 1, seeds), median_of(reps, evaluation_rate, 2, seeds)
    return [Row("evaluation", "baselines", "all", "episodes_per_s_1worker", one, "1/s", reps),
            Row("evaluation", "baselines", "all", "episodes_per_s_2workers", two, "1/s", reps),
            Row("evaluation", "baselines", "all", "scaling_2_over_1", two / one, "x", reps)]


def machine_description() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import gymnasium

    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}, "
            f"pybullet {pybullet.getAPIVersion()} (API), gymnasium {gymnasium.__version__}, {platform.platform()}")


def write_outputs(rows: list[Row], out: Path, doc: Path, quick: bool) -> None:
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "bench.csv.tmp"
    with tmp.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        for r in rows:
            writer.writerow([r.group, r.name, r.task, r.metric, f"{r.value:.6g}", r.unit, r.repeats])
    os.replace(tmp, out / "bench.csv")
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text(render_markdown(rows, quick))


def render_markdown(rows: list[Row], quick: bool) -> str:
    lines = [
        "# Benchmarks",
        "",
        "Regenerated by `python scripts/bench.py`" + (" --quick" if quick else "") + "; do not edit by hand.",
        f"Machine: {machine_description()}.",
        "",
        "Medians over the repeats given. The overhead ratio is the raw loop's physics-step rate divided by the",
        f"env's (target ≤ {ENV_OVERHEAD_TARGET}); controllers target ≤ {CONTROLLER_TARGET_US:.0f} µs per call.",
        "",
        "| group | name | task | metric | value | unit | repeats |",
        "| --- | --- | --- | --- | ---: | --- | ---: |",
    ]
    for r in rows:
        lines.append(f"| {r.group} | {r.name} | {r.task} | {r.metric} | {r.value:.4g} | {r.unit} | {r.repeats} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="few steps and repeats (smoke test)")
    parser.add_argument("--tasks", nargs="+", default=list(TASK_NAMES), choices=TASK_NAMES)
    parser.add_argument("--controllers", nargs="+", choices=controller_names(), help="default: all")
    parser.add_argument("--no-training", action="store_true", help="skip the SB3 training and evaluation rows")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "bench")
    parser.add_argument("--doc", type=Path, default=ROOT / "docs" / "benchmarks.md")
    args = parser.parse_args(argv)
    rows = bench_core(args.quick, tuple(args.tasks), tuple(args.controllers) if args.controllers else None)
    if not args.no_training:
        rows += bench_training(args.quick) + bench_evaluation(args.quick)
    for r in rows:
        print(f"{r.group:12s} {r.name:22s} {r.task:17s} {r.metric:26s} {r.value:12.4g} {r.unit}")
    write_outputs(rows, args.out, args.doc, args.quick)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
