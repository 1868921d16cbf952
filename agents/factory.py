"""Build SB3 and SBX agents and their (vectorised, optionally normalised) envs by algorithm name.

Algorithms: ``sac``, ``ppo`` (plain SB3 on the pure-RL env), ``residual_sac``,
``residual_ppo`` (the env with ``prior=<controller>``, the policy initialised
to output the prior: :mod:`agents.residual`), and ``sbx_sac``,
``residual_sbx_sac``: the same SAC through SBX (JAX, :mod:`agents.sbx_agents`),
several times faster per gradient step here. Hyperparameter keys are checked
against the constructor and policy signatures of the algorithm's class, so a
typo is a ``ValueError`` naming it, before any env or file is made.

Training envs are built with ``info="lean"`` (our envs: ``info`` holds only
what learners read, so the ``VecEnv``'s per-step deep copy of the infos is
cheap; :class:`~constrained_envs.env.ConstrainedArmEnv`), evaluation envs
with the full ``info``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import torch as th
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

import constrained_envs  # noqa: F401  (registers the env IDs)
from agents.residual import ResidualSAC, init_residual_policy
from agents.resume_state import EpisodeReplay
from agents.sb3_introspection import parameter_names
from agents.threads import set_jax_threads, set_torch_threads

#: Algorithm name -> its class; an SBX one as ``"module:name"``, imported on first use (JAX loads in ~5 s).
ALGOS: dict[str, type[BaseAlgorithm] | str] = {
    "sac": SAC,
    "ppo": PPO,
    "residual_sac": ResidualSAC,
    "residual_ppo": PPO,
    "sbx_sac": "agents.sbx_agents:SbxSAC",
    "residual_sbx_sac": "agents.sbx_agents:ResidualSbxSAC",
}
RESIDUAL_ALGOS = frozenset({"residual_sac", "residual_ppo", "residual_sbx_sac"})
#: The algorithms that run on JAX (SBX).
SBX_ALGOS = frozenset({"sbx_sac", "residual_sbx_sac"})
#: Constructor arguments the harness sets itself (never from a config).
RESERVED_KEYS = frozenset({"env", "seed", "tensorboard_log", "verbose", "_init_setup_model"})
#: Constructor arguments whose value may be a schedule string ``lin_<initial value>`` (zoo convention).
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
#: ``policy_kwargs.activation_fn`` names (YAML cannot hold a class; zoo would need a Python string).
ACTIVATIONS = {"relu": th.nn.ReLU, "tanh": th.nn.Tanh, "elu": th.nn.ELU, "leaky_relu": th.nn.LeakyReLU,
               "gelu": th.nn.GELU, "silu": th.nn.SiLU}
VEC_ENVS = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv}


def algo_class(algo: str) -> type[BaseAlgorithm]:
    """Class of ``algo`` (the error lists the known names); an SBX class is imported here."""
    try:
        cls = ALGOS[algo]
    except KeyError:
        raise ValueError(f"unknown algorithm {algo!r}; known: {sorted(ALGOS)}") from None
    if isinstance(cls, str):
        import importlib  # noqa: PLC0415

        module, _, name = cls.partition(":")
        cls = getattr(importlib.import_module(module), name)
    return cls


def activations(algo: str) -> dict[str, Any]:
    """``policy_kwargs.activation_fn`` names -> what ``algo``'s policy takes (torch classes; flax functions
    for SBX)."""
    if algo in SBX_ALGOS:
        from agents.sbx_agents import ACTIVATIONS as FLAX_ACTIVATIONS  # noqa: PLC0415

        return FLAX_ACTIVATIONS
    algo_class(algo)
    return ACTIVATIONS


def is_residual(algo: str) -> bool:
    algo_class(algo)
    return algo in RESIDUAL_ALGOS


def check_hyperparameters(algo: str, hyperparameters: Mapping[str, Any]) -> None:
    """Raise ``ValueError`` naming any key the constructor (or its policy) does not take."""
    cls = algo_class(algo)
    allowed = parameter_names(cls.__init__) - {"self"}
    reserved = sorted(set(hyperparameters) & RESERVED_KEYS)
    if reserved:
        raise ValueError(f"hyperparameter(s) {reserved} are set by the harness (--seed, run dir), not by a config")
    unknown = sorted(set(hyperparameters) - allowed)
    if unknown:
        raise ValueError(
            f"unknown hyperparameter(s) {unknown} for {algo} ({cls.__name__}); "
            f"allowed: {sorted(allowed - RESERVED_KEYS)}"
        )
    policy = hyperparameters.get("policy", "MlpPolicy")
    if not isinstance(policy, str) or policy not in cls.policy_aliases:
        raise ValueError(f"policy must be one of {sorted(cls.policy_aliases)} for {algo}, got {policy!r}")
    policy_kwargs = hyperparameters.get("policy_kwargs") or {}
    if not isinstance(policy_kwargs, Mapping):
        raise ValueError(
            f"policy_kwargs must be a mapping (nested YAML), got {type(policy_kwargs).__name__}: {policy_kwargs!r}"
        )
    policy_allowed = parameter_names(cls.policy_aliases[policy].__init__) - {
        "self", "observation_space", "action_space", "lr_schedule"}
    unknown = sorted(set(policy_kwargs) - policy_allowed)
    if unknown:
        raise ValueError(
            f"unknown policy_kwargs key(s) {unknown} for {algo} {policy}; allowed: {sorted(policy_allowed)}"
        )
    act = policy_kwargs.get("activation_fn")
    if act is not None and act not in activations(algo):
        raise ValueError(f"policy_kwargs.activation_fn must be one of {sorted(activations(algo))}, got {act!r}")


def check_normalize(normalize: bool | Mapping[str, Any]) -> dict[str, Any] | None:
    """VecNormalize keyword arguments from a config's ``normalize`` (``False`` -> ``None``)."""
    if normalize is False or normalize is None:
        return None
    if normalize is True:
        return {}
    if not isinstance(normalize, Mapping):
        raise ValueError(f"normalize must be true/false or a mapping of VecNormalize arguments, got {normalize!r}")
    allowed = parameter_names(VecNormalize.__init__) - {"self", "venv", "training"}
    unknown = sorted(set(normalize) - allowed)
    if unknown:
        raise ValueError(f"unknown normalize key(s) {unknown}; allowed: {sorted(allowed)}")
    return dict(normalize)


