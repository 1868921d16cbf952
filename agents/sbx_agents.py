"""SAC through SBX (JAX; ``sbx-rl``, the same API as SB3), pure and residual.

SBX's SAC differs from SB3's in its numerics (JAX, flax networks, optax) and
in where its randomness lives: the update's noise comes from the algorithm's
JAX PRNG key ``model.key``, the exploration noise from ``model.policy.key``.
The adapters here keep what the harness promises for SB3:

* :class:`SbxSAC`: a saved and loaded model continues with the same random
  streams. SB3's ``load`` rebuilds the model through ``_setup_model``, which
  in SBX re-seeds ``key`` from ``seed`` (and SB3 re-seeds the action space),
  so a loaded model would replay the update noise of its first steps; here
  the saved key and action-space state are put back. The replay buffer
  round-trips through SB3's ``save_replay_buffer`` / ``load_replay_buffer``.
* :class:`ResidualSbxSAC`: starts *at* its prior like :mod:`agents.residual`:
  actor mean layer zeroed, log-std layer weights zeroed and bias
  ``policy_kwargs.log_std_init`` (:func:`init_residual_sbx_actor`), warm-up
  sampled from that near-zero policy (:class:`~agents.residual.PolicySampledWarmUp`).

``sbx`` imports JAX and TensorFlow Probability (~5 s), so only this module
imports it (:func:`agents.factory.algo_class` loads it on first use). JAX's
threads: :mod:`agents.threads`.
"""

from __future__ import annotations

from typing import Any

import jax.numpy as jnp
import numpy as np
from flax import linen as nn
from sbx import SAC

from agents.residual import SAC_LOG_STD_BIAS, PolicySampledWarmUp

#: ``policy_kwargs.activation_fn`` names -> flax functions (SB3's names map to torch classes).
ACTIVATIONS = {"relu": nn.relu, "tanh": nn.tanh, "elu": nn.elu, "leaky_relu": nn.leaky_relu, "gelu": nn.gelu,
               "silu": nn.silu}


class SbxSAC(SAC):
    """SBX's SAC whose ``load`` keeps the saved random streams (JAX key, action-space generator)."""

    def _setup_model(self) -> None:
        # BaseAlgorithm.load puts the saved attributes, the pickled policy among them, in place
        # before calling _setup_model; a fresh model has no policy yet.
        loading = getattr(self, "policy", None) is not None
        key = self.key
        space_state = self.action_space.np_random.bit_generator.state if loading else None
        super()._setup_model()
        if loading:
            self.key = key
            self.action_space.np_random.bit_generator.state = space_state


class ResidualSbxSAC(PolicySampledWarmUp, SbxSAC):
    """:class:`SbxSAC` whose warm-up samples the (near-zero) policy; built at the prior by
    :func:`agents.factory.make_model` (:func:`init_residual_sbx_actor`)."""


def actor_output_layers(model: SAC) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(mean, log_std)`` parameter dicts (``kernel``, ``bias``) of the actor's two output layers.

    SBX's ``SquashedGaussianActor`` (``MlpPolicy``) names its dense layers in
    creation order: the hidden ones, then the mean, then the log-std layer.
    """
    layers = model.policy.actor_state.params["params"]
    names = sorted(layers, key=_dense_index)
    if len(names) < 2 or any(set(layers[n]) != {"kernel", "bias"} for n in names):
        raise ValueError(f"residual initialisation needs SBX's MlpPolicy actor (dense layers only), got layers "
                         f"{names}")
    return layers[names[-2]], layers[names[-1]]


def _dense_index(name: str) -> int:
    prefix, _, index = name.rpartition("_")
    if prefix != "Dense" or not index.isdigit():
        raise ValueError(f"residual initialisation needs SBX's MlpPolicy actor (dense layers only), got layer "
                         f"{name!r}")
    return int(index)


def init_residual_sbx_actor(model: SAC, log_std: float | None = None) -> None:
    """Make an SBX SAC actor output the prior: mean layer zeroed, log-std layer ``0 · x + log_std``.

    ``log_std`` defaults to ``policy_kwargs.log_std_init``, else
    :data:`agents.residual.SAC_LOG_STD_BIAS`. The deterministic action is then
    ``tanh(0) = 0`` exactly; the hidden layers keep their random init (so the
    zeroed layers get gradients). Before any gradient step: the optimiser's
    moments are still zero.
    """
    if not isinstance(model, SAC):
        raise ValueError(f"residual SBX initialisation supports sbx.SAC, not {type(model).__name__}")
    value = log_std if log_std is not None else model.policy_kwargs.get("log_std_init", SAC_LOG_STD_BIAS)
    state = model.policy.actor_state
    layers = dict(state.params["params"])
    mean, spread = actor_output_layers(model)
    mean_name, spread_name = sorted(layers, key=_dense_index)[-2:]
    layers[mean_name] = {"kernel": jnp.zeros_like(mean["kernel"]), "bias": jnp.zeros_like(mean["bias"])}
    layers[spread_name] = {"kernel": jnp.zeros_like(spread["kernel"]),
                           "bias": jnp.full_like(spread["bias"], float(value))}
    model.policy.actor_state = state.replace(params={**state.params, "params": layers})


def parameter_arrays(model: SAC) -> dict[str, np.ndarray]:
    """Every network parameter of an SBX SAC (actor, critics, target critics, entropy weight) as numpy
    arrays keyed by path: for equality checks of two models."""
    import jax  # noqa: PLC0415

    trees = {"actor": model.policy.actor_state.params, "qf": model.policy.qf_state.params,
             "qf_target": model.policy.qf_state.target_params, "ent_coef": model.ent_coef_state.params}
    out = {}
    for name, tree in trees.items():
        for path, leaf in jax.tree_util.tree_leaves_with_path(tree):
            out[name + jax.tree_util.keystr(path)] = np.asarray(leaf)
    return out


__all__ = ["ACTIVATIONS", "ResidualSbxSAC", "SbxSAC", "actor_output_layers", "init_residual_sbx_actor",
           "parameter_arrays"]
