"""Residual RL that starts *at* the prior controller (SPEC §7).

The residual env (``prior=<name>``) applies ``clip(prior + residual_scale · limit · a)``,
so action 0 reproduces the prior exactly. A fresh SB3 policy does not output 0:
SAC's ``mu`` layer gives means of a few tenths and a log-std near 0 (std 1),
and its warm-up samples ``learning_starts`` uniform random actions; on the
prototype that started worse than the prior and cost 20–25k steps. What worked
(SPEC §7 "Residual initialisation that worked"):

* the actor's mean output layer zeroed (weights and bias): the deterministic
  action is exactly 0 (SAC: ``tanh(0) = 0``; PPO: mean 0), i.e. the prior;
* a small exploration noise: SAC log-std layer bias −3 (weights zeroed, so
  std = e^-3 ≈ 0.05 everywhere), PPO ``log_std`` = ``log_std_init``;
* SAC warm-up actions sampled from this near-zero policy instead of uniformly
  (:class:`ResidualSAC`).

The same holds for SBX's SAC (JAX; :mod:`agents.sbx_agents`), whose actor has
the same two output layers.

Only the last layers change: the hidden layers keep their random init, so
the gradients of the zeroed layers are non-zero and learning proceeds.
"""

from __future__ import annotations

import sys

import numpy as np
import torch as th
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.noise import ActionNoise

#: SAC log-std bias when the config gives no ``policy_kwargs.log_std_init`` (SPEC §7).
SAC_LOG_STD_BIAS = -3.0
#: PPO ``log_std`` when the config gives no ``policy_kwargs.log_std_init``: std ≈ 0.14.
PPO_LOG_STD = -2.0


class PolicySampledWarmUp:
    """Mixin for an SB3 (or SBX) off-policy algorithm: the warm-up samples the policy.

    SB3 samples uniformly in the action space before ``learning_starts``
    (:meth:`OffPolicyAlgorithm._sample_action`); for a residual agent that is
    up to ``residual_scale · limit`` of random torque. Here the warm-up fills
    the replay buffer with the initial, near-zero stochastic policy instead
    (SPEC §7); gradient steps still start after ``learning_starts``.
    """

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        # learning_starts=0 makes the parent take its "sample the policy" branch.
        return super()._sample_action(0, action_noise, n_envs)


class ResidualSAC(PolicySampledWarmUp, SAC):
    """SAC whose warm-up (``num_timesteps < learning_starts``) samples the policy
    (:class:`PolicySampledWarmUp`). Saved models load with ``ResidualSAC.load`` (or ``SAC.load``)."""


def init_residual_policy(model: BaseAlgorithm, log_std: float | None = None) -> None:
    """Make ``model``'s policy output the prior: mean layer zeroed, small noise.

    ``log_std``: SAC log-std bias (default ``policy_kwargs.log_std_init`` if
    given, else :data:`SAC_LOG_STD_BIAS`); PPO ``log_std`` value (default the
    policy's ``log_std_init``, which the config sets). In place, before any
    gradient step (optimiser state is untouched).
    """
    if _is_sbx(model):  # JAX parameters: agents.sbx_agents
        from agents.sbx_agents import init_residual_sbx_actor  # noqa: PLC0415

        init_residual_sbx_actor(model, log_std)
        return
    with th.no_grad():
        if isinstance(model, SAC):
            _init_sac_actor(model, log_std)
        elif isinstance(model, PPO):
            _init_ppo_policy(model, log_std)
        else:
            raise ValueError(f"residual initialisation supports SAC and PPO, not {type(model).__name__}")


def _is_sbx(model: BaseAlgorithm) -> bool:
    """Whether ``model`` is an SBX (JAX) algorithm; without ``sbx`` imported it cannot be one."""
    sbx_common = sys.modules.get("sbx.common.off_policy_algorithm")
    return sbx_common is not None and isinstance(model, sbx_common.OffPolicyAlgorithmJax)


def _init_sac_actor(model: SAC, log_std: float | None) -> None:
    actor = model.policy.actor
    mu = actor.mu[0] if isinstance(actor.mu, th.nn.Sequential) else actor.mu  # gSDE + clip_mean wraps it
    mu.weight.zero_()
    mu.bias.zero_()
    if actor.use_sde:  # gSDE: log_std is a parameter matrix set from log_std_init by SB3
        return
    bias = log_std if log_std is not None else model.policy_kwargs.get("log_std_init", SAC_LOG_STD_BIAS)
    actor.log_std.weight.zero_()
    actor.log_std.bias.fill_(float(bias))


def _init_ppo_policy(model: PPO, log_std: float | None) -> None:
    policy = model.policy
    policy.action_net.weight.zero_()
    policy.action_net.bias.zero_()
    value = log_std if log_std is not None else model.policy_kwargs.get("log_std_init", PPO_LOG_STD)
    policy.log_std.fill_(float(value))


def initial_log_std(model: BaseAlgorithm) -> float:
    """The policy's current log-std for a zero latent (a check for tests and logs)."""
    if _is_sbx(model):
        from agents.sbx_agents import actor_output_layers  # noqa: PLC0415

        return float(np.mean(actor_output_layers(model)[1]["bias"]))
    with th.no_grad():
        if isinstance(model, SAC):
            actor = model.policy.actor
            return float(actor.log_std.bias.mean()) if not actor.use_sde else float(actor.log_std.mean())
        return float(model.policy.log_std.mean())


__all__ = ["PPO_LOG_STD", "SAC_LOG_STD_BIAS", "PolicySampledWarmUp", "ResidualSAC", "init_residual_policy",
           "initial_log_std"]
