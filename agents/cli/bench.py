"""Throughput benchmarks: raw physics limit, env.step, controllers, construction, training, the study on Ray.

    constrained-bench [--quick] [--tasks T ...] [--controllers C ...] [--no-training] [--out DIR]

Prints a table and writes a CSV (columns: ``group, name, task, metric, value,
unit, repeats``; ``value`` is the median over ``repeats``) and a Markdown page
with the machine described. The physics, env, controller and construction
times are CPU seconds of this process (``time.process_time``), so a loaded
machine inflates them less than wall time (training and evaluation, which use
several processes, are wall time), and every figure compared with another is measured side by side in
the same round. Targets (reported, never asserted, issue 11): the env at 100 Hz without a prior ≤ 2.0×
the raw physics loop of the same trajectory (the median of the rounds' ratios), controllers ≤ 8 µs/call.

The raw loop sets the torques, steps and reads the joints and contacts with
PyBullet's own calls. ``overhead_ratio`` compares the env with the raw loop
replaying the same trajectory (zero torque from the task's start, reset
where the env's episodes ended: contact and collisions cost PyBullet more
than free swinging); ``overhead_ratio_free_raw`` compares it with the
free-running raw loop of the ``physics`` row (the definition before issue 11).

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
import io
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

from agents.atomic import atomic_write_text
from agents.cli.errors import exits_on_bad_input
from baselines import controller_names, make_controller
from constrained_envs.env import ConstrainedArmEnv
from constrained_envs.tasks import TASK_NAMES

COLUMNS = ("group", "name", "task", "metric", "value", "unit", "repeats")
#: Outputs of a complete run: the committed table and page (relative to the current directory).
COMMITTED_CSV, COMMITTED_DOC = Path("results/bench/bench.csv"), Path("docs/benchmarks.md")
#: Default output directory of any other run (``--quick``, a subset, ``--no-training``).
PARTIAL_DIR = Path("results/bench_partial")
ENV_OVERHEAD_TARGET = 2.0
CONTROLLER_TARGET_US = 8.0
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


def median_of(repeats: int, fn: Callable[..., float], *args: object, **kwargs: object) -> float:
    """Median of ``repeats`` calls ``fn(*args, **kwargs)`` (each returns one measurement)."""
    return statistics.median(fn(*args, **kwargs) for _ in range(repeats))


def _raw_loop(sim, steps: int) -> float:
    """CPU seconds of ``steps`` raw physics steps at zero torque in ``sim``'s client: set torques,
    step, read joint states and contact points (the env's PyBullet calls, nothing else)."""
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
    env = ConstrainedArmEnv(task)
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
    env = ConstrainedArmEnv(task, control_hz=control_hz)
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
    env = ConstrainedArmEnv(task, control_hz=control_hz, **kwargs)
    elapsed, _ = _timed_episodes(env, env_steps)
    env.close()
    return env_steps / elapsed


def controller_samples(task: str) -> tuple[list, object]:
    """(measurement, reference) pairs of a short zero-action rollout of the task at 1 kHz (what a prior
    would be given, read through the env's public ``measurement`` and ``physics_step``) and its context."""
    env = ConstrainedArmEnv(task, control_hz=1000)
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
    ConstrainedArmEnv(task).close()
    gc.collect()
    rss0 = _rss_mb()
    t0 = _clock()
    envs = [ConstrainedArmEnv(task) for _ in range(count)]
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
    """Write the CSV and the Markdown page, each atomically (:mod:`agents.atomic`)."""
    buffer = io.StringIO(newline="")
    writer = csv.writer(buffer)
    writer.writerow(COLUMNS)
    for r in rows:
        writer.writerow([r.group, r.name, r.task, r.metric, f"{r.value:.6g}", r.unit, r.repeats])
    atomic_write_text(csv_path, buffer.getvalue())
    atomic_write_text(doc, render_markdown(rows, command, complete))


def render_markdown(rows: list[Row], command: str, complete: bool) -> str:
    """The page: ``command`` (the command line of the run), the machine, the table of ``rows``."""
    lines = [
        "# Benchmarks",
        "",
        f"Regenerated by `{command}`" + ("" if complete else " (a quick or partial run)")
        + "; do not edit by hand.",
        f"Machine: {machine_description()}.",
        "",
        "Medians over the repeats given, in CPU time. `overhead_ratio` is the physics-step rate of the raw loop",
        "replaying the env's trajectory divided by the env's, measured in the same round (target ≤",
        f"{ENV_OVERHEAD_TARGET} at 100 Hz); `overhead_ratio_free_raw` divides the free-running raw loop's rate",
        f"instead. Controllers target ≤ {CONTROLLER_TARGET_US:.0f} µs per call. The study rows evaluate the same",
        "equal batches on Ray (`ray_evaluation`) and in a plain process pool (`process_pool_evaluation`);",
        "`machine_cpu_loop` is what this machine gives two independent CPU-bound processes (a pure-Python",
        "loop in two processes over one), the ceiling of both; each scaling (and `scaling_over_machine`, Ray's",
        "over the machine's) is the median of per-round ratios, a round measuring all of them back to back.",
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
        from agents.experiments.study.benchmark import study_rows  # Ray: only with the study extra

        rows += bench_training(args.quick) + bench_evaluation(args.quick) + [Row(**r) for r in study_rows(args.quick)]
    for r in rows:
        print(f"{r.group:12s} {r.name:22s} {r.task:17s} {r.metric:26s} {r.value:12.4g} {r.unit}")
    complete = is_complete(args)
    write_outputs(rows, csv_path, doc, " ".join(["constrained-bench", *argv]), complete)
    print(f"wrote {csv_path} and {doc}" + ("" if complete else " (a quick or partial run)"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
