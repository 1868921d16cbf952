"""Training as a library: a fresh run into a run directory, or a resumed one from its newest intact checkpoint.

:func:`train` is what ``scripts/train.py`` (:mod:`agents.cli.train`) and
in-process callers such as a study runner use. A fresh run builds the envs
and the model first (so a bad value fails before anything is written), then
writes ``config.yaml`` and learns to ``config.n_timesteps``, checkpointing
every ``checkpoint_freq`` env steps (:class:`agents.callbacks.RolloutCheckpointCallback`)
and evaluating every ``eval_freq`` (:class:`agents.callbacks.ResumableEvalCallback`).
When it reaches the total it writes ``vecnormalize.npz``, ``summary.yaml``
and, last, ``model.zip`` (each atomically): ``model.zip`` marks a complete run.
A resumed run takes the newest *intact* checkpoint — its ``.zip`` passes the
zip checks and loads, and its normaliser and replay buffer, where the run has
them, are present and load — says which on stderr and in
:attr:`TrainResult.resumed_from` (with the reasons the newer ones were
skipped), and learns to the same total; a complete run returns at once. The
layout of a run directory and why it is code, not data: :mod:`agents.run_dir`.
"""

from __future__ import annotations

import shutil
import sys
import time
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import set_random_seed

from agents.atomic import atomic_write, atomic_write_text, remove_temporaries
from agents.callbacks import (
    Checkpoint,
    ResumableEvalCallback,
    RolloutCheckpointCallback,
    latest_checkpoint,
    list_checkpoints,
    remove_other_replay_buffers,
)
from agents.factory import SBX_ALGOS, algo_class, make_model, make_training_env
from agents.normalization import NormalizationStats, load_normalization, save_normalization
from agents.resume_state import TrainingState
from agents.run_config import RunConfig
from agents.run_dir import (
    CHECKPOINT_DIR,
    CONFIG_FILE,
    EVAL_DIR,
    MODEL_FILE,
    SUMMARY_FILE,
    TENSORBOARD_DIR,
    VECNORMALIZE_FILE,
    append_command,
    config_yaml,
    load_config,
    write_config,
)
from agents.threads import set_jax_threads, set_torch_threads

EVAL_SEED_OFFSET = 10_000  # the eval env's seed: seed + offset (the envs are deterministic today)


class TrainingFailed(RuntimeError):
    """``learn`` raised: the run directory is kept for a resume if it has a checkpoint, else removed."""


@dataclass(frozen=True)
class TrainResult:
    """What one :func:`train` call did.

    ``num_timesteps`` is the model's env-step count at the end (``config.n_timesteps`` when
    ``complete``; fewer if a callback stopped training, which then writes no ``model.zip``);
    ``start`` the count this call began at; ``seconds`` the wall time of its ``learn`` (0 for a
    run that was already complete). ``resumed_from`` is the checkpoint ``.zip`` a resume loaded
    (``None`` for a fresh or already complete run); ``skipped_checkpoints`` names each newer
    checkpoint found damaged and why.
    """

    run_dir: Path
    num_timesteps: int
    start: int
    seconds: float
    complete: bool
    already_complete: bool = False
    resumed_from: Path | None = None
    skipped_checkpoints: tuple[str, ...] = ()

    @property
    def steps_per_second(self) -> float:
        """Env steps per wall second of this call (0 when it trained nothing)."""
        steps = self.num_timesteps - self.start
        return steps / self.seconds if steps and self.seconds > 0 else 0.0


