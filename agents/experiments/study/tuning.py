"""Equal tuning for every method: one Optuna study per (method, task), driven in fixed batches.

A *method* is an agent family with ``tuning: own`` on a task (and prior, for
a residual agent) or a baseline controller on a task it can serve. Each gets
the study's ``tuning.trials`` trials, TPE (``optuna.samplers.TPESampler``,
multivariate, constant liar) over its search space
(:mod:`agents.experiments.study.search_space`), Optuna's ``MedianPruner`` on
the intermediate objective values, and the same objective: the mean capped
headline error on ``tuning.episodes`` episodes of the task's training
distribution, reset seeds ``tuning.seed · 1000 + e`` (disjoint from every
evaluation and curve seed). Its first trial is its default.

Determinism, whatever the number of workers: trials are asked ``tuning.batch``
at a time and told only when the whole batch is back, in trial order; the
sampler of batch ``b`` is seeded ``sampler_seed + b``; a trial's pruning
decisions are taken in its worker by the same ``MedianPruner`` against a
snapshot of the trials finished before its batch (:func:`pruned`), which is
what the storage holds when it is told. So the records depend only on the
study file and the machine's arithmetic. A batch interrupted before it was
told is asked again with the same trials (they are in the storage as
``RUNNING``, with their parameters) and re-run from scratch. A trial that
raised twice is told ``FAIL``: it counts toward the budget, the pruner and
the choice of the best ignore it.

Records: ``<rows>/tuning.sqlite`` (Optuna's RDB storage, one Optuna study per
method, named by :attr:`Method.key`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.experiments.study.config import StudyConfig
from agents.experiments.study.search_space import Distribution, agent_space, check_gain_defaults, gain_space

TUNING_DB = "tuning.sqlite"


@dataclass(frozen=True)
class Method:
    """One tuned method on one task: ``kind`` is ``agent`` (``name`` a family) or ``controller``."""

    kind: str
    name: str
    task: str
    prior: str | None = None

    @property
    def key(self) -> str:
        """The Optuna study name: ``agent:residual_sac/WallPolish[parra_vega_force]``."""
        prior = f"[{self.prior}]" if self.prior else ""
        return f"{self.kind}:{self.name}/{self.task}{prior}"


@dataclass(frozen=True)
class TuneOutcome:
    """What one tuning trial did: its intermediate values ``(step, value)``, the final value (``None``
    when pruned or ``failed``: it raised twice) and its CPU seconds."""

    number: int
    intermediate: tuple[tuple[int, float], ...]
    value: float | None
    cpu_s: float
    failed: bool = False

    @property
    def pruned(self) -> bool:
        return self.value is None and not self.failed


@dataclass(frozen=True)
class AskedTrial:
    """A trial handed to a worker: its number, Optuna parameters and the pruning snapshot."""

    method: Method
    number: int
    params: dict[str, Any]
    snapshot: tuple[Any, ...]


def plan_methods(study: StudyConfig, controllers_by_task: Mapping[str, Sequence[str]]) -> list[Method]:
    """Every tuned method: agent families with ``tuning: own`` (per task and prior), then each task's
    controllers (``controllers_by_task``: the baselines that can serve it)."""
    if study.tuning is None:
        return []
    methods = []
    for family, plan in study.agents.items():
        if plan.tuning != "own":
            continue
        for task, task_plan in study.tasks.items():
            methods += [Method("agent", family, task, p) for p in (task_plan.priors if plan.residual else [None])]
    for task, names in controllers_by_task.items():
        methods += [Method("controller", c, task) for c in names]
    return methods


def space(study: StudyConfig, method: Method) -> tuple[Distribution, ...]:
    """The search space of ``method``."""
    if method.kind == "agent":
        return agent_space(study.agents[method.name].algo)
    return gain_space(method.name).distributions()


def default_params(study: StudyConfig, method: Method) -> dict[str, Any]:
    """Optuna parameters of ``method``'s default (the zoo config; gain factors 1); ``ValueError`` if a
    default lies outside the space."""
    dists = space(study, method)
    if method.kind == "controller":
        from baselines import load_gains

        check_gain_defaults(gain_space(method.name), load_gains(method.name, method.task), method.task)
        return {d.key: 1.0 for d in dists}
    from agents.config_resolution import RunOptions, resolve_config
    from agents.specs import env_id_of

    plan = study.agents[method.name]
    overrides = [f"env_kwargs.prior={method.prior}"] if method.prior else []
    config = resolve_config(plan.algo, env_id_of(method.task), RunOptions(overrides=overrides,
                                                                          n_timesteps=plan.timesteps))
    entry = {**config.hyperparameters, "env_kwargs": config.env_kwargs}
    out = {}
    for d in dists:
        node: Any = entry
        for part in d.key.split("."):
            if not isinstance(node, Mapping) or part not in node:
                raise ValueError(f"configs/tuning/agents.yaml: {plan.algo}.{d.key} is not set by the {method.task} "
                                 f"entry of configs/agents/{plan.algo}.yaml, so it has no default")
            node = node[part]
        out[d.key] = d.param(node)
    return out


def values_of(study: StudyConfig, method: Method, params: Mapping[str, Any]) -> dict[str, Any]:
    """Config values of Optuna ``params``: hyperparameters by dotted key (agents) or gains (controllers)."""
    dists = {d.key: d for d in space(study, method)}
    values = {k: dists[k].value(v) for k, v in params.items()}
    if method.kind == "agent":
        return values
    from baselines import load_gains

    return gain_space(method.name).gains_of(load_gains(method.name, method.task), values)


def _optuna():
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def _pruner(study: StudyConfig):
    return _optuna().pruners.MedianPruner(n_startup_trials=study.tuning.startup_trials, n_warmup_steps=0)


def _load(study: StudyConfig, method: Method, rows: Path, batch: int):
    optuna = _optuna()
    sampler = optuna.samplers.TPESampler(seed=study.tuning.sampler_seed + batch, multivariate=True,
                                         n_startup_trials=study.tuning.startup_trials, constant_liar=True)
    return optuna.create_study(storage=f"sqlite:///{(rows / TUNING_DB).resolve()}", study_name=method.key,
                               direction="minimize", sampler=sampler, pruner=_pruner(study), load_if_exists=True)


def _states(*names: str) -> tuple[Any, ...]:
    state = _optuna().trial.TrialState
    return tuple(getattr(state, n) for n in names)


#: States of a told trial (a failed one counts toward the budget; the pruner and the best ignore it).
_TOLD = ("COMPLETE", "PRUNED", "FAIL")


def next_batch(study: StudyConfig, method: Method, rows: Path) -> list[AskedTrial]:
    """The next batch of ``method`` to run (the interrupted one again, if any); ``[]`` when it is done."""
    tuning = study.tuning
    probe = _load(study, method, rows, 0)
    trials = probe.get_trials(deepcopy=False)
    running = [t for t in trials if t.state in _states("RUNNING")]
    if running:  # asked, never told: the same batch again
        start, asked = min(t.number for t in running), running
    else:
        start = len(trials)
        if start >= tuning.trials:
            return []
        optuna_study = _load(study, method, rows, start // tuning.batch)
        dists = {d.key: d.optuna() for d in space(study, method)}
        asked = []
        for number in range(start, min(start + tuning.batch, tuning.trials)):
            if number == 0:
                optuna_study.enqueue_trial(default_params(study, method))
            asked.append(optuna_study.ask(dists))
    snapshot = tuple(t for t in probe.get_trials(deepcopy=True, states=_states("COMPLETE", "PRUNED"))
                     if t.number < start)
    return [AskedTrial(method, t.number, dict(t.params), snapshot) for t in sorted(asked, key=lambda t: t.number)]


def record_batch(study: StudyConfig, method: Method, rows: Path, outcomes: Sequence[TuneOutcome]) -> None:
    """Tell the storage a finished batch, in trial order (intermediate values first)."""
    optuna = _optuna()
    optuna_study = _load(study, method, rows, 0)
    by_number = {t.number: t for t in optuna_study.get_trials(deepcopy=False)}
    for outcome in sorted(outcomes, key=lambda o: o.number):
        # a handle on the RUNNING trial: Optuna's Trial of a stored trial id (the ask-and-tell form)
        trial = optuna.trial.Trial(optuna_study, by_number[outcome.number]._trial_id)  # noqa: SLF001
        for step, value in outcome.intermediate:
            trial.report(float(value), int(step))
        trial.set_user_attr("cpu_s", float(outcome.cpu_s))
        if outcome.failed:
            optuna_study.tell(outcome.number, state=optuna.trial.TrialState.FAIL)
        elif outcome.pruned:
            optuna_study.tell(outcome.number, state=optuna.trial.TrialState.PRUNED)
        else:
            optuna_study.tell(outcome.number, outcome.value)


def pruned(study: StudyConfig, snapshot: Sequence[Any], history: Sequence[tuple[int, float]]) -> bool:
    """Whether Optuna's ``MedianPruner`` prunes a trial with intermediate values ``history`` against the
    finished trials of ``snapshot`` (an in-memory copy: what the storage holds when the trial is told)."""
    optuna = _optuna()
    memory = optuna.create_study(direction="minimize", pruner=_pruner(study))
    memory.add_trials(list(snapshot))
    trial = memory.ask()
    for step, value in history:
        trial.report(float(value), int(step))
    return trial.should_prune()


def is_tuned(study: StudyConfig, method: Method, rows: Path) -> bool:
    """True when ``method`` has all its trials told."""
    if not (rows / TUNING_DB).is_file():
        return False
    probe = _load(study, method, rows, 0)
    return len(probe.get_trials(deepcopy=False, states=_states(*_TOLD))) >= study.tuning.trials


def best(study: StudyConfig, method: Method, rows: Path) -> tuple[int, float, dict[str, Any]]:
    """``(trial number, value, config values)`` of the best complete trial of a tuned ``method``
    (ties: the lower number, so the default wins a tie)."""
    if not is_tuned(study, method, rows):
        raise ValueError(f"{method.key}: not all {study.tuning.trials} trials are finished; tune it first")
    complete = _load(study, method, rows, 0).get_trials(deepcopy=False, states=_states("COMPLETE"))
    if not complete:
        raise ValueError(f"{method.key}: every trial was pruned or failed, no complete trial to choose")
    top = min(complete, key=lambda t: (t.value, t.number))
    return top.number, float(top.value), values_of(study, method, top.params)


def trial_rows(study: StudyConfig, methods: Sequence[Method], rows: Path) -> list[dict[str, Any]]:
    """One row per told tuning trial (for ``tuning.csv``): method, number, state, value, the
    intermediate values and parameters as JSON, CPU seconds."""
    import json

    if not (rows / TUNING_DB).is_file():
        return []
    out = []
    for method in methods:
        for t in _load(study, method, rows, 0).get_trials(deepcopy=False, states=_states(*_TOLD)):
            out.append({"method": method.key, "kind": method.kind, "name": method.name, "task": method.task,
                        "prior": method.prior, "number": t.number, "state": t.state.name, "value": t.value,
                        "intermediate": json.dumps({str(k): v for k, v in sorted(t.intermediate_values.items())}),
                        "params": json.dumps(t.params, sort_keys=True), "cpu_s": t.user_attrs.get("cpu_s")})
    return out


__all__ = ["TUNING_DB", "AskedTrial", "Method", "TuneOutcome", "best", "default_params", "is_tuned", "next_batch",
           "plan_methods", "pruned", "record_batch", "space", "trial_rows", "values_of"]
