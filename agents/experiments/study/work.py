"""The units of work a study runs on Ray, as plain functions (the runner wraps them in ``ray.remote``).

* :func:`train_trial` trains one trial in its run directory with a learning
  curve (resuming from the newest intact checkpoint, or returning at once if
  the run is complete);
* :func:`evaluate_jobs` evaluates a batch of episodes (one policy, task and
  scenario) and returns their rows;
* :func:`baseline_curve_rows` runs a baseline on the curve episodes (its level
  on the learning-curve plots);
* :func:`tune_trial` runs one tuning trial (:mod:`agents.experiments.study.objective`).

Each runs in one process with torch at one thread (SPEC §7: one process per
core) and reports its CPU time, so the study can state its core-minutes.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation import episode_seed
from agents.experiments.study.config import StudyConfig
from agents.experiments.study.curves import LearningCurveCallback, curve_store, episode_row, run_episode
from agents.experiments.study.trials import Trial, trial_run_config


@dataclass(frozen=True)
class TrialOutcome:
    """What :func:`train_trial` did: ``status`` is ``trained``, ``resumed`` or ``complete`` (nothing to do);
    ``cpu_s`` the trial's process CPU seconds, learning curves included; ``curve_s`` / ``curve_cpu_s``
    the wall / CPU seconds its learning curves took."""

    label: str
    status: str
    num_timesteps: int
    wall_s: float
    cpu_s: float
    curve_s: float
    resumed_from: str | None
    curve_cpu_s: float = 0.0


def _one_thread() -> None:
    import torch

    torch.set_num_threads(1)


def is_complete(trial: Trial, out: str | Path) -> bool:
    """True if the trial's final model and its final learning-curve point exist."""
    from agents.run_dir import MODEL_FILE, load_config

    run_dir = trial.run_dir(out)
    if not (run_dir / MODEL_FILE).is_file():
        return False
    total = load_config(run_dir).n_timesteps
    with curve_store(run_dir) as store:
        return any(k[0] == total for k in store.keys())


def train_trial(trial: Trial, study: StudyConfig, out: str, tuned: dict[str, Any] | None = None,
                board: Any = None) -> TrialOutcome:
    """Train ``trial`` into ``trial.run_dir(out)`` with its family's ``tuned`` hyperparameters (``None``:
    the zoo config), resumable (see the module docstring).

    ``board`` (a :class:`~agents.experiments.study.display.ProgressBoard` actor handle, or ``None``)
    is told when training starts and at every learning-curve point."""
    from agents.callbacks import latest_checkpoint
    from agents.factory import make_env
    from agents.run_dir import CHECKPOINT_DIR
    from agents.training import train

    _one_thread()
    t0, c0 = time.perf_counter(), time.process_time()
    config = trial_run_config(trial, study, tuned)
    run_dir = trial.run_dir(out)
    if is_complete(trial, out):
        return TrialOutcome(trial.label, "complete", config.n_timesteps, 0.0, 0.0, 0.0, None)
    resume = latest_checkpoint(run_dir / CHECKPOINT_DIR) is not None
    if run_dir.exists() and not resume:  # failed before its first checkpoint: start again
        shutil.rmtree(run_dir)
    if resume:
        config = _stored_config(run_dir, config)
    def report(steps: int) -> None:
        if board is not None:
            board.progress.remote(trial.label, steps)

    curve = LearningCurveCallback(lambda: make_env(config.env_id, **config.env_kwargs), run_dir=run_dir,
                                  label=trial.label, env_id=config.env_id, interval=trial.curve_interval,
                                  seed=study.curves.seed, episodes=study.curves.episodes, on_point=report)
    if board is not None:
        board.started.remote(trial.label, 0)
    result = train(config, run_dir, resume=resume, extra_callbacks=[curve])
    return TrialOutcome(trial.label, "resumed" if resume else "trained", int(result.num_timesteps),
                        time.perf_counter() - t0, time.process_time() - c0, curve.seconds,
                        None if result.resumed_from is None else str(result.resumed_from), curve.cpu_seconds)


#: RunConfig fields that record where and with what a run was made, not what it trains.
PROVENANCE_FIELDS = ("config_file", "versions", "sb3_defaults")


def _stored_config(run_dir: Path, config: Any) -> Any:
    """The run directory's own config, if it trains what ``config`` trains (``ValueError`` naming the
    fields otherwise: the study file changed under an interrupted trial)."""
    from agents.run_dir import load_config

    stored = load_config(run_dir)
    a, b = stored.to_dict(), config.to_dict()
    differ = sorted(k for k in set(a) | set(b) if k not in PROVENANCE_FIELDS and a.get(k) != b.get(k))
    if differ:
        raise ValueError(f"{run_dir} was trained with other settings ({differ}) than the study now asks for; "
                         "use a new --out or restore the study file")
    return stored


def evaluate_jobs(jobs: list) -> tuple[list[dict[str, Any]], float]:
    """``agents.evaluation.run_job`` on each job; returns (results, CPU seconds)."""
    from agents.evaluation import run_job

    _one_thread()
    c0 = time.process_time()
    results = [run_job(job) for job in jobs]
    return results, time.process_time() - c0


def baseline_curve_rows(spec: Any, task: str, study: StudyConfig) -> tuple[list[dict[str, Any]], float]:
    """A baseline (a :class:`agents.specs.PolicySpec`) on the curve episodes with the task's training
    scenario(s) (rows with ``step = 0``); ``([], cpu)`` if it cannot serve the task."""
    import gymnasium as gym

    import constrained_envs  # noqa: F401  (registers the IDs)
    from agents.specs import env_id_of
    from baselines import make_controller

    c0 = time.process_time()
    env_id = env_id_of(task)
    try:
        controller = make_controller(spec.controller, task=task, gain_set=spec.gain_set,
                                     **{k: list(v) if isinstance(v, tuple) else v for k, v in spec.gains})
        env = gym.make(env_id, prior=controller, residual_scale=0.0, scenario=study.tasks[task].train_scenarios,
                       disable_env_checker=True)
    except ValueError:
        return [], time.process_time() - c0
    zero = np.zeros(env.action_space.shape)
    rows = []
    try:
        for e in range(study.curves.episodes):
            info, wall = run_episode(env, lambda _obs: zero, episode_seed(study.curves.seed, e))
            rows.append({"step": 0, **episode_row(info, policy=spec.label, kind="baseline", env_id=env_id,
                                                  seed=study.curves.seed, episode=e, wall=wall)})
    finally:
        env.close()
    return rows, time.process_time() - c0


def trial_curve_rows(trial: Trial, out: str | Path) -> list[dict[str, Any]]:
    """The learning-curve rows a trial's worker wrote into its run directory (``curve.sqlite``)."""
    with curve_store(trial.run_dir(out)) as store:
        return [dict(zip(store.columns, r)) for r in store.rows()]


def tune_trial(asked: Any, study: StudyConfig) -> Any:
    """One tuning trial (an :class:`~agents.experiments.study.tuning.AskedTrial`) in this worker."""
    from agents.experiments.study.objective import tune_agent_trial, tune_controller_trial

    _one_thread()
    run = tune_agent_trial if asked.method.kind == "agent" else tune_controller_trial
    return run(asked, study)


__all__ = ["TrialOutcome", "baseline_curve_rows", "evaluate_jobs", "is_complete", "train_trial", "trial_curve_rows",
           "tune_trial"]