def train(config: RunConfig, run_dir: str | Path, *, resume: bool = False,
          extra_callbacks: Sequence[BaseCallback] = (), progress_bar: bool = False, verbose: int = 0,
          overwrite: bool = False, command: Sequence[str] | None = None) -> TrainResult:
    """Train ``config`` into ``run_dir`` (fresh), or continue it (``resume``) to ``config.n_timesteps``.

    Fresh: ``run_dir`` must be absent or empty unless ``overwrite`` (then it is replaced once the
    model is built). Resume: ``run_dir`` must hold this ``config`` (its ``config.yaml``) and a
    checkpoint, unless the run is complete. ``extra_callbacks`` run after the checkpoint and
    evaluation callbacks; ``command`` (argv) is appended to ``command.txt`` once training starts.
    Bad input (config, run directory, no intact checkpoint) is a ``ValueError`` (``FileExistsError``
    for a used run directory) with nothing written; a failure inside ``learn`` is
    :class:`TrainingFailed`; ``KeyboardInterrupt`` propagates after the same clean-up.
    """
    run_dir = Path(run_dir)
    options = {"extra_callbacks": tuple(extra_callbacks), "progress_bar": progress_bar, "verbose": verbose,
               "command": command}
    if resume:
        if overwrite:
            raise ValueError("overwrite and resume exclude each other")
        return _resume(config, run_dir, **options)
    return _train_new(config, run_dir, overwrite=overwrite, **options)


def make_envs(config: RunConfig, wrap_normalize: bool = True):
    """The training VecEnv (normalised per ``config.normalize`` unless ``wrap_normalize`` is off) and the
    evaluation VecEnv (nominal unless ``eval_scenario``, seed ``seed + EVAL_SEED_OFFSET``)."""
    gamma = float(config.hyperparameters.get("gamma", 0.99))
    normalize = config.normalize if wrap_normalize else None
    try:
        env = make_training_env(config.env_id, config.env_kwargs, n_envs=config.n_envs, seed=config.seed,
                                normalize=normalize, gamma=gamma, vec_env=config.vec_env)
    except TypeError as exc:  # e.g. an env keyword the env does not take
        raise ValueError(f"cannot make {config.env_id} with env_kwargs {config.env_kwargs}: {exc}") from exc
    try:
        eval_env = make_training_env(config.env_id, config.eval_env_kwargs(), n_envs=1,
                                     seed=config.seed + EVAL_SEED_OFFSET, normalize=config.normalize, gamma=gamma,
                                     eval_env=True)
    except BaseException:
        env.close()
        raise
    return env, eval_env


def _train_new(config: RunConfig, run_dir: Path, *, overwrite: bool, extra_callbacks: tuple[BaseCallback, ...],
               progress_bar: bool, verbose: int, command: Sequence[str] | None) -> TrainResult:
    if run_dir.exists() and not run_dir.is_dir():
        raise ValueError(f"run directory {run_dir} is a file")
    if run_dir.exists() and any(run_dir.iterdir()) and not overwrite:
        raise FileExistsError(f"run directory {run_dir} exists: continue it with --resume or replace it with "
                              "--overwrite")
    set_random_seed(config.seed)
    # Building the envs and the model checks the env kwargs, the prior and every value before writing.
    env, eval_env = make_envs(config)
    try:
        try:
            model = make_model(config.algo, env, config.hyperparameters, seed=config.seed,
                               tensorboard_log=str(run_dir / TENSORBOARD_DIR), verbose=verbose,
                               torch_threads=config.torch_threads)
        except (TypeError, ValueError, AssertionError) as exc:  # SB3's own checks of the values
            raise ValueError(f"cannot build {config.algo} from hyperparameters {config.hyperparameters}: "
                             f"{exc}") from exc
        config_yaml(config)  # not plain YAML: an error before the run directory exists
    except BaseException:
        env.close()
        eval_env.close()
        raise
    if run_dir.exists() and overwrite:
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    write_config(run_dir, config)
    if command is not None:
        append_command(run_dir, command)
    scenario = config.env_kwargs.get("scenario")
    print(f"training {config.algo} on {config.env_id} for {config.n_timesteps} steps into {run_dir}"
          + (f" (scenarios {scenario!r} drawn at every reset)" if scenario is not None else ""), file=sys.stderr)
    return _learn(model, config, run_dir, env, eval_env, fresh=True, extra_callbacks=extra_callbacks,
                  progress_bar=progress_bar)


