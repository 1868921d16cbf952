"""What the SB3 (and SBX) classes say about themselves: constructor parameters and defaults, rollout size,
update-to-data ratio, versions.

Read with :func:`inspect.signature`, so a config is checked against the SB3
version installed (:func:`agents.factory.check_hyperparameters`) and a run
records the defaults it did not set (``RunConfig.sb3_defaults``).
"""

from __future__ import annotations

import inspect
import math
import sys
from collections.abc import Collection, Mapping
from fractions import Fraction
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm


def parameter_names(fn: Any) -> set[str]:
    """Names of ``fn``'s parameters, ``*args`` and ``**kwargs`` left out."""
    return {p.name for p in inspect.signature(fn).parameters.values()
            if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}


def rollout_size(cls: type[BaseAlgorithm], hyper: Mapping[str, Any], n_envs: int) -> int:
    """Env steps per collect/train cycle: totals are rounded up to it so that resume is exact."""
    defaults = {p.name: p.default for p in inspect.signature(cls.__init__).parameters.values()}
    if issubclass(cls, OnPolicyAlgorithm):
        return int(hyper.get("n_steps", defaults["n_steps"])) * n_envs
    freq = hyper.get("train_freq", defaults.get("train_freq", 1))
    if isinstance(freq, (list, tuple)) and len(freq) == 2 and freq[1] == "step":
        freq = freq[0]
    if not isinstance(freq, int) or isinstance(freq, bool):
        raise ValueError(f"train_freq must be an integer number of steps or [n, \"step\"] (an exact resume "
                         f"needs a fixed rollout), got {freq!r}")
    return int(freq) * n_envs


def update_to_data(cls: type[BaseAlgorithm], hyper: Mapping[str, Any], n_envs: int) -> Fraction:
    """Gradient steps per env step of an off-policy algorithm: ``gradient_steps / (train_freq · n_envs)``.

    SB3 and SBX collect ``train_freq`` steps of each of the ``n_envs`` envs, then
    take ``gradient_steps`` gradient steps (``-1``: as many as env steps
    collected, UTD 1). ``ValueError`` for an on-policy algorithm (PPO has no
    replay: its updates per rollout are ``n_epochs · n_steps · n_envs / batch_size``).
    """
    if issubclass(cls, OnPolicyAlgorithm):
        raise ValueError(f"{cls.__name__} is on-policy: the update-to-data ratio is an off-policy notion")
    defaults = {p.name: p.default for p in inspect.signature(cls.__init__).parameters.values()}
    rollout = rollout_size(cls, hyper, n_envs)
    steps = int(hyper.get("gradient_steps", defaults["gradient_steps"]))
    return Fraction(1) if steps == -1 else Fraction(steps, rollout)


def round_up(n: int, chunk: int) -> int:
    """``n`` rounded up to a multiple of ``chunk`` (a note on stderr when it changes)."""
    rounded = int(math.ceil(n / chunk) * chunk)
    if rounded != n:
        print(f"note: n_timesteps {n} rounded up to {rounded} (a multiple of the rollout size {chunk})",
              file=sys.stderr)
    return rounded


def constructor_defaults(cls: type[BaseAlgorithm], hyper: Mapping[str, Any], reserved: Collection[str]
                         ) -> dict[str, Any]:
    """The plain (YAML-able) constructor defaults ``hyper`` does not set, ``reserved`` keys left out.

    ``device`` is recorded as ``cpu``, what :func:`agents.factory.make_model` passes.
    """
    out = {}
    for p in inspect.signature(cls.__init__).parameters.values():
        if p.name in hyper or p.name in reserved or p.default is inspect.Parameter.empty:
            continue
        if p.default is None or isinstance(p.default, (bool, int, float, str)):
            out[p.name] = p.default
    if "device" in out:
        out["device"] = "cpu"
    return out


def library_versions(jax: bool = False) -> dict[str, str]:
    """Versions of Python and of the libraries a run depends on; ``jax``: also SBX's (sbx-rl, jax, flax,
    optax), read from the installed distributions without importing them."""
    from importlib.metadata import version  # noqa: PLC0415

    import gymnasium  # noqa: PLC0415
    import numpy  # noqa: PLC0415
    import stable_baselines3  # noqa: PLC0415
    import torch  # noqa: PLC0415

    out = {"python": sys.version.split()[0], "stable_baselines3": str(stable_baselines3.__version__),
           "torch": str(torch.__version__), "gymnasium": str(gymnasium.__version__), "numpy": str(numpy.__version__)}
    if jax:
        out.update({name: version(dist) for name, dist in (("sbx", "sbx-rl"), ("jax", "jax"), ("flax", "flax"),
                                                            ("optax", "optax"))})
    return out


__all__ = ["constructor_defaults", "library_versions", "parameter_names", "rollout_size", "round_up",
           "update_to_data"]
