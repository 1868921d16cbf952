"""Throughput benchmarks (``constrained-bench``): what they measure and how a run is assembled.

:mod:`~agents.experiments.bench.core` the simulator (raw physics loop, ``env.step``, controllers,
construction); :mod:`~agents.experiments.bench.panda` the same for the 7-joint Panda (and its
regressors); :mod:`~agents.experiments.bench.training` training throughput per configuration beside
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
        """Everything at full length: the only kind of run that may replace the committed figures
        (the Panda tasks included, so it needs the ``panda`` extra)."""
        from baselines import controller_names

        every_controller = self.controllers is None or set(self.controllers) == set(controller_names())
        return not self.quick and set(self.tasks) == set(all_tasks()) and every_controller and self.training


def all_tasks() -> tuple[str, ...]:
    """Every task the simulator rows can measure: the planar tasks, then the Panda's."""
    from constrained_envs.registration import PANDA_TASK_NAMES
    from constrained_envs.tasks import TASK_NAMES

    return (*TASK_NAMES, *PANDA_TASK_NAMES)


def run_rows(options: BenchOptions) -> list[Row]:
    """Every row :class:`BenchOptions` select, in the page's order (the Panda's after the planar simulator
    rows)."""
    from agents.experiments.bench.core import bench_core
    from agents.experiments.bench.panda import TASKS as PANDA_TASKS
    from agents.experiments.bench.panda import bench_panda

    planar = tuple(t for t in options.tasks if t not in PANDA_TASKS)
    panda = tuple(t for t in options.tasks if t in PANDA_TASKS)
    rows = bench_core(options.quick, planar, options.controllers) if planar else []
    if panda:
        rows += bench_panda(options.quick, panda, options.controllers)
    if options.training:
        from agents.experiments.bench.evaluation import bench_evaluation
        from agents.experiments.bench.training import bench_inference, bench_training, bench_vec_env
        from agents.experiments.study.benchmark import study_rows  # Ray: only with the study extra

        rows += bench_training(options.quick) + bench_vec_env(options.quick) + bench_inference(options.quick)
        rows += bench_evaluation(options.quick) + [Row(**r) for r in study_rows(options.quick)]
    return rows


__all__ = ["COLUMNS", "BenchOptions", "Row", "all_tasks", "run_rows"]