def _resume(config: RunConfig, run_dir: Path, *, extra_callbacks: tuple[BaseCallback, ...], progress_bar: bool,
            verbose: int, command: Sequence[str] | None) -> TrainResult:
    if not run_dir.is_dir():
        raise ValueError(f"nothing to resume: {run_dir} does not exist")
    stored = load_config(run_dir)
    if stored != config:
        a, b = stored.to_dict(), config.to_dict()
        differ = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        raise ValueError(f"the given config differs from {run_dir / CONFIG_FILE} in {differ}")
    if (run_dir / MODEL_FILE).is_file():  # written only when training reached n_timesteps
        return TrainResult(run_dir, config.n_timesteps, config.n_timesteps, 0.0, complete=True,
                           already_complete=True)
    checkpoint_dir = run_dir / CHECKPOINT_DIR
    checkpoints = list_checkpoints(checkpoint_dir)
    if not checkpoints:
        raise ValueError(f"nothing to resume: no checkpoint in {checkpoint_dir}")
    set_torch_threads(config.torch_threads)
    if config.algo in SBX_ALGOS:
        set_jax_threads(config.torch_threads)  # before the model (and JAX's backend) loads
    env, eval_env = make_envs(config, wrap_normalize=False)
    try:
        model, state, checkpoint, skipped = _load_newest_intact(config, run_dir, env, checkpoints, verbose)
        if state is not None:
            state.restore(model)  # the envs replayed to their mid-episode state, the random streams set
    except BaseException:
        env.close()
        eval_env.close()
        raise
    remove_temporaries(checkpoint_dir)  # left by a writer killed mid-checkpoint
    if getattr(model, "replay_buffer", None) is not None:
        remove_other_replay_buffers(checkpoint)  # e.g. one renamed in place by a writer killed before its zip
    if command is not None:
        append_command(run_dir, command)
    for reason in skipped:
        print(f"skipped damaged checkpoint {reason}", file=sys.stderr)
    how = "exactly (envs and random streams restored)" if state is not None else \
        "inexactly (the checkpoint has no env and RNG state: the envs start new episodes)"
    print(f"resuming {run_dir} from {checkpoint.model.relative_to(run_dir)} at {checkpoint.steps} of "
          f"{config.n_timesteps} steps, {how}", file=sys.stderr)
    return _learn(model, config, run_dir, model.get_env(), eval_env, fresh=False, extra_callbacks=extra_callbacks,
                  progress_bar=progress_bar, resumed_from=checkpoint.model, skipped=tuple(skipped))


def _load_newest_intact(config: RunConfig, run_dir: Path, env, checkpoints: list[Checkpoint], verbose: int):
    """``(model, state, checkpoint, skipped)``: the newest checkpoint that loads completely (``state``: its
    :class:`~agents.resume_state.TrainingState`, ``None`` if it has none), and why newer ones did not."""
    skipped = []
    for checkpoint in checkpoints:
        set_random_seed(config.seed + checkpoint.steps)  # the same state whichever checkpoint is loaded
        try:
            return (*_load_checkpoint(config, run_dir, env, checkpoint, verbose), checkpoint, skipped)
        except _Damaged as exc:
            skipped.append(f"{checkpoint.model.name} ({exc})")
    raise ValueError(f"nothing to resume: no intact checkpoint in {run_dir / CHECKPOINT_DIR}: " + "; ".join(skipped))


class _Damaged(Exception):
    """A checkpoint file is missing or does not load."""


