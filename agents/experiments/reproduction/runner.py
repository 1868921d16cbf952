"""Run the paper reproduction: the experiments' runs on worker processes, then metrics.csv, figures, REPORT.md.

Stage 1 runs the experiments asked for; stage 2 (when Identification is
among them) the IdentifiedStart runs, which start from the θ̂ identified in
stage 1 (seed 000 Remark 3). Runs are independent and deterministic, so the
worker count changes only the wall-clock time.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing import Pool
from pathlib import Path

from agents.experiments.reproduction.claims import ClaimVerdict
from agents.experiments.reproduction.figures import figures
from agents.experiments.reproduction.report import write_csv, write_report
from agents.experiments.reproduction.runs import Run, experiment_runs, identified_runs
from agents.experiments.reproduction.simulation import RunResult, execute
from constrained_envs.tasks import make_task


@dataclass(frozen=True)
class Reproduction:
    """What :func:`reproduce` made: every run's result, the claims' verdicts and the wall-clock time (s)."""

    results: list[RunResult]
    verdicts: list[ClaimVerdict]
    seconds: float


def _execute(job: tuple[Run, str]) -> RunResult:
    run, out = job
    return execute(run, out)


def _duration(run: Run) -> float:
    return run.duration if run.duration is not None else make_task(run.task, **run.task_overrides).config.duration


def run_all(runs: Sequence[Run], out: Path, workers: int) -> list[RunResult]:
    """Execute ``runs`` on ``workers`` processes (the longest first, so the workers finish together), in order."""
    order = sorted(range(len(runs)), key=lambda i: -_duration(runs[i]))
    jobs = [(runs[i], str(out)) for i in order]
    if workers > 1:
        with Pool(workers) as pool:
            done = pool.map(_execute, jobs, chunksize=1)
    else:
        done = [_execute(job) for job in jobs]
    results: list[RunResult | None] = [None] * len(runs)
    for i, r in zip(order, done):
        results[i] = r
    return results  # type: ignore[return-value]


def reproduce(out: Path, names: Sequence[str], workers: int) -> Reproduction:
    """Run the experiments ``names`` (and their follow-ups) into ``out``; write metrics.csv, figures, REPORT.md."""
    exps = experiment_runs()
    t0 = time.perf_counter()
    results = run_all([r for n in names for r in exps[n]], out, workers)
    if "Identification" in names:
        results += run_all(identified_runs(results), out, workers)
    write_csv(results, out / "metrics.csv")
    figs = figures(results, out)
    verdicts = write_report(results, out, time.perf_counter() - t0, figs)
    return Reproduction(results, verdicts, time.perf_counter() - t0)


__all__ = ["Reproduction", "reproduce", "run_all"]
