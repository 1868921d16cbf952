"""VecNormalize statistics as a plain ``.npz`` (never pickle): saved by training, read by evaluation and resume.

SB3's ``VecNormalize.save`` pickles the whole wrapper, and unpickling a file
runs whatever code it names, so a run directory from someone else could run a
command when evaluated. The run directory therefore keeps only numbers
(:data:`NPZ_FIELDS`), read with ``numpy.load(allow_pickle=False)``:

=================  ========================================================
field              meaning (SB3 ``VecNormalize`` attribute)
=================  ========================================================
obs_rms_mean/var   running mean and variance of each observation entry (float64, obs shape)
obs_rms_count      number of observations behind them
ret_rms_mean/var   running mean and variance of the discounted return (float64, shape ``()``)
ret_rms_count      number of returns behind them
clip_obs           normalised observations are clipped to ``±clip_obs``
clip_reward        normalised rewards are clipped to ``±clip_reward``
epsilon            added to the variance before the square root
gamma              discount of the running return
norm_obs           whether observations are normalised
norm_reward        whether rewards are normalised (training only)
=================  ========================================================

:class:`NormalizationStats` holds them frozen (arrays read-only) and normalises
observations exactly as ``VecNormalize.normalize_obs`` does; :meth:`wrap`
rebuilds a training ``VecNormalize`` around a VecEnv for resume. The episode
accumulator ``returns`` is not kept here: a checkpoint's state file holds it
(:mod:`agents.resume_state`). Observations must be arrays (no ``Dict`` spaces).
"""

from __future__ import annotations

import pickle
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from agents.atomic import atomic_write

#: The fields of a statistics file, in order.
NPZ_FIELDS = ("obs_rms_mean", "obs_rms_var", "obs_rms_count", "ret_rms_mean", "ret_rms_var", "ret_rms_count",
              "clip_obs", "clip_reward", "epsilon", "gamma", "norm_obs", "norm_reward")
_FLAGS = ("norm_obs", "norm_reward")


@dataclass(frozen=True)
class NormalizationStats:
    """Frozen VecNormalize statistics (see the module docstring for the fields and units)."""

    obs_rms_mean: np.ndarray
    obs_rms_var: np.ndarray
    obs_rms_count: float
    ret_rms_mean: np.ndarray
    ret_rms_var: np.ndarray
    ret_rms_count: float
    clip_obs: float
    clip_reward: float
    epsilon: float
    gamma: float
    norm_obs: bool
    norm_reward: bool

    def __post_init__(self) -> None:
        for name in ("obs_rms_mean", "obs_rms_var", "ret_rms_mean", "ret_rms_var"):
            a = np.array(getattr(self, name), dtype=np.float64)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if self.obs_rms_mean.shape != self.obs_rms_var.shape or self.ret_rms_mean.shape != ():
            raise ValueError(f"normalisation statistics: obs mean {self.obs_rms_mean.shape} and var "
                             f"{self.obs_rms_var.shape} must match, the return's must be scalars")

    @classmethod
    def from_vec_normalize(cls, vec_normalize) -> NormalizationStats:
        """The statistics of an SB3 ``VecNormalize`` (its public attributes)."""
        obs, ret = vec_normalize.obs_rms, vec_normalize.ret_rms
        if isinstance(obs, dict):
            raise ValueError("VecNormalize of a Dict observation space is not supported")
        return cls(obs.mean, obs.var, float(obs.count), ret.mean, ret.var, float(ret.count),
                   float(vec_normalize.clip_obs), float(vec_normalize.clip_reward), float(vec_normalize.epsilon),
                   float(vec_normalize.gamma), bool(vec_normalize.norm_obs), bool(vec_normalize.norm_reward))

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        """``clip((obs − mean) / sqrt(var + epsilon), ±clip_obs)`` as float32 (``VecNormalize.normalize_obs``);
        a copy of ``obs`` when ``norm_obs`` is off."""
        if not self.norm_obs:
            return np.array(obs, copy=True)
        z = (obs - self.obs_rms_mean) / np.sqrt(self.obs_rms_var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    def wrap(self, venv, training: bool = True):
        """A ``VecNormalize`` around ``venv`` with these statistics (for resuming training)."""
        from stable_baselines3.common.vec_env import VecNormalize

        vn = VecNormalize(venv, training=training, norm_obs=self.norm_obs, norm_reward=self.norm_reward,
                          clip_obs=self.clip_obs, clip_reward=self.clip_reward, gamma=self.gamma,
                          epsilon=self.epsilon)
        if vn.obs_rms.mean.shape != self.obs_rms_mean.shape:
            raise ValueError(f"normalisation statistics of shape {self.obs_rms_mean.shape} for observations of "
                             f"shape {vn.obs_rms.mean.shape}")
        for rms, prefix in ((vn.obs_rms, "obs_rms"), (vn.ret_rms, "ret_rms")):
            rms.mean = np.array(getattr(self, f"{prefix}_mean"))
            rms.var = np.array(getattr(self, f"{prefix}_var"))
            rms.count = getattr(self, f"{prefix}_count")
        return vn


def save_normalization(stats: NormalizationStats, path: str | Path) -> Path:
    """Write ``stats`` to ``path`` (``.npz``) atomically (:func:`agents.atomic.atomic_write`)."""
    arrays = {f.name: np.asarray(getattr(stats, f.name)) for f in fields(stats)}
    return atomic_write(path, lambda f: np.savez(f, **arrays))


def load_normalization(path: str | Path) -> NormalizationStats:
    """Read a statistics file without pickle; a missing, damaged or foreign file is a ``ValueError`` naming it."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as z:
            names = set(z.files)
            if names != set(NPZ_FIELDS):
                raise ValueError(f"holds fields {sorted(names)}, not {list(NPZ_FIELDS)}")
            arrays = {k: z[k] for k in NPZ_FIELDS}  # an object array raises here (allow_pickle=False)
    except (OSError, EOFError, zipfile.BadZipFile, ValueError) as exc:
        raise ValueError(f"{path} is not a normalisation statistics file: {exc}") from None
    values = {}
    for k, a in arrays.items():
        want = "b" if k in _FLAGS else "f"
        if a.dtype.kind != want and not (want == "f" and a.dtype.kind in "iu"):
            raise ValueError(f"{path}: field {k!r} has dtype {a.dtype}, expected {'bool' if want == 'b' else 'float'}")
        if k not in ("obs_rms_mean", "obs_rms_var") and a.shape != ():
            raise ValueError(f"{path}: field {k!r} has shape {a.shape}, expected a scalar")
        values[k] = a if k.endswith(("_mean", "_var")) else (bool(a) if want == "b" else float(a))
    return NormalizationStats(**values)


def convert_trusted_pickle(pkl_path: str | Path, npz_path: str | Path) -> Path:
    """Convert a ``VecNormalize.save`` pickle **you trust** (your own older run) to a statistics file.

    This unpickles ``pkl_path``, which runs any code the file names: never use it on a
    file from someone else. Nothing in the project calls it."""
    from stable_baselines3.common.vec_env import VecNormalize

    with open(pkl_path, "rb") as f:
        vec_normalize = pickle.load(f)  # noqa: S301  (explicitly trusted, see the docstring)
    if not isinstance(vec_normalize, VecNormalize):
        raise ValueError(f"{pkl_path} holds a {type(vec_normalize).__name__}, not a VecNormalize")
    return save_normalization(NormalizationStats.from_vec_normalize(vec_normalize), npz_path)


__all__ = ["NPZ_FIELDS", "NormalizationStats", "convert_trusted_pickle", "load_normalization", "save_normalization"]
