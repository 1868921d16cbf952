"""Throughput benchmarks: raw physics limit, env.step, controllers, construction, training.

    constrained-bench [--quick] [--tasks T ...] [--controllers C ...] [--no-training] [--out DIR]

Prints a table and writes a CSV (columns: ``group, name, task, metric, value,
unit, repeats``; ``value`` is the median over ``repeats``) and a Markdown page
with the machine described. Every figure compared with another is measured in
the same run. Targets (reported, never asserted): env overhead ratio ≤ 1.3
over the raw loop, controllers ≤ 20 µs per call.

Where (paths relative to the current directory): a complete run (no
``--quick``, every task and controller, training included) rewrites the
committed ``results/bench/bench.csv`` and ``docs/benchmarks.md`` (run it from
the repository root); any other run writes ``bench.csv`` and ``benchmarks.md``
to ``results/bench_partial/``, so a smoke test never replaces the committed
figures. ``--out DIR`` puts both files in ``DIR`` instead.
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

from agents.cli.errors import exits_on_bad_input
from baselines import controller_names, make_controller
from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.tasks import TASK_NAMES

COLUMNS = ("group", "name", "task", "metric", "value", "unit", "repeats")
#: Outputs of a complete run: the committed table and page (relative to the current directory).
COMMITTED_CSV, COMMITTED_DOC = Path("results/bench/bench.csv"), Path("docs/benchmarks.md")
#: Default output directory of any other run (``--quick``, a subset, ``--no-training``).
PARTIAL_DIR = Path("results/bench_partial")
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
    from agents.config_resolution import RunOptions, resolve_config
    from agents.factory import make_model, make_training_env

    cfg = resolve_config(algo, "constrained_envs/WallPolish-v0", RunOptions(
        n_timesteps=timesteps, n_envs=n_envs, vec_env="subproc" if n_envs > 1 else "dummy"))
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


def is_complete(args: argparse.Namespace) -> bool:
    """A run that measures everything at full length: the only kind that replaces the committed figures."""
    every_controller = args.controllers is None or set(args.controllers) == set(controller_names())
    return not args.quick and set(args.tasks) == set(TASK_NAMES) and every_controller and not args.no_training


def output_paths(args: argparse.Namespace) -> tuple[Path, Path]:
    """(CSV, Markdown page) to write: ``--out``, else the committed pair for a complete run, else ``PARTIAL_DIR``."""
    if args.out is not None:
        return args.out / "bench.csv", args.out / "benchmarks.md"
    if is_complete(args):
        return COMMITTED_CSV, COMMITTED_DOC
    return PARTIAL_DIR / "bench.csv", PARTIAL_DIR / "benchmarks.md"


def write_outputs(rows: list[Row], csv_path: Path, doc: Path, command: str, complete: bool) -> None:
    """Write the CSV (atomically: temporary name, then rename) and the Markdown page."""
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = csv_path.with_name(csv_path.name + ".tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        for r in rows:
            writer.writerow([r.group, r.name, r.task, r.metric, f"{r.value:.6g}", r.unit, r.repeats])
    os.replace(tmp, csv_path)
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text(render_markdown(rows, command, complete))


def render_markdown(rows: list[Row], command: str, complete: bool) -> str:
    """The page: ``command`` (the command line of the run), the machine, the table of ``rows``."""
    lines = [
        "# Benchmarks",
        "",
        f"Regenerated by `{command}`" + ("" if complete else " (a quick or partial run)")
        + "; do not edit by hand.",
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=__doc__.split("\n\n")[-1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="few steps and repeats (smoke test)")
    parser.add_argument("--tasks", nargs="+", default=list(TASK_NAMES), choices=TASK_NAMES, help="default: all")
    parser.add_argument("--controllers", nargs="+", choices=controller_names(), help="default: all")
    parser.add_argument("--no-training", action="store_true", help="skip the SB3 training and evaluation rows")
    parser.add_argument("--out", type=Path,
                        help=f"directory for bench.csv and benchmarks.md (default: see below; {PARTIAL_DIR} "
                             "for a quick or partial run)")
    return parser


@exits_on_bad_input
def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    csv_path, doc = output_paths(args)
    for path in (csv_path, doc):
        if path.is_dir():
            raise ValueError(f"{path} is a directory, expected a file path")
    rows = bench_core(args.quick, tuple(args.tasks), tuple(args.controllers) if args.controllers else None)
    if not args.no_training:
        rows += bench_training(args.quick) + bench_evaluation(args.quick)
    for r in rows:
        print(f"{r.group:12s} {r.name:22s} {r.task:17s} {r.metric:26s} {r.value:12.4g} {r.unit}")
    complete = is_complete(args)
    write_outputs(rows, csv_path, doc, " ".join(["constrained-bench", *argv]), complete)
    print(f"wrote {csv_path} and {doc}" + ("" if complete else " (a quick or partial run)"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
