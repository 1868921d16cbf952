"""The tuning objective and the two kinds of tuning trial (agents and controllers), run in a worker.

The objective of every method is the same: the mean score
(:func:`agents.experiments.study.scoring.episode_score`: the capped headline
error, the failure value for an early end) on ``tuning.episodes`` episodes of
the task's training distribution, reset seeds ``tuning.seed · 1000 + e``.

* An agent trial trains its family's algorithm with the trial's
  hyperparameters for ``budget_share`` of the family's budget (training seed
  ``tuning.seed``), and scores the objective at ``tuning.reports`` evenly
  spaced points (the last at the end): :class:`ObjectiveCallback`.
* A controller trial runs the task's controller with the trial's gains on the
  objective episodes, scoring the episodes so far after each of
  ``tuning.reports`` equal chunks.

After each intermediate value, :func:`agents.experiments.study.tuning.pruned`
decides with Optuna's ``MedianPruner`` whether the trial stops.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents.experiments.study.config import StudyConfig
from agents.experiments.study.curves import episode_row, model_rows, run_episode
from agents.experiments.study.scoring import scores
from agents.experiments.study.tuning import AskedTrial, TuneOutcome, pruned, values_of


def report_points(total: int, reports: int, step: int = 1) -> list[int]:
    """``reports`` evenly spaced env-step counts up to ``total`` (multiples of ``step``, the rollout)."""
    points = sorted({max(step, int(round(total * k / reports / step)) * step) for k in range(1, reports + 1)})
    points[-1] = total
    return points


class ObjectiveCallback(BaseCallback):
    """Score the objective at each report point; stop training once the pruner says so."""

    def __init__(self, points: list[int], evaluate: Callable[[], float],
                 prune: Callable[[list[tuple[int, float]]], bool]) -> None:
        super().__init__(verbose=0)
        self.points, self.evaluate, self.prune = list(points), evaluate, prune
        self.history: list[tuple[int, float]] = []
        self.stopped = False

    def _report(self) -> None:
        step = int(self.model.num_timesteps)
        self.history.append((step, float(self.evaluate())))
        self.points = [p for p in self.points if p > step]
        if self.points and self.prune(self.history):
            self.stopped = True

    def _on_rollout_start(self) -> None:
        if self.points and self.model.num_timesteps >= self.points[0] and len(self.points) > 1:
            self._report()

    def _on_step(self) -> bool:
        return not self.stopped

    def _on_training_end(self) -> None:
        if not self.stopped:
            self._report()


def _objective_env(study: StudyConfig, config: Any):
    from agents.factory import make_env

    return make_env(config.env_id, **config.env_kwargs)


def tune_agent_trial(asked: AskedTrial, study: StudyConfig) -> TuneOutcome:
    """Train one agent tuning trial and score it (see the module docstring)."""
    from agents.experiments.study.trials import run_config
    from agents.factory import make_model, make_training_env
    from agents.sb3_introspection import rollout_size

    c0 = time.process_time()
    method, tuning = asked.method, study.tuning
    plan = study.agents[method.name]
    budget = max(1, int(round(tuning.budget_share * plan.timesteps)))
    config = run_config(study, method.name, method.task, method.prior, tuning.seed, budget,
                        tuned=values_of(study, method, asked.params), checkpoint_freq=budget)
    gamma = float(config.hyperparameters.get("gamma", 0.99))
    env = make_training_env(config.env_id, config.env_kwargs, n_envs=config.n_envs, seed=tuning.seed,
                            normalize=config.normalize, gamma=gamma, vec_env=config.vec_env)
    objective_env = _objective_env(study, config)
    task_plan = study.tasks[method.task]
    try:
        model = make_model(config.algo, env, config.hyperparameters, seed=tuning.seed,
                           torch_threads=config.torch_threads)

        def evaluate() -> float:
            rows = model_rows(model, objective_env, label=method.key, env_id=config.env_id, seed=tuning.seed,
                              episodes=tuning.episodes)
            return float(scores(rows, task_plan.headline, task_plan.failure_value).mean())

        step = rollout_size(type(model), config.hyperparameters, config.n_envs)
        callback = ObjectiveCallback(report_points(config.n_timesteps, tuning.reports, step), evaluate,
                                     lambda history: pruned(study, asked.snapshot, history))
        model.learn(total_timesteps=config.n_timesteps, callback=callback)
    finally:
        env.close()
        objective_env.close()
    value = None if callback.stopped else callback.history[-1][1]
    return TuneOutcome(asked.number, tuple(callback.history), value, time.process_time() - c0)


def tune_controller_trial(asked: AskedTrial, study: StudyConfig) -> TuneOutcome:
    """Score one controller tuning trial on the objective episodes, chunk by chunk."""
    import gymnasium as gym

    import constrained_envs  # noqa: F401  (registers the IDs)
    from agents.evaluation import episode_seed
    from agents.specs import env_id_of
    from baselines import make_controller

    c0 = time.process_time()
    method, tuning = asked.method, study.tuning
    task_plan = study.tasks[method.task]
    gains = values_of(study, method, asked.params)
    env_id = env_id_of(method.task)
    env = gym.make(env_id, prior=make_controller(method.name, task=method.task, **gains), residual_scale=0.0,
                   scenario=task_plan.train_scenarios, disable_env_checker=True)
    zero = np.zeros(env.action_space.shape)
    chunks = np.array_split(np.arange(tuning.episodes), tuning.reports)
    rows: list[dict[str, Any]] = []
    history: list[tuple[int, float]] = []
    try:
        for k, chunk in enumerate(chunks):
            for e in chunk:
                info, wall = run_episode(env, lambda _obs: zero, episode_seed(tuning.seed, int(e)))
                rows.append(episode_row(info, policy=method.key, kind="baseline", env_id=env_id, seed=tuning.seed,
                                        episode=int(e), wall=wall))
            history.append((k + 1, float(scores(rows, task_plan.headline, task_plan.failure_value).mean())))
            if k + 1 < len(chunks) and pruned(study, asked.snapshot, history):
                return TuneOutcome(asked.number, tuple(history), None, time.process_time() - c0)
    finally:
        env.close()
    return TuneOutcome(asked.number, tuple(history), history[-1][1], time.process_time() - c0)


__all__ = ["ObjectiveCallback", "report_points", "tune_agent_trial", "tune_controller_trial"]
