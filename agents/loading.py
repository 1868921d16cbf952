"""Load a trained agent from its run directory and rebuild its env for evaluation.

:func:`load_agent` reads the run's config, ``model.zip`` (SB3's format, which
can run code when loaded: see :mod:`agents.run_dir`) and its normalisation
statistics (plain ``.npz``); :func:`make_eval_env` builds the agent's env
with the training-time observation normalisation, frozen.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

from agents.factory import algo_class, check_env_id, make_env
from agents.normalization import NormalizationStats, load_normalization
from agents.run_config import RunConfig
from agents.run_dir import CHECKPOINT_DIR, LEGACY_VECNORMALIZE_FILE, MODEL_FILE, VECNORMALIZE_FILE, load_config


@dataclass
class LoadedAgent:
    """A trained agent and what is needed to rebuild its env (see :func:`make_eval_env`).

    ``policy`` is the SB3 model (``predict(obs, state, episode_start,
    deterministic)``); ``vecnormalize`` holds the training-time normalisation
    statistics, frozen (:class:`agents.normalization.NormalizationStats`:
    ``normalize_obs(obs)``, or ``wrap(venv, training=False)`` for a VecEnv of
    your own), or ``None``.
    """

    policy: BaseAlgorithm
    env_id: str
    env_kwargs: dict[str, Any]
    vecnormalize: NormalizationStats | None
    algo: str
    seed: int
    config: RunConfig | None = None
    run_dir: Path | None = None


def load_agent(run_dir: str | Path) -> LoadedAgent:
    """Load the final model of a run directory with its env settings and normalisation.

    A missing or incompatible run dir (no config, unknown algo or env, no
    ``model.zip``, missing or damaged ``vecnormalize.npz``, observation sizes
    that do not match) is a ``ValueError`` naming the reason. ``model.zip`` is
    loaded with SB3 (run directories are code: :mod:`agents.run_dir`).
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"run directory {run_dir} does not exist")
    config = load_config(run_dir)
    check_env_id(config.env_id)
    model_path = run_dir / MODEL_FILE
    if not model_path.is_file():
        hint = " (training incomplete: continue it with scripts/train.py --resume)" \
            if (run_dir / CHECKPOINT_DIR).is_dir() else ""
        raise ValueError(f"{run_dir} has no {MODEL_FILE}{hint}")
    try:
        model = algo_class(config.algo).load(model_path, device="cpu")
    except Exception as exc:  # a corrupt or foreign zip: report why, as the API promises
        raise ValueError(f"cannot load {model_path} as {config.algo}: {exc}") from exc
    vecnormalize = _load_vecnormalize(run_dir, config)
    shape = model.observation_space.shape
    if vecnormalize is not None and vecnormalize.norm_obs and vecnormalize.obs_rms_mean.shape != shape:
        raise ValueError(f"{VECNORMALIZE_FILE} has observation shape {vecnormalize.obs_rms_mean.shape}, "
                         f"the model {shape}")
    return LoadedAgent(policy=model, env_id=config.env_id, env_kwargs=dict(config.env_kwargs),
                       vecnormalize=vecnormalize, algo=config.algo, seed=config.seed, config=config,
                       run_dir=run_dir)


def _load_vecnormalize(run_dir: Path, config: RunConfig) -> NormalizationStats | None:
    """The run's normalisation statistics (``.npz``, no pickle), or ``None`` without ``normalize``."""
    if config.normalize is None:
        return None
    path = run_dir / VECNORMALIZE_FILE
    if not path.is_file():
        legacy = (f"; its {LEGACY_VECNORMALIZE_FILE} is a pickle and is not loaded (it can run code): if you "
                  "made it, convert it with agents.normalization.convert_trusted_pickle") \
            if (run_dir / LEGACY_VECNORMALIZE_FILE).exists() else ""
        raise ValueError(f"{run_dir}: the config normalises observations but {VECNORMALIZE_FILE} is missing{legacy}")
    return load_normalization(path)


class NormalizeObservationFrom(gym.ObservationWrapper):
    """Normalise observations with frozen statistics (exactly ``VecNormalize.normalize_obs``)."""

    def __init__(self, env: gym.Env, vecnormalize: NormalizationStats) -> None:
        super().__init__(env)
        self.vecnormalize = vecnormalize
        clip = float(vecnormalize.clip_obs)
        self.observation_space = gym.spaces.Box(-clip, clip, env.observation_space.shape, np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return self.vecnormalize.normalize_obs(observation)


def make_eval_env(loaded: LoadedAgent, **overrides: Any) -> gym.Env:
    """The agent's env (same ``env_kwargs``, prior included) updated by ``overrides``, as a ``gymnasium.Env``.

    Observations are normalised exactly as in training when the run used
    ``VecNormalize`` (frozen statistics); rewards and ``info`` are the env's
    own. ``overrides`` are env keyword arguments (task fields such as
    ``duration``, ``model_error``, ``contact``; ``record_trace``, …); the time
    limit follows the env's duration. Observation sizes that no longer match
    the policy (e.g. ``prior=None`` for a residual agent) are a ``ValueError``.
    ``env_kwargs`` keep the training scenario unless ``overrides`` replace it
    (the evaluation harness always sets the job's scenario).
    """
    kwargs = {**loaded.env_kwargs, **overrides}
    env = make_env(loaded.env_id, **kwargs)
    shape = loaded.policy.observation_space.shape
    if env.observation_space.shape != shape:
        env.close()
        raise ValueError(f"env observation shape {env.observation_space.shape} (kwargs {kwargs}) does not "
                         f"match the policy's {shape}")
    if loaded.vecnormalize is not None and loaded.vecnormalize.norm_obs:
        env = NormalizeObservationFrom(env, loaded.vecnormalize)  # shared: the statistics are frozen
    return env


__all__ = ["LoadedAgent", "NormalizeObservationFrom", "load_agent", "make_eval_env"]
