"""The study's evaluation jobs: every policy on the same episodes of every evaluation scenario.

Each trial's final model and each baseline run ``evaluation.episodes``
episodes per evaluation seed on every scenario of its task's
``in_distribution`` and ``held_out`` groups (:class:`agents.specs.Job`,
``reset(seed = seed · 1000 + episode)``): every policy meets exactly the same
start states and scenario draws, so the comparisons are paired. Baselines run
at the physics rate through the env's prior hook (:mod:`agents.evaluation`);
a baseline that cannot serve a task is recorded as skipped.
"""

from __future__ import annotations

from collections.abc import Iterable
from itertools import groupby
from pathlib import Path

from agents.experiments.study.config import StudyConfig
from agents.experiments.study.trials import Trial
from agents.results import Key
from agents.specs import Job, expand_scenarios, parse_policy, plan_jobs


def evaluation_scenarios(study: StudyConfig, task: str) -> dict[str, list[str]]:
    """``{"in_distribution": [...], "held_out": [...]}`` scenario names of ``task`` (suites expanded)."""
    plan = study.tasks[task]
    return {"in_distribution": expand_scenarios(plan.in_distribution), "held_out": expand_scenarios(plan.held_out)}


def scenario_group(study: StudyConfig, task: str, scenario: str) -> str:
    """``in_distribution`` or ``held_out`` (``ValueError`` for a scenario of neither group)."""
    for group, names in evaluation_scenarios(study, task).items():
        if scenario in names:
            return group
    raise ValueError(f"scenario {scenario!r} is not an evaluation scenario of {task}")


def _all_scenarios(study: StudyConfig, task: str) -> list[str]:
    groups = evaluation_scenarios(study, task)
    return groups["in_distribution"] + groups["held_out"]


def baseline_jobs(study: StudyConfig, done: set[Key]) -> list[Job]:
    """Every baseline on every task and evaluation scenario (jobs whose key is in ``done`` left out)."""
    from baselines import controller_names

    names = controller_names() if study.baselines == "all" else list(study.baselines)
    jobs: list[Job] = []
    for task in study.tasks:
        specs = [parse_policy(n) for n in names]
        j, _ = plan_jobs(specs, [task], list(study.evaluation.seeds), study.evaluation.episodes,
                         _all_scenarios(study, task))
        jobs += j
    return [j for j in jobs if j.key not in done]


def agent_jobs(study: StudyConfig, trials: Iterable[Trial], out: str | Path, done: set[Key]) -> list[Job]:
    """Every finished trial on its task's evaluation scenarios (jobs whose key is in ``done`` left out)."""
    jobs: list[Job] = []
    for trial in trials:
        spec = parse_policy(str(trial.run_dir(out)))
        if spec.label != trial.label:
            raise RuntimeError(f"run directory label {spec.label!r} is not the trial's {trial.label!r}")
        j, _ = plan_jobs([spec], [trial.task], list(study.evaluation.seeds), study.evaluation.episodes,
                         _all_scenarios(study, trial.task))
        jobs += j
    return [j for j in jobs if j.key not in done]


def batches(jobs: list[Job]) -> list[list[Job]]:
    """Jobs grouped by (policy, task, scenario): one Ray task each (one agent load, one env per episode)."""
    def key(j: Job) -> tuple[str, str, str]:
        return (j.spec.label, j.task, j.scenario)

    return [list(g) for _, g in groupby(sorted(jobs, key=key), key=key)]


__all__ = ["agent_jobs", "baseline_jobs", "batches", "evaluation_scenarios", "scenario_group"]
