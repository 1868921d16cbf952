"""Learning curves: deterministic evaluations on fixed episodes of the training distribution.

Every ``interval`` env steps (at the first rollout start at or after each
multiple, so the evaluated policy is the one training continues from, as the
checkpoints are; and at the end) :class:`LearningCurveCallback` runs the
trial's current policy deterministically on the study's curve episodes:
``reset(seed = curves.seed · 1000 + e)`` for ``e < curves.episodes`` on the
trial's *training* env settings (prior, residual scale, training scenario or
scenario list), observations normalised with the training statistics when the
run normalises. Each episode is one row of ``<run dir>/curve.sqlite`` (table
``curve``, key ``step, seed, episode``): the episode row of
:mod:`agents.evaluation` (SPEC §5 metrics, return, termination) plus the
trial's ``step`` (env steps trained). Rows are written by the trial's own
process, one file per run directory (a shared file system is enough on a
cluster), so an interrupted trial keeps its curve up to the checkpoint it
resumes from; points after it come from the resumed training (a key written
twice is kept once). A resumed trial gives the uninterrupted trial's curve
bit for bit on the same machine: the checkpoint restores the training envs'
mid-episode state and the random streams too (:mod:`agents.resume_state`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents.evaluation import episode_seed, scenario_values_json
from agents.inference import fast_predict
from agents.results import CSV_COLUMNS
from agents.specs import task_name
from agents.store import ResultStore
from constrained_envs.metrics import METRIC_COLUMNS

CURVE_FILE = "curve.sqlite"
CURVE_TABLE = "curve"
CURVE_COLUMNS = ("step",) + tuple(CSV_COLUMNS)
CURVE_KEY = ("step", "seed", "episode")


def curve_store(run_dir: str | Path) -> ResultStore:
    """The learning-curve store of one run directory."""
    return ResultStore(Path(run_dir) / CURVE_FILE, CURVE_TABLE, CURVE_COLUMNS, CURVE_KEY)


def run_episode(env: Any, act: Callable[[np.ndarray], np.ndarray], reset_seed: int) -> tuple[dict, float]:
    """One episode of a ``gymnasium.Env`` with ``act(obs) -> action``; returns (last info, wall seconds)."""
    t0 = time.perf_counter()
    obs, _ = env.reset(seed=reset_seed)
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        if terminated or truncated:
            return info, time.perf_counter() - t0


def episode_row(info: Mapping[str, Any], *, policy: str, kind: str, env_id: str, seed: int, episode: int,
                wall: float) -> dict[str, Any]:
    """The result row (:data:`agents.results.CSV_COLUMNS`) of an episode's last ``info``."""
    metrics = info.get("episode_metrics")
    if metrics is None:
        raise RuntimeError(f"{policy} on {env_id}: the episode ended without episode_metrics")
    row = {"policy": policy, "policy_kind": kind, "task": task_name(env_id), "env_id": env_id,
           "seed": int(seed), "episode": int(episode), "scenario": metrics["scenario"],
           "scenario_values": scenario_values_json(metrics.get("scenario_values") or {})}
    row.update({c: metrics[c] for c in METRIC_COLUMNS})
    row.update({"steps": metrics["steps"], "return": metrics["return"], "termination": metrics["termination"],
                "wall_clock_s": wall})
    return row


def model_rows(model: Any, env: Any, *, label: str, env_id: str, seed: int, episodes: int) -> list[dict[str, Any]]:
    """Result rows of ``model``'s deterministic policy on episodes ``reset(seed = seed · 1000 + e)``,
    ``e < episodes``, of ``env`` (observations normalised with the model's training statistics, if any)."""
    normalizer = model.get_vec_normalize_env()

    def act(obs: np.ndarray) -> np.ndarray:
        if normalizer is not None:
            obs = normalizer.normalize_obs(obs)
        return model.predict(obs, deterministic=True)[0]

    rows = []
    with fast_predict(model):
        for e in range(episodes):
            info, wall = run_episode(env, act, episode_seed(seed, e))
            rows.append(episode_row(info, policy=label, kind="agent", env_id=env_id, seed=seed, episode=e,
                                    wall=wall))
    return rows


class LearningCurveCallback(BaseCallback):
    """Evaluate the policy on the curve episodes every ``interval`` env steps (see the module docstring).

    ``make_env()`` builds the evaluation env (the trial's training settings); ``label`` is the
    trial's policy label; rows go to ``<run_dir>/curve.sqlite``.
    """

    def __init__(self, make_env: Callable[[], Any], *, run_dir: str | Path, label: str, env_id: str,
                 interval: int, seed: int, episodes: int,
                 on_point: Callable[[int], None] | None = None) -> None:
        super().__init__(verbose=0)
        if interval <= 0 or episodes <= 0:
            raise ValueError(f"interval and episodes must be > 0, got {interval}, {episodes}")
        self.make_env, self.run_dir, self.label, self.env_id = make_env, Path(run_dir), label, env_id
        self.interval, self.seed, self.episodes = int(interval), int(seed), int(episodes)
        self.on_point = on_point
        self._next = 0
        self._env = None
        self.seconds = 0.0  # wall time spent evaluating
        self.cpu_seconds = 0.0  # process CPU time spent evaluating

    def _init_callback(self) -> None:
        n = self.model.num_timesteps
        self._next = 0 if n == 0 else (n // self.interval + 1) * self.interval
        with curve_store(self.run_dir) as store:
            self._done_steps = {k[0] for k in store.keys()}

    def _on_rollout_start(self) -> None:
        if self.model.num_timesteps >= self._next:
            self.evaluate()
            self._next = (self.model.num_timesteps // self.interval + 1) * self.interval

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self.evaluate()
        if self._env is not None:
            self._env.close()
            self._env = None

    def evaluate(self) -> None:
        """Evaluate the current policy at ``num_timesteps`` (skipped if that step is already stored)."""
        step = int(self.model.num_timesteps)
        if step in self._done_steps:
            if self.on_point is not None:
                self.on_point(step)
            return
        t0, c0 = time.perf_counter(), time.process_time()
        if self._env is None:
            self._env = self.make_env()
        rows = model_rows(self.model, self._env, label=self.label, env_id=self.env_id, seed=self.seed,
                          episodes=self.episodes)
        with curve_store(self.run_dir) as store:
            for row in rows:
                store.insert({"step": step, **row})
        self._done_steps.add(step)
        self.seconds += time.perf_counter() - t0
        self.cpu_seconds += time.process_time() - c0
        if self.on_point is not None:
            self.on_point(step)


__all__ = ["CURVE_COLUMNS", "CURVE_FILE", "LearningCurveCallback", "curve_store", "episode_row", "model_rows",
           "run_episode"]
