"""Training callbacks: resumable checkpoints and evaluations, residual init for the zoo route."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from agents.residual import init_residual_policy

CHECKPOINT_PREFIX = "rl_model"
_CHECKPOINT_RE = re.compile(rf"^{CHECKPOINT_PREFIX}_(\d+)_steps\.zip$")


class RolloutCheckpointCallback(BaseCallback):
    """Save model, replay buffer and VecNormalize every ``save_freq`` env steps, between rollouts.

    SB3's ``CheckpointCallback`` saves inside ``on_step``: before that step's
    transition is in the replay buffer and before the rollout's gradient
    update, so resuming from it silently drops data. Saving at
    ``on_rollout_start`` (after the previous rollout was stored and trained
    on) captures a consistent state; with PPO the step count is then a
    multiple of ``n_steps · n_envs``. File names are SB3's
    (``rl_model_<N>_steps.zip``, ``rl_model_replay_buffer_<N>_steps.pkl``,
    ``rl_model_vecnormalize_<N>_steps.pkl``); the ``.zip`` is written last, so
    its presence marks a complete checkpoint.
    """

    def __init__(self, save_freq: int, save_path: str | Path, verbose: int = 0) -> None:
        super().__init__(verbose)
        if save_freq <= 0:
            raise ValueError(f"save_freq must be > 0 env steps, got {save_freq}")
        self.save_freq = int(save_freq)
        self.save_path = Path(save_path)
        self._last_saved = 0

    def _init_callback(self) -> None:
        self.save_path.mkdir(parents=True, exist_ok=True)
        self._last_saved = self.model.num_timesteps

    def _on_rollout_start(self) -> None:
        n = self.model.num_timesteps
        if n > 0 and n - self._last_saved >= self.save_freq:
            self.save(n)

    def _on_step(self) -> bool:
        return True

    def save(self, n: int) -> Path:
        """Write checkpoint ``n`` (replay buffer and VecNormalize first, model last)."""
        stem = self.save_path / CHECKPOINT_PREFIX
        if hasattr(self.model, "replay_buffer") and self.model.replay_buffer is not None:
            self.model.save_replay_buffer(f"{stem}_replay_buffer_{n}_steps.pkl")
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:
            vec_normalize.save(f"{stem}_vecnormalize_{n}_steps.pkl")
        path = Path(f"{stem}_{n}_steps.zip")
        self.model.save(path)
        self._last_saved = n
        if self.verbose:
            print(f"checkpoint {path}")
        return path


def latest_checkpoint(checkpoint_dir: str | Path) -> tuple[int, Path] | None:
    """``(num_timesteps, model path)`` of the newest complete checkpoint, or ``None``."""
    d = Path(checkpoint_dir)
    if not d.is_dir():
        return None
    found = [(int(m.group(1)), p) for p in d.iterdir() if (m := _CHECKPOINT_RE.match(p.name))]
    return max(found) if found else None


class ResumableEvalCallback(EvalCallback):
    """``EvalCallback`` that also evaluates at step 0 and at the end, and keeps earlier evaluations on resume.

    The step-0 evaluation shows where training starts (for a residual agent:
    the prior's return); the final one scores the saved model. On resume the
    existing ``evaluations.npz`` is read back (up to the resumed step), so it
    is extended rather than overwritten.
    """

    def _init_callback(self) -> None:
        super()._init_callback()
        path = Path(f"{self.log_path}.npz") if self.log_path else None
        if path is not None and path.exists():
            with np.load(path) as data:
                # evaluations after the checkpoint we resume from are redone: drop them
                keep = [i for i, t in enumerate(data["timesteps"]) if t <= self.model.num_timesteps]
                self.evaluations_timesteps = [int(data["timesteps"][i]) for i in keep]
                self.evaluations_results = [list(data["results"][i]) for i in keep]
                self.evaluations_length = [list(data["ep_lengths"][i]) for i in keep]
            if self.evaluations_results:
                self.best_mean_reward = float(max(np.mean(r) for r in self.evaluations_results))

    def _on_training_start(self) -> None:
        if self.model.num_timesteps == 0 and self.eval_freq > 0:
            self._evaluate_now()

    def _on_training_end(self) -> None:
        done = self.evaluations_timesteps[-1] if self.evaluations_timesteps else None
        if self.eval_freq > 0 and done != self.model.num_timesteps:
            self._evaluate_now()  # the final policy is always evaluated

    def _evaluate_now(self) -> None:
        calls, self.n_calls = self.n_calls, 0  # EvalCallback evaluates when n_calls % eval_freq == 0
        self.num_timesteps = self.model.num_timesteps
        self._on_step()
        self.n_calls = calls


class ResidualInitCallback(BaseCallback):
    """Apply :func:`agents.residual.init_residual_policy` when training starts (zoo route).

    rl-baselines3-zoo builds the model itself, so our factory's residual
    initialisation never runs there. Listing this class under ``callback`` in
    the zoo hyperparameters zeroes the mean layer and sets the small log-std
    before the first step (only for a fresh model, ``num_timesteps == 0``). It
    cannot change SB3's uniform warm-up: use ``learning_starts: 0`` with it.
    """

    def _on_training_start(self) -> None:
        if self.model.num_timesteps == 0:
            init_residual_policy(self.model)

    def _on_step(self) -> bool:
        return True


__all__ = [
    "CHECKPOINT_PREFIX",
    "ResidualInitCallback",
    "ResumableEvalCallback",
    "RolloutCheckpointCallback",
    "latest_checkpoint",
]