def is_ours(env_id: str) -> bool:
    """Whether ``env_id`` is one of this package's envs (which take ``info=``)."""
    return env_id in constrained_envs.ENV_IDS or env_id in constrained_envs.PANDA_ENV_IDS


def make_env(env_id: str, **env_kwargs: Any) -> gym.Env:
    """``gym.make(env_id, **env_kwargs)``: our envs end their episodes themselves at the task's
    duration (``env.unwrapped.max_steps``), so no ``TimeLimit`` needs matching."""
    return gym.make(env_id, **env_kwargs)


def check_env_id(env_id: str) -> None:
    """Raise ``ValueError`` if ``env_id`` is not a registered Gymnasium ID."""
    try:
        gym.spec(env_id)
    except gym.error.Error as exc:
        raise ValueError(f"unknown env {env_id!r} ({exc}); ours: {list(constrained_envs.ENV_IDS)}") from None


def make_training_env(
    env_id: str,
    env_kwargs: Mapping[str, Any],
    *,
    n_envs: int = 1,
    seed: int = 0,
    normalize: Mapping[str, Any] | None = None,
    gamma: float = 0.99,
    eval_env: bool = False,
    vec_env: str = "dummy",
    lean_info: bool | None = None,
) -> VecEnv:
    """Monitored ``VecEnv`` of ``n_envs`` copies, in ``VecNormalize`` if ``normalize`` is not ``None``.

    ``eval_env=True`` builds the evaluation twin: ``VecNormalize`` with
    ``training=False, norm_reward=False`` (its statistics are synced from the
    training env by ``EvalCallback``). ``lean_info`` (``None``: the training env
    lean, the evaluation twin full) passes ``info="lean"`` to our envs unless
    ``env_kwargs`` set ``info`` themselves; other env IDs get nothing.
    """
    check_env_id(env_id)
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env must be one of {sorted(VEC_ENVS)}, got {vec_env!r}")
    kwargs = dict(env_kwargs)
    if (not eval_env if lean_info is None else lean_info) and is_ours(env_id):
        kwargs.setdefault("info", "lean")
    # EpisodeReplay records each env's episode so a checkpoint can rebuild it (an exact resume)
    venv = make_vec_env(make_env, n_envs=n_envs, seed=seed, env_kwargs={"env_id": env_id, **kwargs},
                        vec_env_cls=VEC_ENVS[vec_env] if n_envs > 1 else DummyVecEnv, wrapper_class=EpisodeReplay)
    if normalize is None:
        return venv
    nkw = {"gamma": gamma, **normalize}
    if eval_env:
        nkw.update(training=False, norm_reward=False)
    return VecNormalize(venv, **nkw)


