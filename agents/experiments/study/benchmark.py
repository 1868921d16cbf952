"""Throughput of the study's Ray machinery: evaluation episodes per second with 1 and 2 workers, Ray start.

:func:`evaluation_throughput` evaluates the same baseline episodes (Ray tasks
of one policy × task × scenario batch each, as the study does) on an embedded
local Ray with ``workers`` CPUs and returns episodes per second of wall time;
the scaling from 1 to 2 workers is the ratio of the two rates. The study's
overhead and trials per hour come from a real run (``cost.md``). Numbers, not
assertions: ``constrained-bench`` prints them.
"""

from __future__ import annotations

import os
import time

from agents.experiments.study.tasks import evaluate_jobs
from agents.specs import parse_policy, plan_jobs

#: What is evaluated: every baseline that serves the task, on a varied-start scenario.
BENCH_TASK, BENCH_SCENARIO = "CircleConstraint", "varied_start"
BENCH_POLICIES = ("parra_vega_force", "su_stepanenko", "pd", "slotine_li")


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
        batches = []
        for name in BENCH_POLICIES:
            jobs, _ = plan_jobs([parse_policy(name)], [BENCH_TASK], [0], episodes_per_batch, BENCH_SCENARIO)
            batches.append(jobs)
        t1 = time.perf_counter()
        results = ray.get([remote.remote(b) for b in batches])
        seconds = time.perf_counter() - t1
    finally:
        ray.shutdown()
    n = sum(len(r) for r, _ in results)
    return {"ray_start_s": start, "episodes": float(n), "seconds": seconds, "episodes_per_s": n / seconds}





def study_rows(quick: bool) -> list[dict[str, object]]:
    """Rows of ``constrained-bench`` (its ``COLUMNS``): Ray start, study evaluation episodes/s with 1 and 2
    Ray workers (the median of the repeats) and the scaling ratio."""
    import statistics

    reps, per_batch = (1, 2) if quick else (3, 6)
    runs = {w: [evaluation_throughput(w, per_batch) for _ in range(reps)] for w in (1, 2)}
    rate = {w: statistics.median(r["episodes_per_s"] for r in rs) for w, rs in runs.items()}
    start = statistics.median(r["ray_start_s"] for rs in runs.values() for r in rs)
    row = {"group": "study", "name": "ray_evaluation", "task": BENCH_TASK, "repeats": reps}
    return [{**row, "metric": "ray_start_s", "value": start, "unit": "s"},
            {**row, "metric": "episodes_per_s_1worker", "value": rate[1], "unit": "1/s"},
            {**row, "metric": "episodes_per_s_2workers", "value": rate[2], "unit": "1/s"},
            {**row, "metric": "scaling_2_over_1", "value": rate[2] / rate[1], "unit": "x"}]
__all__ = ["BENCH_POLICIES", "BENCH_SCENARIO", "BENCH_TASK", "evaluation_throughput", "study_rows"]
