"""Evaluation throughput: every baseline on every task it serves, with 1 and 2 worker processes (wall time)."""

from __future__ import annotations

import time

from agents.experiments.bench.rows import Row, median_of
from baselines import controller_names
from constrained_envs.tasks import TASK_NAMES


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



__all__ = ["bench_evaluation", "evaluation_rate"]
