"""Run directories: their layout, and reading and writing the run's own files.

Layout of ``runs/<algo>/<EnvName>_<seed>/`` (``EnvName`` without namespace
and version, e.g. ``WallPolish_0``)::

    config.yaml          the fully resolved RunConfig (reload with load_config)
    command.txt          the command line (one line per invocation; --resume appends)
    summary.yaml         num_timesteps, wall time and env steps/s of each training segment
    model.zip            the final model (written last, when training completes)
    vecnormalize.npz     final VecNormalize statistics (only with ``normalize``; agents.normalization)
    checkpoints/         rl_model_<N>_steps.zip, rl_model_vecnormalize_<N>_steps.npz (with ``normalize``)
                         and rl_model_replay_buffer_<N>_steps.pkl (off-policy; the newest checkpoint's only)
    eval/evaluations.npz EvalCallback results on a separate eval env (step 0 included)
    tensorboard/         SB3 tensorboard logs

Every file is written to a temporary name and renamed (:mod:`agents.training`,
:mod:`agents.callbacks`). A run directory is code, not data: ``model.zip`` is
SB3's format, whose ``data`` entry may hold cloudpickled objects that
``SB3.load`` unpickles, and the replay buffers (read only when resuming) are
pickles. Evaluate or resume only run directories you made or trust. What is
read besides the model is plain data: YAML with ``yaml.safe_load`` and the
normalisation statistics with ``numpy.load(allow_pickle=False)`` (a
``vecnormalize.pkl`` of older runs is never opened:
:func:`agents.normalization.convert_trusted_pickle` converts your own).
Loading a trained agent: :mod:`agents.loading`.
"""

from __future__ import annotations

import shlex
from collections.abc import Iterable
from pathlib import Path

import yaml

from agents.atomic import atomic_write_text
from agents.factory import algo_class
from agents.run_config import RunConfig, env_name
from agents.zoo_config import read_yaml_file

CONFIG_FILE, MODEL_FILE, VECNORMALIZE_FILE = "config.yaml", "model.zip", "vecnormalize.npz"
#: The pickled statistics of runs made before the ``.npz`` (never loaded).
LEGACY_VECNORMALIZE_FILE = "vecnormalize.pkl"
COMMAND_FILE, SUMMARY_FILE = "command.txt", "summary.yaml"
CHECKPOINT_DIR, EVAL_DIR, TENSORBOARD_DIR = "checkpoints", "eval", "tensorboard"


def default_run_dir(algo: str, env_id: str, seed: int, root: str | Path = "runs") -> Path:
    """``<root>/<algo>/<EnvName>_<seed>``."""
    return Path(root) / algo / f"{env_name(env_id)}_{seed}"


def config_yaml(config: RunConfig) -> str:
    """``config.yaml`` text (raises ``ValueError`` if a value is not plain YAML)."""
    try:
        return yaml.safe_dump(config.to_dict(), sort_keys=False, default_flow_style=None)
    except yaml.YAMLError as exc:
        raise ValueError(f"the run config is not plain YAML: {exc}") from None


def write_config(run_dir: str | Path, config: RunConfig) -> Path:
    """Write ``run_dir``'s ``config.yaml`` atomically; returns its path."""
    return atomic_write_text(Path(run_dir) / CONFIG_FILE, config_yaml(config))


def load_config(run_dir: str | Path) -> RunConfig:
    """The :class:`RunConfig` of ``run_dir`` (``ValueError`` with the reason if missing or invalid)."""
    path = Path(run_dir) / CONFIG_FILE
    data = read_yaml_file(path, f"{run_dir} is not a run directory: no {CONFIG_FILE}")
    try:
        config = RunConfig.from_dict(data)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    algo_class(config.algo)
    return config


def append_command(run_dir: str | Path, argv: Iterable[str]) -> None:
    with open(Path(run_dir) / COMMAND_FILE, "a") as f:
        f.write(" ".join(shlex.quote(a) for a in argv) + "\n")


__all__ = ["CHECKPOINT_DIR", "COMMAND_FILE", "CONFIG_FILE", "EVAL_DIR", "LEGACY_VECNORMALIZE_FILE", "MODEL_FILE",
           "SUMMARY_FILE", "TENSORBOARD_DIR", "VECNORMALIZE_FILE", "append_command", "config_yaml", "default_run_dir",
           "load_config", "write_config"]
