"""SB3 and SBX agents for the constrained-motion envs: factories, residual set-up, run directories.

* :mod:`agents.factory` — ``sac``, ``ppo``, ``residual_sac``, ``residual_ppo``,
  ``sbx_sac``, ``residual_sbx_sac`` models and their (normalised) vectorised
  envs, with hyperparameter checks;
* :mod:`agents.residual` — start a residual agent exactly at its prior (SPEC §7);
* :mod:`agents.sbx_agents` — SAC through SBX (JAX): residual start, save/load keeping its random streams;
* :mod:`agents.threads` — one torch and JAX thread per process;
* :mod:`agents.run_config` — the run-config schema (``config.yaml``);
* :mod:`agents.zoo_config` — rl-baselines3-zoo files and ``--set`` overrides;
* :mod:`agents.config_resolution` — :func:`resolve_config` with :class:`RunOptions`;
* :mod:`agents.sb3_introspection` — SB3 signatures, rollout size, update-to-data ratio, library versions;
* :mod:`agents.run_dir` — the run directory layout and its files;
* :mod:`agents.loading` — :func:`load_agent` / :func:`make_eval_env` for evaluation;
* :mod:`agents.callbacks` — atomic, resumable checkpoints and evaluations;
* :mod:`agents.training` — :func:`agents.training.train`: a fresh or resumed run;
* :mod:`agents.store`, :mod:`agents.results` — the results store and ``episodes.csv``.

Training from the command line: ``scripts/train.py`` (:mod:`agents.cli.train`). The names below are
imported lazily, so ``import agents.<module>`` of a module that needs no
torch (e.g. evaluation of baselines) does not import stable-baselines3.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "ALGOS": "agents.factory",
    "RESIDUAL_ALGOS": "agents.factory",
    "SBX_ALGOS": "agents.factory",
    "algo_class": "agents.factory",
    "make_env": "agents.factory",
    "make_model": "agents.factory",
    "make_training_env": "agents.factory",
    "ResidualSAC": "agents.residual",
    "init_residual_policy": "agents.residual",
    "LoadedAgent": "agents.loading",
    "RunConfig": "agents.run_config",
    "RunOptions": "agents.config_resolution",
    "load_agent": "agents.loading",
    "load_config": "agents.run_dir",
    "make_eval_env": "agents.loading",
    "resolve_config": "agents.config_resolution",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'agents' has no attribute {name!r}")
