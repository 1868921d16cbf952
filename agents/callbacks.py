"""Training callbacks: atomic, resumable checkpoints and evaluations; residual init for the zoo route."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from agents.atomic import atomic_write
from agents.normalization import NormalizationStats, save_normalization
from agents.residual import init_residual_policy
from agents.resume_state import TrainingState, replayable

CHECKPOINT_PREFIX = "rl_model"
_CHECKPOINT_RE = re.compile(rf"^{CHECKPOINT_PREFIX}_(\d+)_steps\.zip$")


@dataclass(frozen=True)
class Checkpoint:
    """The files of checkpoint ``steps`` (SB3's names; the normaliser as ``.npz``, see :mod:`agents.normalization`;
    ``state``: the envs' and random streams' state for an exact resume, :mod:`agents.resume_state`).

    ``replay_buffer`` and ``vecnormalize`` are where those files belong; whether the run has
    them depends on the algorithm and config.
    """

    steps: int
    model: Path
    replay_buffer: Path
    vecnormalize: Path
    state: Path

    @classmethod
    def at(cls, checkpoint_dir: str | Path, steps: int) -> Checkpoint:
        stem = Path(checkpoint_dir) / CHECKPOINT_PREFIX
        return cls(int(steps), Path(f"{stem}_{steps}_steps.zip"), Path(f"{stem}_replay_buffer_{steps}_steps.pkl"),
                   Path(f"{stem}_vecnormalize_{steps}_steps.npz"), Path(f"{stem}_state_{steps}_steps.pkl"))


def list_checkpoints(checkpoint_dir: str | Path) -> list[Checkpoint]:
    """Every checkpoint whose model ``.zip`` exists, newest first (intact or not: the loader checks)."""
    d = Path(checkpoint_dir)
    if not d.is_dir():
        return []
    steps = sorted((int(m.group(1)) for p in d.iterdir() if (m := _CHECKPOINT_RE.match(p.name))), reverse=True)
    return [Checkpoint.at(d, n) for n in steps]


def latest_checkpoint(checkpoint_dir: str | Path) -> tuple[int, Path] | None:
    """``(num_timesteps, model path)`` of the newest checkpoint, or ``None``."""
    found = list_checkpoints(checkpoint_dir)
    return (found[0].steps, found[0].model) if found else None


def remove_other_replay_buffers(checkpoint: Checkpoint, keep: Checkpoint | None = None) -> int:
    """Delete every replay buffer in ``checkpoint``'s directory but its own (and ``keep``'s); returns how many."""
    kept = {checkpoint.replay_buffer} | ({keep.replay_buffer} if keep is not None else set())
    others = [p for p in checkpoint.model.parent.glob(f"{CHECKPOINT_PREFIX}_replay_buffer_*_steps.pkl")
              if p not in kept]
    for p in others:
        p.unlink(missing_ok=True)
    return len(others)


class RolloutCheckpointCallback(BaseCallback):
    """Save model, replay buffer and VecNormalize statistics every ``save_freq`` env steps, between rollouts.

    SB3's ``CheckpointCallback`` saves inside ``on_step``: before that step's
    transition is in the replay buffer and before the rollout's gradient
    update, so resuming from it silently drops data. Saving at
    ``on_rollout_start`` (after the previous rollout was stored and trained
    on) captures a consistent state; with PPO the step count is then a
    multiple of ``n_steps · n_envs``. Files (:class:`Checkpoint`): the replay
    buffer, then the normaliser, then the envs' and random streams' state
    (:class:`agents.resume_state.TrainingState`, for an exact resume; only when
    the training envs are a DummyVecEnv, which can be replayed), then the model,
    each written to a temporary name and renamed
    (:func:`agents.atomic.atomic_write`), so a checkpoint whose ``.zip`` exists
    is complete and a kill mid-write leaves only a temporary. Once the model is
    in place the replay buffers older than the previous checkpoint's are
    deleted (each is the size of the whole buffer): the newest two checkpoints
    keep theirs, so a torn newest checkpoint falls back to the previous one;
    model ``.zip``, normaliser and state files are kept.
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

    def save(self, n: int) -> Checkpoint:
        """Write checkpoint ``n`` (replay buffer and normaliser first, model last) and drop older replay buffers."""
        checkpoint = Checkpoint.at(self.save_path, n)
        has_buffer = getattr(self.model, "replay_buffer", None) is not None
        if has_buffer:
            atomic_write(checkpoint.replay_buffer, self.model.save_replay_buffer)
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:
            save_normalization(NormalizationStats.from_vec_normalize(vec_normalize), checkpoint.vecnormalize)
        if replayable(self.model.get_env()):
            TrainingState.capture(self.model).save(checkpoint.state)
        atomic_write(checkpoint.model, self.model.save)
        if has_buffer:
            previous = list_checkpoints(self.save_path)[1:2]
            remove_other_replay_buffers(checkpoint, keep=previous[0] if previous else None)
        self._last_saved = n
        if self.verbose:
            print(f"checkpoint {checkpoint.model}")
        return checkpoint


class ResumableEvalCallback(EvalCallback):
    """``EvalCallback`` that also evaluates at step 0 and at the end, and keeps earlier evaluations on resume.

    The step-0 evaluation shows where training starts (for a residual agent:
    the prior's return); the final one scores the saved model. On resume the
    existing ``evaluations.npz`` is read back (up to the resumed step), so it
    is extended rather than overwritten. SB3 writes the file with ``np.savez``
    under ``log_path + ".npz"``; here ``log_path`` names a temporary
    (``.evaluations.<pid>.tmp``), renamed to ``evaluations.npz`` after each
    evaluation, so a kill mid-write leaves the previous file.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.results_path = Path(f"{self.log_path}.npz") if self.log_path is not None else None
        if self.results_path is not None:
            self.log_path = str(self.results_path.with_name(f".{self.results_path.stem}.{os.getpid()}.tmp"))

    def _init_callback(self) -> None:
        super()._init_callback()
        path = self.results_path
        if path is None:
            return
        for stale in path.parent.glob(f".{path.stem}.*.tmp.npz"):  # left by a killed run
            stale.unlink(missing_ok=True)
        if path.exists():
            with np.load(path, allow_pickle=False) as data:
                # evaluations after the checkpoint we resume from are redone: drop them
                keep = [i for i, t in enumerate(data["timesteps"]) if t <= self.model.num_timesteps]
                self.evaluations_timesteps = [int(data["timesteps"][i]) for i in keep]
                self.evaluations_results = [list(data["results"][i]) for i in keep]
                self.evaluations_length = [list(data["ep_lengths"][i]) for i in keep]
            if self.evaluations_results:
                self.best_mean_reward = float(max(np.mean(r) for r in self.evaluations_results))

    def _on_step(self) -> bool:
        n = len(self.evaluations_timesteps)
        keep_going = super()._on_step()
        if self.results_path is not None and len(self.evaluations_timesteps) > n:  # SB3 wrote the temporary
            written = Path(f"{self.log_path}.npz")
            with open(written, "rb+") as f:
                os.fsync(f.fileno())
            os.replace(written, self.results_path)
        return keep_going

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
    "Checkpoint",
    "ResidualInitCallback",
    "ResumableEvalCallback",
    "RolloutCheckpointCallback",
    "latest_checkpoint",
    "list_checkpoints",
    "remove_other_replay_buffers",
]