def constructor_kwargs(hyperparameters: Mapping[str, Any], algo: str) -> dict[str, Any]:
    """Config values -> SB3 objects: schedules, ``train_freq`` tuple, ``algo``'s activations."""
    kwargs = dict(hyperparameters)
    kwargs.setdefault("policy", "MlpPolicy")
    for key in SCHEDULE_KEYS:
        if key in kwargs:
            kwargs[key] = _schedule(key, kwargs[key])
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    if kwargs.get("policy_kwargs"):
        pk = dict(kwargs["policy_kwargs"])
        if "activation_fn" in pk:
            pk["activation_fn"] = activations(algo)[pk["activation_fn"]]
        kwargs["policy_kwargs"] = pk
    return kwargs


def make_model(
    algo: str,
    env: VecEnv,
    hyperparameters: Mapping[str, Any],
    *,
    seed: int = 0,
    tensorboard_log: str | None = None,
    verbose: int = 0,
    torch_threads: int | None = 1,
    device: str = "cpu",
) -> BaseAlgorithm:
    """A fresh ``algo`` model on ``env``; residual algorithms start at the prior.

    ``torch_threads`` (default 1, SPEC §7: one process per core) is applied
    with ``torch.set_num_threads`` and, for an SBX algorithm, to JAX
    (:func:`agents.threads.set_jax_threads`: 1 thread, or XLA's default);
    ``None`` leaves both alone.
    """
    if torch_threads is not None:
        set_torch_threads(torch_threads)
        if algo in SBX_ALGOS:
            set_jax_threads(torch_threads)  # before SBX's first JAX op
    check_hyperparameters(algo, hyperparameters)
    kwargs = constructor_kwargs(hyperparameters, algo)
    kwargs.setdefault("device", device)
    model = algo_class(algo)(env=env, seed=seed, tensorboard_log=tensorboard_log, verbose=verbose, **kwargs)
    if is_residual(algo):
        init_residual_policy(model)
    return model


def _schedule(key: str, value: Any) -> Any:
    """A float, or ``lin_<x>`` -> linear decay from x to 0 (rl-baselines3-zoo convention)."""
    if isinstance(value, bool):
        raise ValueError(f"{key} must be a number or 'lin_<number>', got {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        kind, _, number = value.partition("_")
        try:
            if kind == "lin" and number:
                return LinearSchedule(float(number), 0.0, 1.0)
            return float(value)
        except ValueError:
            pass
    raise ValueError(f"{key} must be a number or 'lin_<number>', got {value!r}")


__all__ = [
    "ALGOS",
    "RESIDUAL_ALGOS",
    "SBX_ALGOS",
    "activations",
    "algo_class",
    "check_env_id",
    "check_hyperparameters",
    "check_normalize",
    "constructor_kwargs",
    "is_ours",
    "is_residual",
    "make_env",
    "make_model",
    "make_training_env",
]
