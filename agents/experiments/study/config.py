"""The study definition: a validated YAML file (``configs/studies/<name>.yaml``).

A study asks: do SAC, PPO and residual RL on top of the papers' controllers
beat the adaptive controllers, where, and at what sample cost? Its file names

* ``algorithms``: for each of ``residual_sac``, ``residual_ppo``, ``sac``,
  ``ppo`` the training budget (env steps), the training seeds and the
  learning-curve interval (env steps);
* ``tasks``: for each task its priors (the controllers residual agents are
  trained on), the headline metric (a column of
  :data:`constrained_envs.metrics.METRIC_COLUMNS`) and the value an episode
  that terminates early scores on it (``failure_value``, in the metric's SI
  unit), the training scenario (one name or a list: domain randomisation), and
  the evaluation scenarios split into ``in_distribution`` and ``held_out``
  (never seen in training);
* ``baselines``: ``all`` (every registered controller that can serve the task)
  or a list of names: each is a zero-training row;
* ``evaluation``: the evaluation seeds and episodes per seed (every policy runs
  the same episodes: ``reset(seed = seed · 1000 + episode)``);
* ``curves``: the reset seed and number of episodes of the learning-curve
  evaluations (the training distribution on fixed seeds, distinct from the
  evaluation seeds);
* ``bootstrap_reps``: bootstrap resamples of every confidence interval.

Everything is required (the file is the one place a study's values live);
unknown keys, unknown names and impossible values are a ``ValueError`` naming
the field path and what is allowed, raised before anything is trained.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, get_args

from pydantic import Field, field_validator, model_validator

from constrained_envs.config_files import packaged_names, read_packaged, read_yaml
from constrained_envs.schema import StrictModel, integer, name, real, validate

#: The algorithms a study can train (names of :data:`agents.factory.ALGOS`), in report order.
StudyAlgo = Literal["residual_sac", "residual_ppo", "sac", "ppo"]
STUDY_ALGOS: tuple[str, ...] = get_args(StudyAlgo)
RESIDUAL = frozenset({"residual_sac", "residual_ppo"})
#: The packaged folder of study files (``configs/studies/``).
STUDY_FOLDER = "studies"

Seed = integer(0, 2**31 - 1)
Names = Annotated[list[name()], Field(min_length=1)]


class AlgorithmPlan(StrictModel):
    """Training budget of one algorithm: env steps, training seeds, learning-curve interval (env steps)."""

    timesteps: integer(1, 10**9, unit="env steps")
    seeds: Annotated[list[Seed], Field(min_length=1)]
    curve_interval: integer(1, 10**9, unit="env steps")

    @field_validator("seeds")
    @classmethod
    def _unique(cls, seeds: list[int]) -> list[int]:
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds must be distinct, got {seeds}")
        return seeds

    @model_validator(mode="after")
    def _interval(self) -> AlgorithmPlan:
        if self.curve_interval > self.timesteps:
            raise ValueError(f"curve_interval ({self.curve_interval}) must be <= timesteps ({self.timesteps})")
        return self


class TaskPlan(StrictModel):
    """What is trained and evaluated on one task (``failure_value`` in the headline metric's SI unit)."""

    priors: Names
    headline: name("a metric column name")
    failure_value: real(0.0, 1e6, low_open=True)
    train_scenario: name("a scenario name") | Names
    in_distribution: Names
    held_out: Names

    @property
    def train_scenarios(self) -> list[str]:
        """The training scenario(s) as a list."""
        return [self.train_scenario] if isinstance(self.train_scenario, str) else list(self.train_scenario)


class EvaluationPlan(StrictModel):
    seeds: Annotated[list[Seed], Field(min_length=1)]
    episodes: integer(1, 1000)


class CurvePlan(StrictModel):
    seed: Seed
    episodes: integer(1, 1000)


class StudyConfig(StrictModel):
    """A whole study (see the module docstring)."""

    name: name()
    description: name("a description")
    algorithms: Annotated[dict[StudyAlgo, AlgorithmPlan],
                          Field(min_length=1)]
    tasks: Annotated[dict[name("a task name"), TaskPlan], Field(min_length=1)]
    baselines: Literal["all"] | Names
    evaluation: EvaluationPlan
    curves: CurvePlan
    bootstrap_reps: integer(100, 10**6)

    @model_validator(mode="after")
    def _seeds_apart(self) -> StudyConfig:
        if self.curves.seed in self.evaluation.seeds:
            raise ValueError(f"curves.seed {self.curves.seed} is also an evaluation seed: the learning curves "
                             "must not evaluate on the evaluation episodes")
        return self


def parse_study(data: Any, source: str = "study") -> StudyConfig:
    """A :class:`StudyConfig` from a mapping, with every name checked against the registries.

    Raises ``ValueError`` naming the field path (e.g. ``tasks.WallPolish.priors``)."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: a study must be a mapping, got {type(data).__name__}")
    study = validate(StudyConfig, data, source)
    _check_names(study, source)
    return study


def _check_names(study: StudyConfig, source: str) -> None:
    """Tasks, priors, baselines, headline metrics and scenarios must exist; held-out must be unseen."""
    from agents.specs import expand_scenarios, known_scenarios
    from baselines import controller_names
    from constrained_envs.metrics import METRIC_COLUMNS
    from constrained_envs.tasks import TASK_NAMES

    controllers = controller_names()
    for task, plan in study.tasks.items():
        where = f"{source}: tasks.{task}"
        if task not in TASK_NAMES:
            raise ValueError(f"{source}: tasks: unknown task {task!r}; known: {list(TASK_NAMES)}")
        for prior in plan.priors:
            if prior not in controllers:
                raise ValueError(f"{where}.priors: unknown controller {prior!r}; known: {controllers}")
        if len(set(plan.priors)) != len(plan.priors):
            raise ValueError(f"{where}.priors: listed twice: {plan.priors}")
        if plan.headline not in METRIC_COLUMNS:
            raise ValueError(f"{where}.headline: unknown metric {plan.headline!r}; known: {list(METRIC_COLUMNS)}")
        groups = {}
        for group in ("train_scenario", "in_distribution", "held_out"):
            try:
                groups[group] = expand_scenarios(getattr(plan, group))
            except ValueError as exc:
                raise ValueError(f"{where}.{group}: {exc}") from None
        seen = set(groups["train_scenario"])
        overlap = sorted(seen & set(groups["held_out"]))
        if overlap:
            raise ValueError(f"{where}.held_out: {overlap} are training scenarios; held-out scenarios must be "
                             f"unseen in training ({known_scenarios()})")
    if study.baselines != "all":
        for baseline in study.baselines:
            if baseline not in controllers:
                raise ValueError(f"{source}: baselines: unknown controller {baseline!r}; known: {controllers} "
                                 "or 'all'")


def load_study(name_or_path: str | Path) -> StudyConfig:
    """The packaged study ``configs/studies/<name>.yaml``, or a study YAML file by path
    (``ValueError`` naming the file, or the known study names)."""
    text = str(name_or_path)
    if not Path(text).suffix:
        if text not in packaged_names(STUDY_FOLDER):
            raise ValueError(f"unknown study {text!r}; known: {list(packaged_names(STUDY_FOLDER))} "
                             "or a YAML path")
        return parse_study(read_packaged(STUDY_FOLDER, text), source=f"configs/{STUDY_FOLDER}/{text}.yaml")
    return parse_study(read_yaml(Path(text)), source=text)


__all__ = ["RESIDUAL", "STUDY_ALGOS", "AlgorithmPlan", "StudyConfig", "TaskPlan", "load_study", "parse_study"]