def _load_checkpoint(config: RunConfig, run_dir: Path, env, checkpoint: Checkpoint,
                     verbose: int) -> tuple[BaseAlgorithm, TrainingState | None]:
    cls = algo_class(config.algo)
    try:
        with zipfile.ZipFile(checkpoint.model) as z:
            bad = z.testzip()
            if bad is not None or "data" not in z.namelist():
                raise _Damaged(f"zip member {bad or 'data'} is damaged or missing")
    except (OSError, zipfile.BadZipFile, EOFError) as exc:
        raise _Damaged(f"not a readable zip: {exc}") from None
    venv = env
    if config.normalize is not None:
        try:
            venv = load_normalization(checkpoint.vecnormalize).wrap(env, training=True)
        except ValueError as exc:
            raise _Damaged(f"normaliser: {exc}") from None
    exact = checkpoint.state.is_file()  # then the envs are replayed: keep the model's last observation
    try:
        model = cls.load(checkpoint.model, env=venv, device="cpu", tensorboard_log=str(run_dir / TENSORBOARD_DIR),
                         verbose=verbose, force_reset=not exact)
    except Exception as exc:  # SB3 reports a damaged file with many exception types
        raise _Damaged(f"model does not load: {type(exc).__name__}: {exc}") from None
    if getattr(model, "replay_buffer", None) is not None:
        if not checkpoint.replay_buffer.is_file():
            raise _Damaged(f"{checkpoint.replay_buffer.name} is missing (only the newest two checkpoints keep one)")
        try:
            model.load_replay_buffer(checkpoint.replay_buffer)
        except Exception as exc:  # a truncated pickle: EOFError, UnpicklingError, …
            raise _Damaged(f"replay buffer does not load: {type(exc).__name__}: {exc}") from None
    if not exact:
        return model, None
    try:
        return model, TrainingState.load(checkpoint.state)
    except ValueError as exc:
        raise _Damaged(f"state: {exc}") from None


def _learn(model: BaseAlgorithm, config: RunConfig, run_dir: Path, env, eval_env, *, fresh: bool,
           extra_callbacks: tuple[BaseCallback, ...], progress_bar: bool, resumed_from: Path | None = None,
           skipped: tuple[str, ...] = ()) -> TrainResult:
    n_envs = config.n_envs
    checkpoints = RolloutCheckpointCallback(config.checkpoint_freq, run_dir / CHECKPOINT_DIR)
    evaluation = ResumableEvalCallback(eval_env, n_eval_episodes=config.n_eval_episodes,
                                       eval_freq=max(config.eval_freq // n_envs, 1),
                                       log_path=str(run_dir / EVAL_DIR), deterministic=True, verbose=0)
    evaluation.n_calls = model.num_timesteps // n_envs  # keep the evaluation schedule across a resume
    start = model.num_timesteps
    t0 = time.perf_counter()
    try:
        model.learn(total_timesteps=config.n_timesteps - start, callback=[checkpoints, evaluation, *extra_callbacks],
                    reset_num_timesteps=fresh, tb_log_name=config.algo, progress_bar=progress_bar)
    except BaseException as exc:
        if fresh and latest_checkpoint(run_dir / CHECKPOINT_DIR) is None:
            shutil.rmtree(run_dir, ignore_errors=True)  # nothing to resume from: leave nothing behind
            message = f"training failed before the first checkpoint, removed {run_dir}: {exc!r}"
        else:
            message = f"training stopped ({exc!r}); continue it with --resume (train(..., resume=True))"
        if isinstance(exc, Exception):
            raise TrainingFailed(message) from exc
        print(f"error: {message}", file=sys.stderr)
        raise
    finally:
        env.close()
        eval_env.close()
    seconds = time.perf_counter() - t0
    complete = model.num_timesteps >= config.n_timesteps
    vec_normalize = model.get_vec_normalize_env()
    if complete and vec_normalize is not None:
        save_normalization(NormalizationStats.from_vec_normalize(vec_normalize), run_dir / VECNORMALIZE_FILE)
    steps = model.num_timesteps - start
    _append_summary(run_dir, {"start": start, "end": model.num_timesteps, "seconds": round(seconds, 2),
                              "steps_per_second": round(steps / max(seconds, 1e-9), 1)})
    if complete:
        atomic_write(run_dir / MODEL_FILE, model.save)  # last: marks the run complete
    return TrainResult(run_dir, model.num_timesteps, start, seconds, complete=complete, resumed_from=resumed_from,
                       skipped_checkpoints=skipped)


def _append_summary(run_dir: Path, segment: dict[str, Any]) -> None:
    path = run_dir / SUMMARY_FILE
    summary = yaml.safe_load(path.read_text()) if path.is_file() else {"segments": []}
    summary["segments"].append(segment)
    summary["num_timesteps"] = segment["end"]
    atomic_write_text(path, yaml.safe_dump(summary, sort_keys=False))


__all__ = ["EVAL_SEED_OFFSET", "TrainResult", "TrainingFailed", "make_envs", "train"]
