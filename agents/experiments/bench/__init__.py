"""Throughput benchmarks (``constrained-bench``): what they measure and how a run is assembled.

:mod:`~agents.experiments.bench.core` the simulator (raw physics loop, ``env.step``, controllers,
construction); :mod:`~agents.experiments.bench.training` training throughput per configuration beside
the defaults it replaced, the ``VecEnv`` with full and lean ``info``, ``predict`` per call;
:mod:`~agents.experiments.bench.evaluation` baseline evaluation with 1 and 2 workers; the study's Ray
rows come from :mod:`agents.experiments.study.benchmark`; :mod:`~agents.experiments.bench.report`
where and what a run writes. :func:`run_rows` measures what :class:`BenchOptions` select.
Numbers, never assertions.
"""

from __future__ import annotations

from dataclasses import dataclass

from agents.experiments.bench.rows import COLUMNS, Row


@dataclass(frozen=True)
class BenchOptions:
    """What to measure: ``quick`` (few steps and repeats), the ``tasks`` and ``controllers`` of the simulator
    rows (``None``: every controller), ``training`` (the training, inference, evaluation and study rows)."""

    quick: bool
    tasks: tuple[str, ...]
    controllers: tuple[str, ...] | None
    training: bool

    def complete(self) -> bool:
        """Everything at full length: the only kind of run that may replace the committed figures."""
        from baselines import controller_names
        from constrained_envs.tasks import TASK_NAMES

        every_controller = self.controllers is None or set(self.controllers) == set(controller_names())
        return not self.quick and set(self.tasks) == set(TASK_NAMES) and every_controller and self.training


def run_rows(options: BenchOptions) -> list[Row]:
    """Every row :class:`BenchOptions` select, in the page's order."""
    from agents.experiments.bench.core import bench_core

    rows = bench_core(options.quick, options.tasks, options.controllers)
    if options.training:
        from agents.experiments.bench.evaluation import bench_evaluation
        from agents.experiments.bench.training import bench_inference, bench_training, bench_vec_env
        from agents.experiments.study.benchmark import study_rows  # Ray: only with the study extra

        rows += bench_training(options.quick) + bench_vec_env(options.quick) + bench_inference(options.quick)
        rows += bench_evaluation(options.quick) + [Row(**r) for r in study_rows(options.quick)]
    return rows


__all__ = ["COLUMNS", "BenchOptions", "Row", "run_rows"]
