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
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictInt,
    StrictStr,
    ValidationError,
    field_validator,
    model_validator,
)

#: The algorithms a study can train (names of :data:`agents.factory.ALGOS`).
STUDY_ALGOS = ("residual_sac", "residual_ppo", "sac", "ppo")
RESIDUAL = frozenset({"residual_sac", "residual_ppo"})
STUDY_DIR = Path(__file__).resolve().parents[3] / "configs" / "studies"

PositiveInt = Annotated[StrictInt, Field(gt=0)]
Seed = Annotated[StrictInt, Field(ge=0, lt=2**31)]
FiniteFloat = Annotated[float, Field(strict=True, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class AlgorithmPlan(_Strict):
    """Training budget of one algorithm."""

    timesteps: PositiveInt
    seeds: Annotated[list[Seed], Field(min_length=1)]
    curve_interval: PositiveInt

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


class TaskPlan(_Strict):
    """What is trained and evaluated on one task."""

    priors: Annotated[list[StrictStr], Field(min_length=1)]
    headline: StrictStr
    failure_value: Annotated[FiniteFloat, Field(gt=0)]
    train_scenario: StrictStr | Annotated[list[StrictStr], Field(min_length=1)]
    in_distribution: Annotated[list[StrictStr], Field(min_length=1)]
    held_out: Annotated[list[StrictStr], Field(min_length=1)]

    @property
    def train_scenarios(self) -> list[str]:
        """The training scenario(s) as a list."""
        return [self.train_scenario] if isinstance(self.train_scenario, str) else list(self.train_scenario)


class EvaluationPlan(_Strict):
    seeds: Annotated[list[Seed], Field(min_length=1)]
    episodes: Annotated[StrictInt, Field(gt=0, le=1000)]


class CurvePlan(_Strict):
    seed: Seed
    episodes: Annotated[StrictInt, Field(gt=0, le=1000)]


class StudyConfig(_Strict):
    """A whole study (see the module docstring)."""

    name: StrictStr
    description: StrictStr
    algorithms: dict[Literal["residual_sac", "residual_ppo", "sac", "ppo"], AlgorithmPlan]
    tasks: Annotated[dict[StrictStr, TaskPlan], Field(min_length=1)]
    baselines: Literal["all"] | Annotated[list[StrictStr], Field(min_length=1)]
    evaluation: EvaluationPlan
    curves: CurvePlan
    bootstrap_reps: Annotated[StrictInt, Field(ge=100)]

    @model_validator(mode="after")
    def _seeds_apart(self) -> StudyConfig:
        if self.curves.seed in self.evaluation.seeds:
            raise ValueError(f"curves.seed {self.curves.seed} is also an evaluation seed: the learning curves "
                             "must not evaluate on the evaluation episodes")
        if not self.algorithms:
            raise ValueError("algorithms: at least one of " + ", ".join(STUDY_ALGOS))
        return self


def _format(exc: ValidationError, source: str) -> str:
    """One line per error: ``<source>: <field path> <message>, got <value>``."""
    lines = []
    for err in exc.errors():
        path = ".".join(str(p) for p in err["loc"]) or "(top level)"
        msg = err["msg"].removeprefix("Value error, ")
        got = "" if err["type"] == "missing" else f", got {err.get('input')!r}"
        lines.append(f"{source}: {path}: {msg}{got}")
    return "; ".join(lines)


def parse_study(data: Any, source: str = "study") -> StudyConfig:
    """A :class:`StudyConfig` from a mapping, with every name checked against the registries.

    Raises ``ValueError`` naming the field path (e.g. ``tasks.WallPolish.priors``)."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: a study must be a mapping, got {type(data).__name__}")
    try:
        study = StudyConfig.model_validate(data)
    except ValidationError as exc:
        raise ValueError(_format(exc, source)) from None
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
        for name in ("train_scenario", "in_distribution", "held_out"):
            value = getattr(plan, name)
            try:
                groups[name] = expand_scenarios(value)
            except ValueError as exc:
                raise ValueError(f"{where}.{name}: {exc}") from None
        seen = set(groups["train_scenario"])
        overlap = sorted(seen & set(groups["held_out"]))
        if overlap:
            raise ValueError(f"{where}.held_out: {overlap} are training scenarios; held-out scenarios must be "
                             f"unseen in training ({known_scenarios()})")
    if study.baselines != "all":
        for name in study.baselines:
            if name not in controllers:
                raise ValueError(f"{source}: baselines: unknown controller {name!r}; known: {controllers} or 'all'")


def load_study(name_or_path: str | Path) -> StudyConfig:
    """The study ``configs/studies/<name>.yaml``, or a YAML file by path (``ValueError`` naming the file)."""
    path = Path(name_or_path)
    if not path.suffix:
        candidate = STUDY_DIR / f"{name_or_path}.yaml"
        if not candidate.is_file():
            known = sorted(p.stem for p in STUDY_DIR.glob("*.yaml"))
            raise ValueError(f"unknown study {str(name_or_path)!r}: no {candidate}; known: {known} or a YAML path")
        path = candidate
    if not path.is_file():
        raise ValueError(f"study file {path} not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{path} is not valid YAML: {exc}") from None
    return parse_study(data, source=str(path))


__all__ = ["RESIDUAL", "STUDY_ALGOS", "AlgorithmPlan", "StudyConfig", "TaskPlan", "load_study", "parse_study"]
