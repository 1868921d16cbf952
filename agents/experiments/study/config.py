"""The study definition: a validated YAML file (``configs/studies/<name>.yaml``).

A study asks: do SAC, PPO and residual RL on top of the papers' controllers
beat the adaptive controllers, where, at what sample and safety cost? Its file
names

* ``agents``: the agent *families*, each a name (the row of the study's
  tables, e.g. ``residual_sac`` or the ablation ``sac_clipped``) mapped to its
  algorithm (``residual_sac``, ``residual_ppo``, ``sac``, ``ppo``, or the SBX
  (JAX) SACs ``sbx_sac`` and ``residual_sbx_sac``), the reward
  variant it trains on (``dense`` or ``clipped``), its training budget (env
  steps), training seeds and learning-curve interval (env steps), where its
  hyperparameters come from (``tuning``: ``own`` — its own Optuna study;
  ``none`` — the packaged zoo config; or another family's name, whose tuned
  values it reuses) and ``overrides`` (``key=value`` strings applied last,
  e.g. a fixed update-to-data ratio for an ablation);
* ``tasks``: for each task (a planar task or a Panda task, ``PandaWallPolish``,
  ``PandaFineMotion``, ``PandaFreeMotion``: its priors need an n-joint form in
  :mod:`baselines.ndof` and its scenarios must apply in 7 joints,
  :mod:`constrained_envs.panda.scenario`) its priors (the controllers residual agents are
  trained on), the headline metric (a column of
  :data:`constrained_envs.metrics.METRIC_COLUMNS`) and ``failure_value`` (in
  the metric's SI unit: an episode that ends early scores it, and a surviving
  episode's error is capped at it, so a failure never beats a survivor: set it
  to the task's own termination limit), the training scenario (one name or a
  list: domain randomisation), the evaluation scenarios split into
  ``in_distribution``, the no-fault ``control`` and the ``held_out`` faults
  (never seen in training; each must change the prior's error measurably
  against ``control``);
* ``baselines``: ``all`` (every registered controller that can serve the task)
  or a list of names, and ``gain_sets``: the gain sets each is evaluated with
  (``paper``, ``default``, ``tuned``): zero-training rows;
* ``tuning`` (or ``null`` for a study without tuning): the Optuna budget every
  tuned method gets alike — ``trials`` per method and task, asked in fixed
  ``batch``es (so the result does not depend on how many workers run them),
  each RL trial trained for ``budget_share`` of its family's budget, scored on
  ``episodes`` objective episodes of the training distribution whose reset
  seeds (``seed``) are disjoint from every evaluation and curve seed, with
  ``reports`` intermediate values for the pruner, ``startup_trials`` random
  trials before TPE models and the pruner acts, and the sampler's ``sampler_seed``;
* ``evaluation``: the evaluation seeds and episodes per seed (every policy runs
  the same episodes: ``reset(seed = seed · 1000 + episode)``);
* ``curves``: the reset seed and number of episodes of the learning-curve
  evaluations (the training distribution on fixed seeds);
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
from constrained_envs.schema import StrictModel, choice, integer, name, real, validate

#: The algorithms a study can train (names of :data:`agents.factory.ALGOS`), in report order.
StudyAlgo = Literal["residual_sac", "residual_sbx_sac", "residual_ppo", "sac", "sbx_sac", "ppo"]
STUDY_ALGOS: tuple[str, ...] = get_args(StudyAlgo)
RESIDUAL = frozenset({"residual_sac", "residual_sbx_sac", "residual_ppo"})
#: Gain sets a baseline can be evaluated with (``default`` is the controller's default set).
GAIN_SETS = ("paper", "default", "tuned")
#: The packaged folder of study files (``configs/studies/``).
STUDY_FOLDER = "studies"

Seed = integer(0, 2**31 - 1)
Names = Annotated[list[name()], Field(min_length=1)]


def _distinct(values: list[Any], what: str) -> list[Any]:
    if len(set(map(str, values))) != len(values):
        raise ValueError(f"{what} must be distinct, got {values}")
    return values


class AgentPlan(StrictModel):
    """One agent family: algorithm, reward variant, budget (env steps), seeds, curve interval, tuning."""

    algo: StudyAlgo
    reward: choice("dense", "clipped")
    timesteps: integer(1, 10**9, unit="env steps")
    seeds: Annotated[list[Seed], Field(min_length=1)]
    curve_interval: integer(1, 10**9, unit="env steps")
    tuning: name("own, none or another family's name")
    overrides: list[name("a key=value string")]

    @field_validator("seeds")
    @classmethod
    def _unique(cls, seeds: list[int]) -> list[int]:
        return _distinct(seeds, "seeds")

    @model_validator(mode="after")
    def _interval(self) -> AgentPlan:
        if self.curve_interval > self.timesteps:
            raise ValueError(f"curve_interval ({self.curve_interval}) must be <= timesteps ({self.timesteps})")
        return self

    @property
    def residual(self) -> bool:
        return self.algo in RESIDUAL


class TaskPlan(StrictModel):
    """What is trained and evaluated on one task (``failure_value`` in the headline metric's SI unit)."""

    priors: Names
    headline: name("a metric column name")
    failure_value: real(0.0, 1e6, low_open=True)
    train_scenario: name("a scenario name") | Names
    in_distribution: Names
    control: name("a scenario name")
    held_out: Names

    @property
    def train_scenarios(self) -> list[str]:
        """The training scenario(s) as a list."""
        return [self.train_scenario] if isinstance(self.train_scenario, str) else list(self.train_scenario)


class BaselinePlan(StrictModel):
    controllers: Literal["all"] | Names
    gain_sets: Annotated[list[choice(*GAIN_SETS)], Field(min_length=1)]

    @field_validator("gain_sets")
    @classmethod
    def _unique(cls, sets: list[str]) -> list[str]:
        return _distinct(sets, "gain_sets")


class TuningPlan(StrictModel):
    """The equal tuning budget of every tuned method (see the module docstring)."""

    trials: integer(1, 10**4)
    batch: integer(1, 1000)
    budget_share: real(0.0, 1.0, low_open=True)
    episodes: integer(1, 1000)
    seed: Seed
    reports: integer(1, 100)
    startup_trials: integer(0, 10**4)
    sampler_seed: Seed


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
    agents: Annotated[dict[name("a family name"), AgentPlan], Field(min_length=1)]
    tasks: Annotated[dict[name("a task name"), TaskPlan], Field(min_length=1)]
    baselines: BaselinePlan
    tuning: TuningPlan | None
    evaluation: EvaluationPlan
    curves: CurvePlan
    bootstrap_reps: integer(100, 10**6)

    @model_validator(mode="after")
    def _consistent(self) -> StudyConfig:
        reset_bases = {"curves.seed": self.curves.seed}
        if self.tuning is not None:
            reset_bases["tuning.seed"] = self.tuning.seed
        for what, seed in reset_bases.items():
            if seed in self.evaluation.seeds:
                raise ValueError(f"{what} {seed} is also an evaluation seed: its episodes must not be the "
                                 "evaluation episodes")
        if self.tuning is not None and self.tuning.seed == self.curves.seed:
            raise ValueError(f"tuning.seed and curves.seed are both {self.curves.seed}: the tuning objective "
                             "must not score the learning-curve episodes")
        for family, plan in self.agents.items():
            if plan.tuning in ("own", "none"):
                continue
            source = self.agents.get(plan.tuning)
            if source is None or source.tuning != "own" or source.algo != plan.algo:
                raise ValueError(f"agents.{family}.tuning: {plan.tuning!r} must be own, none or the name of a "
                                 f"family with tuning: own and the same algo ({plan.algo})")
        own = [f for f, p in self.agents.items() if p.tuning == "own"]
        if own and self.tuning is None:
            raise ValueError(f"agents {own} have tuning: own but the study has no tuning section")
        if self.tuning is not None and "tuned" not in self.baselines.gain_sets:
            raise ValueError("a study with tuning evaluates the baselines' tuned gains: add tuned to "
                             "baselines.gain_sets")
        return self

    def tuned_family(self, family: str) -> str | None:
        """The family whose tuned hyperparameters ``family`` trains with (``None``: the zoo config)."""
        plan = self.agents[family]
        return family if plan.tuning == "own" else None if plan.tuning == "none" else plan.tuning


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
    from agents.specs import expand_scenarios, known_scenarios, known_task_names
    from baselines import controller_names
    from baselines.base import ndof_controller_class
    from constrained_envs.metrics import METRIC_COLUMNS
    from constrained_envs.registration import PANDA_TASK_NAMES

    controllers = controller_names()
    for task, plan in study.tasks.items():
        where = f"{source}: tasks.{task}"
        if task not in known_task_names():
            raise ValueError(f"{source}: tasks: unknown task {task!r}; known: {list(known_task_names())}")
        for prior in plan.priors:
            if prior not in controllers:
                raise ValueError(f"{where}.priors: unknown controller {prior!r}; known: {controllers}")
            if task in PANDA_TASK_NAMES:  # the Panda tasks run the n-joint forms (baselines.ndof)
                try:
                    ndof_controller_class(prior)
                except ValueError as exc:
                    raise ValueError(f"{where}.priors: {exc}") from None
        _distinct(plan.priors, f"{where}.priors")
        if plan.headline not in METRIC_COLUMNS:
            raise ValueError(f"{where}.headline: unknown metric {plan.headline!r}; known: {list(METRIC_COLUMNS)}")
        groups = {}
        for group in ("train_scenario", "in_distribution", "control", "held_out"):
            try:
                groups[group] = expand_scenarios(getattr(plan, group))
            except ValueError as exc:
                raise ValueError(f"{where}.{group}: {exc}") from None
        if task in PANDA_TASK_NAMES:
            _check_panda_scenarios(task, groups, where)
        seen = set(groups["train_scenario"])
        overlap = sorted(seen & set(groups["held_out"] + groups["control"]))
        if overlap:
            raise ValueError(f"{where}: {overlap} are training scenarios; the control and held-out scenarios "
                             f"must be unseen in training ({known_scenarios()})")
    if study.baselines.controllers != "all":
        for baseline in study.baselines.controllers:
            if baseline not in controllers:
                raise ValueError(f"{source}: baselines.controllers: unknown controller {baseline!r}; known: "
                                 f"{controllers} or 'all'")


def _check_panda_scenarios(task: str, groups: dict[str, list[str]], where: str) -> None:
    """Every scenario of a Panda task's groups must apply to it (``ValueError`` naming group and field)."""
    from constrained_envs.panda.scenario_fields import check_panda_fields
    from constrained_envs.scenarios import load_scenario

    for group, names in groups.items():
        for scenario in names:
            try:
                check_panda_fields(load_scenario(scenario), task)
            except ValueError as exc:
                raise ValueError(f"{where}.{group}: {exc}") from None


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


__all__ = ["GAIN_SETS", "RESIDUAL", "STUDY_ALGOS", "AgentPlan", "BaselinePlan", "StudyConfig", "TaskPlan",
           "TuningPlan", "load_study", "parse_study"]
