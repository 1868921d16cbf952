"""What to evaluate: policy specs, tasks, scenarios and the job list (SPEC §5).

A *policy spec* is a string:

* a baseline name from :func:`baselines.controller_names` (``pd``,
  ``parra_vega_force``), optionally ``name@paper`` / ``name@stable`` for a
  labelled gain set of ``configs/baselines/<name>.yaml``;
* a trained run directory (``runs/sac/WallPolish_0``: ``model.zip`` and
  ``config.yaml`` with ``algo``, ``env_id``, ``env_kwargs``, ``seed``). An
  agent is evaluated on its own task only.

:func:`expand_scenarios` turns scenario and suite names into scenario names; a
scenario that only perturbs the contact or the surface (``contact``/``surface``
sections) has no effect on a task without a surface and is not run there
(:func:`scenario_skip_reason`). :func:`plan_jobs` makes one :class:`Job` per
(policy, task, scenario, seed, episode). How a job is run: :mod:`agents.evaluation`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from agents.results import Key

BASELINE, AGENT = "baseline", "agent"
#: Scenario sections that act on the tool-surface contact or the surface only (no effect without a surface).
SURFACE_SECTIONS = ("contact", "surface")
#: Episodes per seed: ``reset(seed=seed · EPISODE_SEED_STRIDE + episode)``.
EPISODE_SEED_STRIDE = 1000
ENV_PREFIX, ENV_SUFFIX = "constrained_envs/", "-v0"


class NotApplicable(Exception):
    """The policy cannot serve this task (reported as skipped, not as a failure)."""


@dataclass(frozen=True)
class PolicySpec:
    """A parsed policy spec; ``label`` is the CSV ``policy`` value.

    Baselines: ``controller`` and ``gain_set`` (``None`` = the file's default), and ``gains``: explicit
    ``(name, value)`` pairs set over the gain set (e.g. a study's tuned gains; vectors as tuples).
    Agents: ``run_dir`` (absolute), ``algo`` and the training ``env_id``.
    """

    text: str
    label: str
    kind: str
    controller: str | None = None
    gain_set: str | None = None
    gains: tuple[tuple[str, object], ...] = ()
    run_dir: str | None = None
    algo: str | None = None
    env_id: str | None = None

    @property
    def task(self) -> str | None:
        """The task an agent was trained on (``None`` for a baseline)."""
        return task_name(self.env_id) if self.env_id else None


@dataclass(frozen=True)
class Job:
    """One episode to evaluate; ``write_row=False`` re-runs a finished episode for its trace only."""

    spec: PolicySpec
    task: str
    seed: int
    episode: int
    scenario: str = "nominal"
    out_dir: str | None = None
    record_trace: bool = False
    write_row: bool = True

    @property
    def key(self) -> Key:
        return (self.spec.label, self.task, self.seed, self.episode, self.scenario)


# --- specs, tasks, scenarios -----------------------------------------------------------------
def task_names() -> tuple[str, ...]:
    """The planar tasks: what the commands run by default."""
    from constrained_envs.tasks import TASK_NAMES

    return tuple(TASK_NAMES)


def known_task_names() -> tuple[str, ...]:
    """Every task an ID may name: the planar tasks, then the Panda's (``constrained_envs.registration``:
    naming them loads no pinocchio)."""
    from constrained_envs.registration import PANDA_TASK_NAMES

    return (*task_names(), *PANDA_TASK_NAMES)


def env_id_of(task: str) -> str:
    return f"{ENV_PREFIX}{task}{ENV_SUFFIX}"


def task_name(env_id: str) -> str:
    """``constrained_envs/WallPolish-v0`` -> ``WallPolish`` (``ValueError`` if not one of ours)."""
    name = env_id.removeprefix(ENV_PREFIX).removesuffix(ENV_SUFFIX)
    if env_id != env_id_of(name) or name not in known_task_names():
        raise ValueError(f"unknown env id {env_id!r}; known: {[env_id_of(t) for t in known_task_names()]}")
    return name


def resolve_task(text: str) -> str:
    """A task name from ``WallPolish``, ``WallPolish-v0`` or ``constrained_envs/WallPolish-v0``."""
    name = text.removeprefix(ENV_PREFIX).removesuffix(ENV_SUFFIX)
    if name not in known_task_names():
        raise ValueError(f"unknown task {text!r}; known: {list(known_task_names())}")
    return name


def known_scenarios() -> str:
    """The known scenario and suite names, for error messages and ``--help``."""
    from constrained_envs.scenarios import scenario_names, suite_names

    return f"scenarios: {', '.join(scenario_names())}; suites: {', '.join(suite_names())}"


def check_scenario(scenario: str | None) -> str:
    """A scenario name of :func:`constrained_envs.scenarios.scenario_names` (``None`` = ``nominal``)."""
    from constrained_envs.scenarios import scenario_names, suite_members, suite_names

    scenario = "nominal" if scenario is None else str(scenario)
    if scenario in scenario_names():
        return scenario
    if scenario in suite_names():
        raise ValueError(f"{scenario!r} is a scenario suite (members {list(suite_members(scenario))}): "
                         "expand it with expand_scenarios")
    raise ValueError(f"unknown scenario {scenario!r}; known {known_scenarios()}")


def expand_scenarios(names: str | Sequence[str] | None) -> list[str]:
    """Scenario names from scenario and suite names (a suite gives its members), in order, without repeats.

    A name that is both a scenario and a suite (``nominal``, ``paper``) is the scenario. Unknown
    names are a ``ValueError`` listing the known scenarios and suites.
    """
    from constrained_envs.scenarios import scenario_names, suite_members, suite_names

    names = ["nominal"] if names is None else [names] if isinstance(names, str) else list(names)
    if not names:
        raise ValueError("no scenario given")
    out: list[str] = []
    unknown = []
    for name in names:
        if name in scenario_names():
            out.append(name)
        elif name in suite_names():
            out += suite_members(name)
        else:
            unknown.append(name)
    if unknown:
        raise ValueError(f"unknown scenario(s) {unknown}; known {known_scenarios()}")
    return list(dict.fromkeys(out))


@cache
def _task_has_surface(task: str) -> bool:
    from constrained_envs.registration import PANDA_TASK_NAMES

    if task in PANDA_TASK_NAMES:  # read from the task's file: building a Panda task solves its IK
        from constrained_envs.config_files import packaged_path, read_mapping

        return "normal" in read_mapping(packaged_path("tasks", task), f"configs/tasks/{task}.yaml")
    from constrained_envs.tasks import make_task

    return make_task(task).surface is not None


def scenario_skip_reason(task: str, scenario: str) -> str | None:
    """Why ``scenario`` is not run on ``task`` (it only perturbs a surface the task lacks), or ``None``."""
    from constrained_envs.scenarios import load_scenario

    scn = load_scenario(scenario)
    sections = {k.split(".", 1)[0] for k in scn.params}
    if sections and sections <= set(SURFACE_SECTIONS) and not _task_has_surface(task):
        return (f"scenario {scenario!r} only perturbs the {'/'.join(sorted(sections))} and task {task!r} "
                "has no surface (no effect)")
    return None


def parse_policy(text: str) -> PolicySpec:
    """A :class:`PolicySpec` from a baseline name (``name[@gain_set]``) or a run directory.

    Raises ``ValueError`` naming the known baselines for an unknown name, and
    saying what is missing for a run directory that is not usable.
    """
    from baselines import controller_names
    from baselines.base import GAIN_SETS

    name, at, gain_set = text.partition("@")
    known = controller_names()
    if name in known:
        if at and gain_set not in GAIN_SETS:
            raise ValueError(f"unknown gain set {gain_set!r} in {text!r}; known: {list(GAIN_SETS)}")
        return PolicySpec(text=text, label=text, kind=BASELINE, controller=name, gain_set=gain_set or None)
    path = Path(text).expanduser()
    if os.sep in text or "/" in text or path.exists():
        return _parse_run_dir(text, path)
    raise ValueError(
        f"unknown policy {text!r}: not a baseline (known: {', '.join(known)}; "
        f"'name@paper' for a paper gain set) and not an existing run directory"
    )


def _parse_run_dir(text: str, path: Path) -> PolicySpec:
    from constrained_envs.config_files import read_yaml

    if not path.is_dir():
        raise ValueError(f"run directory {text!r} does not exist")
    missing = [f for f in ("model.zip", "config.yaml") if not (path / f).is_file()]
    if missing:
        raise ValueError(f"run directory {text!r} lacks {missing} (not a finished training run?)")
    config = read_yaml(path / "config.yaml")
    if not isinstance(config, dict) or not {"algo", "env_id"} <= set(config):
        raise ValueError(f"{path / 'config.yaml'} must hold at least 'algo' and 'env_id'")
    env_id = str(config["env_id"])
    try:
        task_name(env_id)
    except ValueError as exc:
        raise ValueError(f"run directory {text!r} was trained on an incompatible env: {exc}") from None
    full = path.resolve()
    return PolicySpec(text=text, label=f"{full.parent.name}/{full.name}", kind=AGENT,
                      run_dir=str(full), algo=str(config["algo"]), env_id=env_id)


def plan_jobs(
    specs: list[PolicySpec], tasks: list[str], seeds: list[int], episodes: int,
    scenario: str | Sequence[str] = "nominal", out_dir: str | Path | None = None, record_trace: bool = False,
) -> tuple[list[Job], list[dict[str, str]]]:
    """Every (policy, task, seed, episode, scenario) job, and the pairs not evaluated.

    ``scenario`` is one name or several (scenario or suite names, see
    :func:`expand_scenarios`). Agents only run on the task they were trained
    on; an agent whose task is not among ``tasks`` is a ``ValueError``. A
    scenario without effect on a task (:func:`scenario_skip_reason`) is not
    run there: it is a ``not_run`` record with its ``scenario``.
    """
    scenarios = expand_scenarios(scenario)
    if episodes < 1 or episodes > EPISODE_SEED_STRIDE:
        raise ValueError(f"episodes must be in 1..{EPISODE_SEED_STRIDE}, got {episodes}")
    if any(s < 0 for s in seeds):
        raise ValueError(f"seeds must be >= 0, got {seeds}")
    labels = [s.label for s in specs]
    dupes = sorted({x for x in labels if labels.count(x) > 1})
    if dupes:
        raise ValueError(f"policies given twice (or two run dirs with the same label): {dupes}")
    jobs, not_run = [], []
    for spec in specs:
        if spec.kind == AGENT and spec.task not in tasks:
            raise ValueError(f"agent {spec.text!r} was trained on {spec.task}, which is not among the tasks {tasks}")
        for task in tasks:
            if spec.kind == AGENT and task != spec.task:
                not_run.append({"policy": spec.label, "task": task, "reason": f"agent trained on {spec.task}"})
                continue
            for scn in scenarios:
                reason = scenario_skip_reason(task, scn)
                if reason is not None:
                    not_run.append({"policy": spec.label, "task": task, "scenario": scn, "reason": reason})
                    continue
                for seed in seeds:
                    for e in range(episodes):
                        jobs.append(Job(spec, task, int(seed), e, scn,
                                        None if out_dir is None else str(out_dir), record_trace))
    return jobs, not_run


__all__ = [
    "AGENT", "BASELINE", "EPISODE_SEED_STRIDE", "SURFACE_SECTIONS", "Job", "NotApplicable", "PolicySpec",
    "check_scenario", "env_id_of", "expand_scenarios", "known_scenarios", "parse_policy", "plan_jobs",
    "known_task_names", "resolve_task", "scenario_skip_reason", "task_name", "task_names",
]
