"""The study's trials: one training run per (agent family, task, prior, training seed).

A trial's run directory is ``<out>/runs/<family>/<Task>_<prior>_<seed>`` for a
residual agent and ``<out>/runs/<family>/<Task>_<seed>`` for a pure one: the
layout of ``scripts/train.py`` (:mod:`agents.run_dir`), so a trial resumes from
its checkpoints and is evaluated like any trained run. Its label (the
``policy`` column of the result rows) is ``<family>/<run dir name>``; its
*row* in the study's tables is the family and, for residual agents, the prior:
``residual_sac[parra_vega_force]``.

A trial trains its family's algorithm on the family's reward variant with the
hyperparameters its family's tuning chose (:mod:`agents.experiments.study.tuning`;
the packaged zoo config for ``tuning: none``), then the family's ``overrides``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.experiments.study.config import StudyConfig
from agents.specs import env_id_of

#: Algorithms in the order their trials are submitted: pure before residual (larger budgets),
#: off-policy before on-policy (slower per env step), so the longest trials start first.
SUBMIT_ORDER = ("sac", "sbx_sac", "ppo", "residual_sac", "residual_sbx_sac", "residual_ppo")


@dataclass(frozen=True)
class Trial:
    """One training run of the study (``family`` names its agent family in the study file)."""

    family: str
    algo: str
    task: str
    prior: str | None
    seed: int
    timesteps: int
    curve_interval: int

    @property
    def run_name(self) -> str:
        """The run directory's name: ``<Task>[_<prior>]_<seed>``."""
        middle = f"_{self.prior}" if self.prior else ""
        return f"{self.task}{middle}_{self.seed}"

    @property
    def label(self) -> str:
        """The ``policy`` value of this trial's result rows (``<family>/<run dir name>``)."""
        return f"{self.family}/{self.run_name}"

    @property
    def row(self) -> str:
        """The table row this trial belongs to: ``<family>`` or ``<family>[<prior>]``."""
        return family_name(self.family, self.prior)

    @property
    def env_id(self) -> str:
        return env_id_of(self.task)

    def run_dir(self, out: str | Path) -> Path:
        return Path(out) / "runs" / self.family / self.run_name


def family_name(family: str, prior: str | None) -> str:
    return f"{family}[{prior}]" if prior else family


def plan_trials(study: StudyConfig) -> list[Trial]:
    """Every trial of ``study`` in submission order (:data:`SUBMIT_ORDER`, then family, task, prior, seed)."""
    trials = []
    for algo in SUBMIT_ORDER:
        for family, plan in study.agents.items():
            if plan.algo != algo:
                continue
            for task, task_plan in study.tasks.items():
                for prior in task_plan.priors if plan.residual else [None]:
                    trials += [Trial(family, algo, task, prior, seed, plan.timesteps, plan.curve_interval)
                               for seed in plan.seeds]
    return trials


def hyperparameter_overrides(values: Mapping[str, Any]) -> list[str]:
    """``key=value`` override strings (``--set`` syntax, values as YAML flow) of a flat mapping whose
    keys may be dotted (``policy_kwargs.net_arch``)."""
    import yaml

    return [f"{k}={yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()}"
            for k, v in values.items()]


def run_config(study: StudyConfig, family: str, task: str, prior: str | None, seed: int, timesteps: int, *,
               tuned: Mapping[str, Any] | None, checkpoint_freq: int, extra: Sequence[str] = ()):
    """The :class:`agents.run_config.RunConfig` of ``family`` on ``task`` (and ``prior``): the agent's zoo
    config, the family's reward variant, the ``tuned`` hyperparameters (``None``: the zoo's), the
    family's overrides, then ``extra``; the task's training scenario; SB3's own evaluation callback
    only at the start and the end (the learning curve replaces it)."""
    from agents.config_resolution import RunOptions, resolve_config

    plan = study.agents[family]
    overrides = [f"env_kwargs.reward={plan.reward}"]
    if prior:
        overrides.append(f"env_kwargs.prior={prior}")
    overrides += hyperparameter_overrides(tuned or {})
    overrides += list(plan.overrides) + list(extra)
    return resolve_config(plan.algo, env_id_of(task), RunOptions(
        overrides=overrides, seed=seed, n_timesteps=timesteps, eval_freq=timesteps,
        checkpoint_freq=checkpoint_freq, scenario=study.tasks[task].train_scenarios,
    ))


def trial_run_config(trial: Trial, study: StudyConfig, tuned: Mapping[str, Any] | None):
    """The run config of ``trial``: checkpoints at every learning-curve point."""
    return run_config(study, trial.family, trial.task, trial.prior, trial.seed, trial.timesteps, tuned=tuned,
                      checkpoint_freq=trial.curve_interval)


__all__ = ["SUBMIT_ORDER", "Trial", "family_name", "hyperparameter_overrides", "plan_trials", "run_config",
           "trial_run_config"]
