"""The study's trials: one training run per (algorithm, task, prior, training seed).

A trial's run directory is ``<out>/runs/<algo>/<Task>_<prior>_<seed>`` for a
residual agent and ``<out>/runs/<algo>/<Task>_<seed>`` for a pure one: the
layout of ``scripts/train.py`` (:mod:`agents.run_dir`), so a trial resumes from
its checkpoints and is evaluated like any trained run. Its label (the
``policy`` column of the result rows) is ``<algo>/<run dir name>``; its
*family* (one row of the study's tables) is the algorithm and, for residual
agents, the prior: ``residual_sac[parra_vega_force]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from agents.experiments.study.config import RESIDUAL, StudyConfig
from agents.specs import env_id_of

#: Algorithms in the order their trials are submitted: pure before residual (larger budgets),
#: off-policy before on-policy (slower per env step), so the longest trials start first.
SUBMIT_ORDER = ("sac", "ppo", "residual_sac", "residual_ppo")


@dataclass(frozen=True)
class Trial:
    """One training run of the study."""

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
        """The ``policy`` value of this trial's result rows (``<algo>/<run dir name>``)."""
        return f"{self.algo}/{self.run_name}"

    @property
    def family(self) -> str:
        """The table row this trial belongs to: ``<algo>`` or ``<algo>[<prior>]``."""
        return family_name(self.algo, self.prior)

    @property
    def env_id(self) -> str:
        return env_id_of(self.task)

    def run_dir(self, out: str | Path) -> Path:
        return Path(out) / "runs" / self.algo / self.run_name


def family_name(algo: str, prior: str | None) -> str:
    return f"{algo}[{prior}]" if prior else algo


def plan_trials(study: StudyConfig) -> list[Trial]:
    """Every trial of ``study`` in submission order (:data:`SUBMIT_ORDER`, then task, prior, seed)."""
    trials = []
    for algo in SUBMIT_ORDER:
        plan = study.algorithms.get(algo)
        if plan is None:
            continue
        for task, task_plan in study.tasks.items():
            priors = task_plan.priors if algo in RESIDUAL else [None]
            for prior in priors:
                for seed in plan.seeds:
                    trials.append(Trial(algo, task, prior, seed, plan.timesteps, plan.curve_interval))
    return trials


def trial_run_config(trial: Trial, study: StudyConfig):
    """The :class:`agents.run_config.RunConfig` of ``trial``: the agent's zoo config, the trial's prior,
    budget and seed, the task's training scenario; checkpoints at every learning-curve point; SB3's
    own evaluation callback only at the start and the end (the learning curve replaces it)."""
    from agents.config_resolution import RunOptions, resolve_config

    overrides = [f"env_kwargs.prior={trial.prior}"] if trial.prior else []
    return resolve_config(trial.algo, trial.env_id, RunOptions(
        overrides=overrides, seed=trial.seed, n_timesteps=trial.timesteps, eval_freq=trial.timesteps,
        checkpoint_freq=trial.curve_interval, scenario=study.tasks[trial.task].train_scenarios,
    ))


__all__ = ["SUBMIT_ORDER", "Trial", "family_name", "plan_trials", "trial_run_config"]
