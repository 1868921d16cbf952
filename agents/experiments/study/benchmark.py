"""Throughput of the study's Ray machinery: evaluation episodes per second with 1 and 2 workers, Ray start.

:func:`evaluation_throughput` evaluates the same baseline episodes (Ray tasks
of one policy × task × scenario batch each, as the study does) on an embedded
local Ray with ``workers`` CPUs and returns episodes per second of wall time;
the scaling from 1 to 2 workers is the ratio of the two rates. The work is
:data:`BATCHES` batches of equal size (one policy, one seed each), so two
workers can share it evenly: the ratio measures the parallel machinery, not
how unequal batches happen to pack.

Two references put the ratio in context, measured in the same round:
:func:`process_throughput` runs the same batches in the evaluation's plain
process pool (:func:`agents.evaluation.worker_pool`, no Ray), and
:func:`machine_scaling` runs a pure-Python CPU loop in one and in two
processes (what this machine's cores give two independent processes at best).
The study's overhead and trials per hour come from a real run
(``cost.md``). Numbers, not assertions: ``constrained-bench`` prints them.
"""

from __future__ import annotations

import os
import statistics
import time

from agents.evaluation import worker_pool
from agents.experiments.study.work import evaluate_jobs
from agents.specs import Job, parse_policy, plan_jobs

#: What is evaluated: one baseline on a varied-start scenario, :data:`BATCHES` batches (seeds 0, 1, …).
BENCH_TASK, BENCH_SCENARIO, BENCH_POLICY = "CircleConstraint", "varied_start", "parra_vega_force"
BATCHES = 4
#: Iterations of the pure-Python loop of :func:`machine_scaling` (about 2 s on one core here).
CPU_LOOP_ITERATIONS = 20_000_000


def bench_batches(episodes_per_batch: int) -> list[list[Job]]:
    """:data:`BATCHES` equal batches: :data:`BENCH_POLICY` on ``episodes_per_batch`` episodes of one seed each."""
    return [plan_jobs([parse_policy(BENCH_POLICY)], [BENCH_TASK], [seed], episodes_per_batch, BENCH_SCENARIO)[0]
            for seed in range(BATCHES)]


def evaluation_throughput(workers: int, episodes_per_batch: int = 4) -> dict[str, float]:
    """``{"ray_start_s", "episodes", "seconds", "episodes_per_s"}`` on ``workers`` local Ray CPUs."""
    import ray

    from agents.experiments.study.runner import WORKER_ENV

    os.environ.setdefault("RAY_AUTH_MODE", "disabled")
    t0 = time.perf_counter()
    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
             runtime_env={"env_vars": dict(WORKER_ENV)})
    start = time.perf_counter() - t0
    try:
        remote = ray.remote(num_cpus=1)(evaluate_jobs)
        ray.get([remote.remote([]) for _ in range(workers)])  # warm the workers (imports) before timing
        batches = bench_batches(episodes_per_batch)
        t1 = time.perf_counter()
        results = ray.get([remote.remote(b) for b in batches])
        seconds = time.perf_counter() - t1
    finally:
        ray.shutdown()
    n = sum(len(r) for r, _ in results)
    return {"ray_start_s": start, "episodes": float(n), "seconds": seconds, "episodes_per_s": n / seconds}


def process_throughput(workers: int, episodes_per_batch: int = 4) -> float:
    """Episodes per second of the same batches in a plain spawn process pool of ``workers`` (no Ray)."""
    batches = bench_batches(episodes_per_batch)
    with worker_pool(workers) as pool:
        pool.map(evaluate_jobs, [[] for _ in range(workers)], chunksize=1)  # imports before timing
        t0 = time.perf_counter()
        results = pool.map(evaluate_jobs, batches, chunksize=1)
        seconds = time.perf_counter() - t0
    return sum(len(r) for r, _ in results) / seconds


