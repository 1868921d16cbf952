"""What a study has to do: its baseline rows, tuned methods, trials and evaluation jobs.

Baseline rows are :class:`agents.specs.PolicySpec` objects, one per controller
that can serve the task and gain set of ``baselines.gain_sets``: ``paper``
(label ``<name>@paper``, only where the controller's file has a paper set that
differs from its default), ``default`` (label ``<name>``) and ``tuned``
(label ``<name>@tuned``: the default set with the tuned gains, known once
that method's tuning is finished). Every policy is evaluated on the same
episodes of the task's ``in_distribution``, ``control`` and ``held_out``
scenarios (``reset(seed = seed · 1000 + episode)``), so the comparisons are
paired.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from functools import cache
from itertools import groupby
from pathlib import Path
from typing import Any

from agents.experiments.study.config import StudyConfig
from agents.experiments.study.trials import Trial
from agents.results import Key
from agents.specs import BASELINE, Job, PolicySpec, expand_scenarios, parse_policy, plan_jobs

GROUPS = ("in_distribution", "control", "held_out")


def evaluation_scenarios(study: StudyConfig, task: str) -> dict[str, list[str]]:
    """``{"in_distribution": [...], "control": [...], "held_out": [...]}`` scenario names (suites expanded)."""
    plan = study.tasks[task]
    return {g: expand_scenarios(getattr(plan, g)) for g in GROUPS}


def all_scenarios(study: StudyConfig, task: str) -> list[str]:
    return [s for names in evaluation_scenarios(study, task).values() for s in names]


@cache
def _serves(controller: str, task: str) -> bool:
    """True if ``controller`` builds for ``task`` and the env accepts it as a prior."""
    import gymnasium as gym

    import constrained_envs  # noqa: F401  (registers the IDs)
    from agents.specs import env_id_of
    from baselines import make_controller

    try:
        env = gym.make(env_id_of(task), prior=make_controller(controller, task=task), residual_scale=0.0,
                       disable_env_checker=True)
    except ValueError:
        return False
    env.close()
    return True


def controllers_by_task(study: StudyConfig) -> dict[str, list[str]]:
    """The study's baseline controllers that can serve each task."""
    from baselines import controller_names

    names = controller_names() if study.baselines.controllers == "all" else list(study.baselines.controllers)
    return {task: [c for c in names if _serves(c, task)] for task in study.tasks}


def _has_own_paper_set(controller: str, task: str) -> bool:
    from baselines import load_gains

    try:
        return load_gains(controller, task, "paper") != load_gains(controller, task)
    except ValueError:
        return False


def tuned_spec(controller: str, gains: Mapping[str, Any]) -> PolicySpec:
    """The ``<name>@tuned`` row: the default gain set with ``gains`` set over it."""
    items = tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in gains.items()))
    label = f"{controller}@tuned"
    return PolicySpec(text=label, label=label, kind=BASELINE, controller=controller, gains=items)


def fixed_baseline_specs(study: StudyConfig, task: str) -> list[PolicySpec]:
    """The ``paper`` and ``default`` rows of ``task`` (those the study's gain sets ask for)."""
    specs = []
    for c in controllers_by_task(study)[task]:
        if "paper" in study.baselines.gain_sets and _has_own_paper_set(c, task):
            specs.append(parse_policy(f"{c}@paper"))
        if "default" in study.baselines.gain_sets:
            specs.append(parse_policy(c))
    return specs


def jobs_of(study: StudyConfig, spec: PolicySpec, task: str, done: set[Key]) -> list[Job]:
    """Every evaluation episode of ``spec`` on ``task`` whose key is not in ``done``."""
    jobs, _ = plan_jobs([spec], [task], list(study.evaluation.seeds), study.evaluation.episodes,
                        all_scenarios(study, task))
    return [j for j in jobs if j.key not in done]


def trial_spec(trial: Trial, work: str | Path) -> PolicySpec:
    spec = parse_policy(str(trial.run_dir(work)))
    if spec.label != trial.label:
        raise RuntimeError(f"run directory label {spec.label!r} is not the trial's {trial.label!r}")
    return spec


def trial_jobs(study: StudyConfig, trials: Iterable[Trial], work: str | Path, done: set[Key]) -> list[Job]:
    """Every finished trial on its task's evaluation scenarios (jobs whose key is in ``done`` left out)."""
    return [j for t in trials for j in jobs_of(study, trial_spec(t, work), t.task, done)]


def missing_rows(study: StudyConfig, trial: Trial, done: set[Key]) -> bool:
    """True if some evaluation row of ``trial`` is not in ``done``."""
    scenarios = all_scenarios(study, trial.task)
    return any((trial.label, trial.task, s, e, sc) not in done for sc in scenarios
               for s in study.evaluation.seeds for e in range(study.evaluation.episodes))


def batches(jobs: list[Job]) -> list[list[Job]]:
    """Jobs grouped by (policy, task, scenario): one Ray task each (one agent load, one env per episode)."""
    def key(j: Job) -> tuple[str, str, str]:
        return (j.spec.label, j.task, j.scenario)

    return [list(g) for _, g in groupby(sorted(jobs, key=key), key=key)]


__all__ = ["GROUPS", "all_scenarios", "batches", "controllers_by_task", "evaluation_scenarios",
           "fixed_baseline_specs", "jobs_of", "missing_rows", "trial_jobs", "trial_spec", "tuned_spec"]
