"""SB3 agents for the constrained-motion envs: factories, residual set-up, run directories.

* :mod:`agents.factory` — ``sac``, ``ppo``, ``residual_sac``, ``residual_ppo``
  models and their (normalised) vectorised envs, with hyperparameter checks;
* :mod:`agents.residual` — start a residual agent exactly at its prior (SPEC §7);
* :mod:`agents.run_dir` — zoo-format config resolution, the run directory
  layout, and :func:`load_agent` / :func:`make_eval_env` for evaluation;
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
    "algo_class": "agents.factory",
    "make_env": "agents.factory",
    "make_model": "agents.factory",
    "make_training_env": "agents.factory",
    "ResidualSAC": "agents.residual",
    "init_residual_policy": "agents.residual",
    "LoadedAgent": "agents.run_dir",
    "RunConfig": "agents.run_dir",
    "load_agent": "agents.run_dir",
    "load_config": "agents.run_dir",
    "make_eval_env": "agents.run_dir",
    "resolve_config": "agents.run_dir",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'agents' has no attribute {name!r}")