def cpu_loop(iterations: int) -> int:
    """A pure-Python loop (no memory traffic, no libraries): the work of :func:`machine_scaling`."""
    total = 0
    for i in range(iterations):
        total += i * i
    return total


def machine_scaling(iterations: int = CPU_LOOP_ITERATIONS) -> float:
    """Work per second of :func:`cpu_loop` in two processes at once over one process alone: this machine's
    ceiling for the scaling of two independent CPU-bound workers."""
    def rate(workers: int) -> float:
        with worker_pool(workers) as pool:
            pool.map(cpu_loop, [1] * workers, chunksize=1)
            t0 = time.perf_counter()
            pool.map(cpu_loop, [iterations] * workers, chunksize=1)
            return workers / (time.perf_counter() - t0)

    return rate(2) / rate(1)


def study_round(per_batch: int, loop_iterations: int) -> dict[str, float]:
    """One round, every measure back to back (so the ratios of a round share the machine's state):
    Ray with 1 and 2 workers, the process pool with 1 and 2, the machine's two-process scaling."""
    ray1, ray2 = evaluation_throughput(1, per_batch), evaluation_throughput(2, per_batch)
    pool1, pool2 = process_throughput(1, per_batch), process_throughput(2, per_batch)
    ray_scaling, machine = ray2["episodes_per_s"] / ray1["episodes_per_s"], machine_scaling(loop_iterations)
    return {"ray_start_s": statistics.median([ray1["ray_start_s"], ray2["ray_start_s"]]),
            "ray1": ray1["episodes_per_s"], "ray2": ray2["episodes_per_s"], "pool1": pool1, "pool2": pool2,
            "ray_scaling": ray_scaling, "pool_scaling": pool2 / pool1, "machine_scaling": machine,
            "ray_over_machine": ray_scaling / machine}


def study_rows(quick: bool) -> list[dict[str, object]]:
    """Rows of ``constrained-bench`` (its ``COLUMNS``): Ray start, study evaluation episodes/s with 1 and 2
    Ray workers and their scaling, the same batches in a plain process pool, the machine's own two-process
    scaling, and Ray's scaling over the machine's. Medians over rounds (:func:`study_round`); a scaling is
    the median of the rounds' own ratios, not a ratio of medians taken at different times."""
    reps, per_batch = (1, 2) if quick else (5, 6)
    rounds = [study_round(per_batch, CPU_LOOP_ITERATIONS // (10 if quick else 1)) for _ in range(reps)]

    def med(k: str) -> float:
        return statistics.median(r[k] for r in rounds)

    row = {"group": "study", "name": "ray_evaluation", "task": BENCH_TASK, "repeats": reps}
    pool_row = {**row, "name": "process_pool_evaluation"}
    return [{**row, "metric": "ray_start_s", "value": med("ray_start_s"), "unit": "s"},
            {**row, "metric": "episodes_per_s_1worker", "value": med("ray1"), "unit": "1/s"},
            {**row, "metric": "episodes_per_s_2workers", "value": med("ray2"), "unit": "1/s"},
            {**row, "metric": "scaling_2_over_1", "value": med("ray_scaling"), "unit": "x"},
            {**row, "metric": "scaling_over_machine", "value": med("ray_over_machine"), "unit": "x"},
            {**pool_row, "metric": "episodes_per_s_1worker", "value": med("pool1"), "unit": "1/s"},
            {**pool_row, "metric": "episodes_per_s_2workers", "value": med("pool2"), "unit": "1/s"},
            {**pool_row, "metric": "scaling_2_over_1", "value": med("pool_scaling"), "unit": "x"},
            {**row, "name": "machine_cpu_loop", "task": "-", "metric": "scaling_2_over_1",
             "value": med("machine_scaling"), "unit": "x"}]


__all__ = ["BATCHES", "BENCH_POLICY", "BENCH_SCENARIO", "BENCH_TASK", "bench_batches", "cpu_loop",
           "evaluation_throughput", "machine_scaling", "process_throughput", "study_round", "study_rows"]
