"""Evaluation-time ``predict`` without SB3's per-call overhead, bit for bit the same actions.

SB3's ``BaseAlgorithm.predict`` calls ``policy.set_training_mode(False)`` on
every call, which walks every torch module of the policy (actor, critics,
target critics): 40 % of a deterministic ``predict`` of the study's 64×64
MLPs on this machine (288 → 187 µs for SAC, 259 → 145 µs for PPO). The
distributions SB3 builds for each action also check their arguments
(``torch.distributions`` validation), a further 10–50 µs. Neither changes a
number: inside :func:`fast_predict` the policy is put in eval mode once, the
per-call walk is skipped, and distribution validation is off; on exit the
policy's own ``set_training_mode``, its previous mode and torch's validation
default are restored, so training that continues afterwards (the learning
curves evaluate mid-training) is untouched.

SBX models (JAX, :mod:`agents.sbx_agents`) need no fast path: their
``predict`` never walks modules (SBX's policy skips ``set_training_mode``) and
runs one jitted call: 126 µs per call against SB3 SAC's 230 µs plain and
117 µs inside :func:`fast_predict` in the committed ``constrained-bench`` run
(``inference`` rows; a loaded machine, 64–126 vs 79–140 µs in quieter
rounds); a jitted call on the actor's parameters alone, bypassing SBX's
``predict``, saved 0–25 % in a separate measurement, not worth a second path. :func:`fast_predict` accepts an SBX
model and changes nothing of its actions.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


def _keep_mode(mode: bool) -> None:
    """Stands in for ``policy.set_training_mode`` inside :func:`fast_predict`: the mode is already eval."""


@contextmanager
def fast_predict(model: Any) -> Iterator[Any]:
    """``with fast_predict(model): model.predict(obs, deterministic=True)``: the same actions, faster.

    ``model`` is an SB3 algorithm (anything whose ``policy`` has ``set_training_mode`` and ``training``);
    not re-entrant on the same model. Raises ``TypeError`` for anything else.
    """
    import torch.distributions

    policy = getattr(model, "policy", None)
    if policy is None or not hasattr(policy, "set_training_mode") or not hasattr(policy, "training"):
        raise TypeError(f"fast_predict needs an SB3 algorithm with a policy, got {type(model).__name__}")
    if "set_training_mode" in vars(policy):
        raise RuntimeError("fast_predict is already active on this model")
    was_training = bool(policy.training)
    validate = torch.distributions.Distribution._validate_args
    policy.set_training_mode(False)
    policy.set_training_mode = _keep_mode  # the instance attribute shadows the method
    torch.distributions.Distribution.set_default_validate_args(False)
    try:
        yield model
    finally:
        del policy.set_training_mode
        policy.set_training_mode(was_training)
        torch.distributions.Distribution.set_default_validate_args(validate)


__all__ = ["fast_predict"]
