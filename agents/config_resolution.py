"""Resolve a training run's :class:`~agents.run_config.RunConfig` from a zoo entry and :class:`RunOptions`.

Order (rl-baselines3-zoo's, ``rl_zoo3/exp_manager.py``): the zoo entry for
the env ID (:func:`agents.zoo_config.read_entry`), then ``--set`` overrides,
then the harness-only keys (``n_timesteps``, ``n_envs``, ``env_kwargs``,
``normalize``, ``eval_scenario``; schema :class:`~agents.run_config.HarnessKeys`,
which holds their defaults) are popped; the rest must be constructor
arguments. ``env_kwargs`` of our envs are validated like ``gym.make``
arguments before anything is built. Nothing is built or written here.

Scenarios and domain randomisation: ``env_kwargs.scenario`` (a scenario or
suite name, or a list of them; ``--scenario`` sets it) goes to every training
env, which then draws one member per reset
(:class:`constrained_envs.env.ConstrainedArmEnv`). The training *evaluation*
env (``EvalCallback``, ``eval/evaluations.npz``) runs the nominal env unless
``eval_scenario`` is given (``--eval-scenario``): its learning curve then
measures the same nominal task with and without randomisation and stays a
deterministic single-episode evaluation (:meth:`RunConfig.eval_env_kwargs`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import constrained_envs
from agents.factory import (
    RESERVED_KEYS,
    RESIDUAL_ALGOS,
    SBX_ALGOS,
    algo_class,
    check_env_id,
    check_hyperparameters,
    check_normalize,
)
from agents.residual import PPO_LOG_STD, SAC_LOG_STD_BIAS
from agents.run_config import HarnessKeys, RunConfig, env_name
from agents.run_options import CHECKPOINT_FREQ_CAP, EVAL_FREQ_CAP, RunOptions
from agents.sb3_introspection import constructor_defaults, library_versions, rollout_size, round_up
from agents.zoo_config import apply_overrides, default_config_path, read_entry, split_entry
from constrained_envs.env_options import check_env_kwargs
from constrained_envs.schema import validate


def check_scenario_value(what: str, value: Any) -> None:
    """``ValueError`` naming ``what`` and the known names if the env would reject ``value`` as ``scenario=``."""
    from constrained_envs.scenarios import load_scenarios

    try:
        load_scenarios(value)
    except ValueError as exc:
        raise ValueError(f"{what}: {exc}") from None


def _scenario_value(names: Sequence[str]) -> str | list[str]:
    names = [str(n) for n in names]
    if not names:
        raise ValueError("--scenario needs at least one scenario or suite name")
    return names[0] if len(names) == 1 else names


def _scenarios(harness: HarnessKeys, options: RunOptions) -> tuple[dict[str, Any], Any]:
    """(training ``env_kwargs`` with the scenario, the evaluation env's scenario), both checked."""
    env_kwargs = dict(harness.env_kwargs)
    if options.scenario is not None:
        if "scenario" in env_kwargs:
            raise ValueError(f"give --scenario or env_kwargs.scenario ({env_kwargs['scenario']!r}), not both")
        env_kwargs["scenario"] = _scenario_value(options.scenario)
    if "scenario" in env_kwargs:
        check_scenario_value("env_kwargs.scenario", env_kwargs["scenario"])
    evaluation = harness.eval_scenario
    if options.eval_scenario is not None:
        if evaluation is not None:
            raise ValueError(f"give --eval-scenario or eval_scenario ({evaluation!r}), not both")
        evaluation = _scenario_value(options.eval_scenario)
    if evaluation is not None:
        check_scenario_value("eval_scenario", evaluation)
    return env_kwargs, evaluation


def _check_prior(algo: str, env_kwargs: Mapping[str, Any]) -> None:
    prior = env_kwargs.get("prior")
    if not isinstance(prior, str) or not prior:
        raise ValueError(f"{algo} needs env_kwargs.prior (a controller name), got {prior!r}")
    import baselines  # noqa: PLC0415  (lazy: only residual runs need the controllers)

    names = baselines.controller_names()
    if prior not in names:
        raise ValueError(f"unknown prior controller {prior!r}; known: {names}")


def _hyperparameters(algo: str, hyper: dict[str, Any], env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The constructor arguments, checked; a residual agent's policy starts at its prior's spread."""
    if algo in RESIDUAL_ALGOS:
        _check_prior(algo, env_kwargs)
        default_log_std = SAC_LOG_STD_BIAS if "sac" in algo else PPO_LOG_STD
        hyper["policy_kwargs"] = {"log_std_init": default_log_std, **(hyper.get("policy_kwargs") or {})}
    elif env_kwargs.get("prior") is not None:
        _check_prior(algo, env_kwargs)
    check_hyperparameters(algo, hyper)
    return hyper


def resolve_config(algo: str, env_id: str, options: RunOptions | None = None) -> RunConfig:
    """Validate everything and return the run's :class:`RunConfig` (``options=None``: ``RunOptions()``)."""
    options = RunOptions() if options is None else options
    cls = algo_class(algo)
    check_env_id(env_id)
    path = Path(options.config) if options.config is not None else default_config_path(algo)
    overrides = list(options.overrides)
    harness_keys, hyper = split_entry(apply_overrides(read_entry(path, env_id), overrides))
    harness = validate(HarnessKeys, harness_keys, f"{path} [{env_id}]")
    env_kwargs, eval_scenario = _scenarios(harness, options)
    hyper = _hyperparameters(algo, hyper, env_kwargs)
    if env_id in constrained_envs.ENV_IDS:  # our envs: env_kwargs are gym.make arguments
        check_env_kwargs(env_name(env_id), env_kwargs)
    normalize = check_normalize(harness.normalize)
    n_envs = harness.n_envs if options.n_envs is None else \
        validate(HarnessKeys, {"n_envs": options.n_envs}, "resolve_config").n_envs
    total = options.n_timesteps if options.n_timesteps is not None else harness.n_timesteps
    if total is None:
        raise ValueError(f"no n_timesteps in the {env_id!r} entry of {path} and no --timesteps")
    total = validate(HarnessKeys, {"n_timesteps": total}, "resolve_config").n_timesteps
    total = round_up(total, rollout_size(cls, hyper, n_envs))
    return RunConfig.from_dict(dict(
        algo=algo, env_id=env_id, seed=options.seed, n_timesteps=total, env_kwargs=env_kwargs, n_envs=n_envs,
        normalize=normalize, hyperparameters=hyper,
        eval_freq=options.eval_freq if options.eval_freq is not None else min(EVAL_FREQ_CAP, total),
        n_eval_episodes=options.n_eval_episodes,
        checkpoint_freq=options.checkpoint_freq if options.checkpoint_freq is not None
        else min(CHECKPOINT_FREQ_CAP, total),
        torch_threads=options.torch_threads, vec_env=options.vec_env, eval_scenario=eval_scenario,
        config_file=str(path), overrides=overrides, sb3_defaults=constructor_defaults(cls, hyper, RESERVED_KEYS),
        versions=library_versions(jax=algo in SBX_ALGOS),
    ))


__all__ = ["CHECKPOINT_FREQ_CAP", "EVAL_FREQ_CAP", "RunOptions", "check_scenario_value", "resolve_config"]
