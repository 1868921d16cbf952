"""Run directories: config resolution, layout, and loading a trained agent for evaluation.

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
pickles. Evaluate or resume only run directories you made or trust. What this
module reads besides the model is plain data: YAML with ``yaml.safe_load`` and
the normalisation statistics with ``numpy.load(allow_pickle=False)`` (a
``vecnormalize.pkl`` of older runs is never opened:
:func:`agents.normalization.convert_trusted_pickle` converts your own).

Config resolution follows rl-baselines3-zoo (``rl_zoo3/exp_manager.py``
``read_hyperparameters``): the file's entry for the env ID, else its
``default`` entry (no merging: entries share blocks through YAML anchors),
then ``--set`` overrides, then the harness-only keys (``n_timesteps``,
``n_envs``, ``env_kwargs``, ``normalize``, ``eval_scenario``; schema
:class:`HarnessKeys`, which holds their defaults) are popped; the rest must be
constructor arguments. The packaged files are ``configs/agents/<algo>.yaml``
(read with :mod:`constrained_envs.config_files`); ``env_kwargs`` of our envs
are validated like ``gym.make`` arguments before anything is built, and the
resolved :class:`RunConfig` is a schema whose every field is required.

Scenarios and domain randomisation: ``env_kwargs.scenario`` (a scenario or
suite name, or a list of them; ``scripts/train.py --scenario`` sets it) goes to
every training env, which then draws one member per reset
(:class:`constrained_envs.env.ConstrainedArmEnv`). The training *evaluation*
env (``EvalCallback``, ``eval/evaluations.npz``) runs the nominal env unless
``eval_scenario`` is given (``--eval-scenario``): its learning curve then
measures the same nominal task with and without randomisation and stays a
deterministic single-episode evaluation. ``make_eval_env`` (used by
``scripts/evaluate.py``) keeps ``env_kwargs``, scenario included, unless
overridden (the evaluation harness always overrides it with the job's scenario).
"""

from __future__ import annotations

import copy
import inspect
import math
import re
import shlex
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import gymnasium as gym
import numpy as np
import yaml
from pydantic import PlainValidator
from pydantic_core import PydanticCustomError
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

import constrained_envs
from agents.factory import (
    RESERVED_KEYS,
    RESIDUAL_ALGOS,
    algo_class,
    check_env_id,
    check_hyperparameters,
    check_normalize,
    make_env,
)
from agents.normalization import NormalizationStats, load_normalization
from agents.residual import PPO_LOG_STD, SAC_LOG_STD_BIAS
from constrained_envs.config_files import packaged_dir, read_yaml
from constrained_envs.env_options import check_env_kwargs
from constrained_envs.schema import StrictModel, choice, integer, name, validate

#: The packaged ``configs/agents/`` folder (rl-baselines3-zoo hyperparameter files).
CONFIG_DIR = packaged_dir("agents")
CONFIG_FILE, MODEL_FILE, VECNORMALIZE_FILE = "config.yaml", "model.zip", "vecnormalize.npz"
#: The pickled statistics of runs made before the ``.npz`` (never loaded).
LEGACY_VECNORMALIZE_FILE = "vecnormalize.pkl"
COMMAND_FILE, SUMMARY_FILE = "command.txt", "summary.yaml"
CHECKPOINT_DIR, EVAL_DIR, TENSORBOARD_DIR = "checkpoints", "eval", "tensorboard"
#: Keys of a zoo entry the harness uses itself (popped before the constructor).
HARNESS_KEYS = ("n_timesteps", "n_envs", "env_kwargs", "normalize", "eval_scenario")
#: Zoo keys this harness does not implement (an error, never silently ignored).
UNSUPPORTED_ZOO_KEYS = ("frame_stack", "env_wrapper", "vec_env_wrapper", "callback", "monitor_kwargs",
                        "noise_type", "noise_std")
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _check_mapping(value: Any) -> dict[str, Any]:
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise PydanticCustomError("config", "must be {allowed}, got {got}",
                                  {"allowed": "a mapping with string keys", "got": repr(value)[:80]})
    return dict(value)


def _check_scenario_names(value: Any) -> str | list[str] | None:
    if value is None or (isinstance(value, str) and value):
        return value
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, str) and v for v in value):
        return list(value)
    raise PydanticCustomError("config", "must be {allowed}, got {got}",
                              {"allowed": "a scenario or suite name, a list of them, or null", "got": repr(value)})


def _check_normalize(value: Any) -> Any:
    if isinstance(value, bool) or value is None:
        return value
    return _check_mapping(value)


#: A mapping with string keys (contents checked by its consumer).
Mapping_ = Annotated[dict[str, Any], PlainValidator(_check_mapping)]
#: Scenario or suite names: one, a list, or ``None``.
ScenarioNames = Annotated[Any, PlainValidator(_check_scenario_names)]
#: Steps, seeds and counts (rl-baselines3-zoo writes totals as ``!!float 1e6``).
Count = integer(1, 10**12, integral_floats=True)


class HarnessKeys(StrictModel):
    """The harness-only keys of a zoo entry (popped before the SB3 constructor), with their defaults."""

    n_timesteps: integer(1, 10**12, integral_floats=True) | None = None
    n_envs: integer(1, 1024) = 1
    env_kwargs: Annotated[dict[str, Any], PlainValidator(lambda v: {} if v is None else _check_mapping(v))] = {}
    normalize: Annotated[Any, PlainValidator(_check_normalize)] = False
    eval_scenario: ScenarioNames = None


class RunConfig(StrictModel):
    """Everything a run needs, as written to ``config.yaml``; every field is required.

    ``hyperparameters`` are the SB3 constructor arguments as configured
    (YAML values: schedules as ``lin_<x>`` strings); ``sb3_defaults`` records
    the remaining constructor defaults of the SB3 version used (informational).
    Frequencies are in total env steps. ``eval_scenario`` is the training
    evaluation env's ``scenario`` (``None``: nominal, whatever
    ``env_kwargs.scenario`` holds).
    """

    algo: name("an algorithm name")
    env_id: name("a Gymnasium env ID")
    seed: integer(0, 2**32 - 1)
    n_timesteps: Count
    env_kwargs: Mapping_
    n_envs: integer(1, 1024)
    normalize: Mapping_ | None
    hyperparameters: Mapping_
    eval_freq: Count
    n_eval_episodes: Count
    checkpoint_freq: Count
    torch_threads: integer(1, 1024)
    vec_env: choice("dummy", "subproc")
    config_file: name("a path") | None
    overrides: Annotated[list[str], PlainValidator(lambda v: _check_overrides(v))]
    sb3_defaults: Mapping_
    versions: Mapping_
    eval_scenario: ScenarioNames

    def to_dict(self) -> dict[str, Any]:
        return self.model_dump()

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunConfig:
        """Inverse of :meth:`to_dict`; unknown, missing or invalid keys are a ``ValueError`` naming them."""
        if not isinstance(data, Mapping):
            raise ValueError(f"a run config must be a mapping, got {type(data).__name__}")
        return validate(cls, dict(data), "RunConfig")

    @property
    def env_name(self) -> str:
        return env_name(self.env_id)


def _check_overrides(value: Any) -> list[str]:
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
        raise PydanticCustomError("config", "must be {allowed}, got {got}",
                                  {"allowed": "a list of key=value strings", "got": repr(value)[:80]})
    return list(value)


@dataclass
class LoadedAgent:
    """A trained agent and what is needed to rebuild its env (see :func:`make_eval_env`).

    ``policy`` is the SB3 model (``predict(obs, state, episode_start,
    deterministic)``); ``vecnormalize`` holds the training-time normalisation
    statistics, frozen (:class:`agents.normalization.NormalizationStats`:
    ``normalize_obs(obs)``, or ``wrap(venv, training=False)`` for a VecEnv of
    your own), or ``None``.
    """

    policy: BaseAlgorithm
    env_id: str
    env_kwargs: dict[str, Any]
    vecnormalize: NormalizationStats | None
    algo: str
    seed: int
    config: RunConfig | None = None
    run_dir: Path | None = None


# --- config resolution -----------------------------------------------------------------------
def default_config_path(algo: str) -> Path:
    """The packaged ``configs/agents/<algo>.yaml``."""
    return Path(str(CONFIG_DIR / f"{algo}.yaml"))


def env_name(env_id: str) -> str:
    """``constrained_envs/WallPolish-v0`` -> ``WallPolish``."""
    return re.sub(r"-v\d+$", "", env_id.rsplit("/", 1)[-1])


def default_run_dir(algo: str, env_id: str, seed: int, root: str | Path = "runs") -> Path:
    return Path(root) / algo / f"{env_name(env_id)}_{seed}"


def _read_yaml(path: Path, missing: str) -> Any:
    """The YAML content of ``path``; ``ValueError(missing)`` if absent, else :func:`read_yaml`'s errors."""
    if not path.is_file():
        raise ValueError(missing)
    return read_yaml(path)


def read_entry(path: str | Path, env_id: str) -> dict[str, Any]:
    """The zoo entry for ``env_id`` in ``path``, else its ``default`` entry (a copy)."""
    path = Path(path)
    table = _read_yaml(path, f"config file {path} not found")
    if not isinstance(table, Mapping):
        raise ValueError(f"config file {path} must map env IDs (or 'default') to hyperparameters")
    key = env_id if env_id in table else "default"
    if key not in table:
        raise ValueError(f"no entry for {env_id!r} and no 'default' entry in {path}")
    entry = table[key]
    if not isinstance(entry, Mapping):
        raise ValueError(f"entry {key!r} of {path} must be a mapping, got {entry!r}")
    return copy.deepcopy(dict(entry))


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b=[1, 2]"`` -> ``(["a", "b"], [1, 2])``; the value is YAML (``yaml.safe_load``, never eval).

    PyYAML reads ``1e-3`` as a string (YAML 1.1 floats need a dot), so a bare
    number in that form becomes a float.
    """
    key, sep, raw = text.partition("=")
    path = key.strip().split(".")
    if not sep or not all(path):
        raise ValueError(f"override {text!r} must be key=value (dotted keys for nesting)")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        raise ValueError(f"override {text!r}: value is not valid YAML ({exc})") from None
    if isinstance(value, str) and _NUMBER.match(value.strip()):
        value = float(value)
    return path, value


def apply_overrides(entry: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Set each ``key.sub=value`` in ``entry`` (in place; intermediate mappings are created)."""
    for text in overrides:
        path, value = parse_override(text)
        node = entry
        for i, part in enumerate(path[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ValueError(f"override {text!r}: {'.'.join(path[:i + 1])} is {child!r}, not a mapping")
            node = child
        node[path[-1]] = value
    return entry


def resolve_config(
    algo: str,
    env_id: str,
    *,
    config: str | Path | None = None,
    overrides: Iterable[str] = (),
    seed: int = 0,
    n_timesteps: int | None = None,
    n_envs: int | None = None,
    eval_freq: int | None = None,
    n_eval_episodes: int = 1,
    checkpoint_freq: int | None = None,
    torch_threads: int = 1,
    vec_env: str = "dummy",
    scenario: Iterable[str] | None = None,
    eval_scenario: Iterable[str] | None = None,
) -> RunConfig:
    """Validate everything and return the run's :class:`RunConfig` (nothing is built or written).

    ``scenario`` (names) sets ``env_kwargs.scenario`` (one name as a string, several as a list);
    giving it and ``env_kwargs.scenario`` (config or ``--set``) is a ``ValueError``. ``eval_scenario``
    likewise sets the config's ``eval_scenario``."""
    cls = algo_class(algo)
    check_env_id(env_id)
    path = Path(config) if config is not None else default_config_path(algo)
    overrides = list(overrides)
    entry = apply_overrides(read_entry(path, env_id), overrides)
    unsupported = sorted(set(entry) & set(UNSUPPORTED_ZOO_KEYS))
    if unsupported:
        raise ValueError(f"zoo key(s) {unsupported} are not supported by scripts/train.py")
    harness = validate(HarnessKeys, {k: entry.pop(k) for k in HARNESS_KEYS if k in entry}, f"{path} [{env_id}]")
    env_kwargs = dict(harness.env_kwargs)
    if scenario is not None:
        if "scenario" in env_kwargs:
            raise ValueError(f"give --scenario or env_kwargs.scenario ({env_kwargs['scenario']!r}), not both")
        env_kwargs["scenario"] = _scenario_value(scenario)
    if "scenario" in env_kwargs:
        check_scenario_value("env_kwargs.scenario", env_kwargs["scenario"])
    evaluation_scenario = harness.eval_scenario
    if eval_scenario is not None:
        if evaluation_scenario is not None:
            raise ValueError(f"give --eval-scenario or eval_scenario ({evaluation_scenario!r}), not both")
        evaluation_scenario = _scenario_value(eval_scenario)
    if evaluation_scenario is not None:
        check_scenario_value("eval_scenario", evaluation_scenario)
    hyper = entry
    if algo in RESIDUAL_ALGOS:
        _check_prior(algo, env_kwargs)
        default_log_std = SAC_LOG_STD_BIAS if "sac" in algo else PPO_LOG_STD
        hyper["policy_kwargs"] = {"log_std_init": default_log_std, **(hyper.get("policy_kwargs") or {})}
    elif env_kwargs.get("prior") is not None:
        _check_prior(algo, env_kwargs)
    check_hyperparameters(algo, hyper)
    if env_id in constrained_envs.ENV_IDS:  # our envs: env_kwargs are gym.make arguments
        check_env_kwargs(env_name(env_id), env_kwargs)
    normalize = check_normalize(harness.normalize)
    n_envs = validate(HarnessKeys, {"n_envs": n_envs}, "resolve_config").n_envs if n_envs is not None \
        else harness.n_envs
    total = n_timesteps if n_timesteps is not None else harness.n_timesteps
    if total is None:
        raise ValueError(f"no n_timesteps in the {env_id!r} entry of {path} and no --timesteps")
    total = validate(HarnessKeys, {"n_timesteps": total}, "resolve_config").n_timesteps
    total = _round_up(total, _rollout_size(cls, hyper, n_envs))
    return RunConfig.from_dict(dict(
        algo=algo, env_id=env_id, seed=seed, n_timesteps=total, env_kwargs=env_kwargs, n_envs=n_envs,
        normalize=normalize, hyperparameters=hyper,
        eval_freq=eval_freq if eval_freq is not None else min(5000, total),
        n_eval_episodes=n_eval_episodes,
        checkpoint_freq=checkpoint_freq if checkpoint_freq is not None else min(10000, total),
        torch_threads=torch_threads, vec_env=vec_env, eval_scenario=evaluation_scenario,
        config_file=str(path), overrides=overrides, sb3_defaults=_sb3_defaults(cls, hyper),
        versions=_versions(),
    ))


def _scenario_value(names: Iterable[str]) -> str | list[str]:
    names = [str(n) for n in names]
    if not names:
        raise ValueError("--scenario needs at least one scenario or suite name")
    return names[0] if len(names) == 1 else names


def check_scenario_value(what: str, value: Any) -> None:
    """``ValueError`` naming ``what`` and the known names if the env would reject ``value`` as ``scenario=``."""
    from constrained_envs.scenarios import load_scenarios

    try:
        load_scenarios(value)
    except ValueError as exc:
        raise ValueError(f"{what}: {exc}") from None


def eval_env_kwargs(config: RunConfig) -> dict[str, Any]:
    """The training evaluation env's kwargs: ``env_kwargs`` with ``scenario`` = ``eval_scenario``
    (removed, i.e. nominal, when that is ``None``)."""
    kwargs = {k: v for k, v in config.env_kwargs.items() if k != "scenario"}
    if config.eval_scenario is not None:
        kwargs["scenario"] = config.eval_scenario
    return kwargs


def _check_prior(algo: str, env_kwargs: Mapping[str, Any]) -> None:
    prior = env_kwargs.get("prior")
    if not isinstance(prior, str) or not prior:
        raise ValueError(f"{algo} needs env_kwargs.prior (a controller name), got {prior!r}")
    import baselines  # noqa: PLC0415  (lazy: only residual runs need the controllers)

    names = baselines.controller_names()
    if prior not in names:
        raise ValueError(f"unknown prior controller {prior!r}; known: {names}")


def _rollout_size(cls: type[BaseAlgorithm], hyper: Mapping[str, Any], n_envs: int) -> int:
    """Env steps per collect/train cycle: totals are rounded up to it so that resume is exact."""
    defaults = {p.name: p.default for p in inspect.signature(cls.__init__).parameters.values()}
    if issubclass(cls, OnPolicyAlgorithm):
        return int(hyper.get("n_steps", defaults["n_steps"])) * n_envs
    freq = hyper.get("train_freq", defaults.get("train_freq", 1))
    return int(freq) * n_envs if isinstance(freq, int) else n_envs


def _round_up(n: int, chunk: int) -> int:
    rounded = int(math.ceil(n / chunk) * chunk)
    if rounded != n:
        print(f"note: n_timesteps {n} rounded up to {rounded} (a multiple of the rollout size {chunk})",
              file=sys.stderr)
    return rounded


def _sb3_defaults(cls: type[BaseAlgorithm], hyper: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for p in inspect.signature(cls.__init__).parameters.values():
        if p.name in hyper or p.name in RESERVED_KEYS or p.default is inspect.Parameter.empty:
            continue
        if p.default is None or isinstance(p.default, (bool, int, float, str)):
            out[p.name] = p.default
    if "device" in out:
        out["device"] = "cpu"  # what make_model passes
    return out


def _versions() -> dict[str, str]:
    import stable_baselines3  # noqa: PLC0415
    import torch  # noqa: PLC0415

    return {"python": sys.version.split()[0], "stable_baselines3": str(stable_baselines3.__version__),
            "torch": str(torch.__version__), "gymnasium": str(gym.__version__), "numpy": str(np.__version__)}


# --- run directory files ---------------------------------------------------------------------------
def config_yaml(config: RunConfig) -> str:
    """``config.yaml`` text (raises ``ValueError`` if a value is not plain YAML)."""
    try:
        return yaml.safe_dump(config.to_dict(), sort_keys=False, default_flow_style=None)
    except yaml.YAMLError as exc:
        raise ValueError(f"the run config is not plain YAML: {exc}") from None


def write_config(run_dir: str | Path, config: RunConfig) -> Path:
    path = Path(run_dir) / CONFIG_FILE
    path.write_text(config_yaml(config))
    return path


def load_config(run_dir: str | Path) -> RunConfig:
    """The :class:`RunConfig` of ``run_dir`` (``ValueError`` with the reason if missing or invalid)."""
    path = Path(run_dir) / CONFIG_FILE
    data = _read_yaml(path, f"{run_dir} is not a run directory: no {CONFIG_FILE}")
    try:
        config = RunConfig.from_dict(data)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    algo_class(config.algo)
    return config


def append_command(run_dir: str | Path, argv: Iterable[str]) -> None:
    with open(Path(run_dir) / COMMAND_FILE, "a") as f:
        f.write(" ".join(shlex.quote(a) for a in argv) + "\n")


# --- loading for evaluation --------------------------------------------------------------------
def load_agent(run_dir: str | Path) -> LoadedAgent:
    """Load the final model of a run directory with its env settings and normalisation.

    A missing or incompatible run dir (no config, unknown algo or env, no
    ``model.zip``, missing or damaged ``vecnormalize.npz``, observation sizes
    that do not match) is a ``ValueError`` naming the reason. ``model.zip`` is
    loaded with SB3 (see the module docstring: run directories are code).
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"run directory {run_dir} does not exist")
    config = load_config(run_dir)
    check_env_id(config.env_id)
    model_path = run_dir / MODEL_FILE
    if not model_path.is_file():
        hint = " (training incomplete: continue it with scripts/train.py --resume)" \
            if (run_dir / CHECKPOINT_DIR).is_dir() else ""
        raise ValueError(f"{run_dir} has no {MODEL_FILE}{hint}")
    try:
        model = algo_class(config.algo).load(model_path, device="cpu")
    except Exception as exc:  # a corrupt or foreign zip: report why, as the API promises
        raise ValueError(f"cannot load {model_path} as {config.algo}: {exc}") from exc
    vecnormalize = _load_vecnormalize(run_dir, config)
    shape = model.observation_space.shape
    if vecnormalize is not None and vecnormalize.norm_obs and vecnormalize.obs_rms_mean.shape != shape:
        raise ValueError(f"{VECNORMALIZE_FILE} has observation shape {vecnormalize.obs_rms_mean.shape}, "
                         f"the model {shape}")
    return LoadedAgent(policy=model, env_id=config.env_id, env_kwargs=dict(config.env_kwargs),
                       vecnormalize=vecnormalize, algo=config.algo, seed=config.seed, config=config,
                       run_dir=run_dir)


def _load_vecnormalize(run_dir: Path, config: RunConfig) -> NormalizationStats | None:
    """The run's normalisation statistics (``.npz``, no pickle), or ``None`` without ``normalize``."""
    if config.normalize is None:
        return None
    path = run_dir / VECNORMALIZE_FILE
    if not path.is_file():
        legacy = (f"; its {LEGACY_VECNORMALIZE_FILE} is a pickle and is not loaded (it can run code): if you "
                  "made it, convert it with agents.normalization.convert_trusted_pickle") \
            if (run_dir / LEGACY_VECNORMALIZE_FILE).exists() else ""
        raise ValueError(f"{run_dir}: the config normalises observations but {VECNORMALIZE_FILE} is missing{legacy}")
    return load_normalization(path)


class NormalizeObservationFrom(gym.ObservationWrapper):
    """Normalise observations with frozen statistics (exactly ``VecNormalize.normalize_obs``)."""

    def __init__(self, env: gym.Env, vecnormalize: NormalizationStats) -> None:
        super().__init__(env)
        self.vecnormalize = vecnormalize
        clip = float(vecnormalize.clip_obs)
        self.observation_space = gym.spaces.Box(-clip, clip, env.observation_space.shape, np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return self.vecnormalize.normalize_obs(observation)


def make_eval_env(loaded: LoadedAgent, **overrides: Any) -> gym.Env:
    """The agent's env (same ``env_kwargs``, prior included) updated by ``overrides``, as a ``gymnasium.Env``.

    Observations are normalised exactly as in training when the run used
    ``VecNormalize`` (frozen statistics); rewards and ``info`` are the env's
    own. ``overrides`` are env keyword arguments (task fields such as
    ``duration``, ``model_error``, ``contact``; ``record_trace``, …); the time
    limit follows the env's duration. Observation sizes that no longer match
    the policy (e.g. ``prior=None`` for a residual agent) are a ``ValueError``.
    """
    kwargs = {**loaded.env_kwargs, **overrides}
    env = make_env(loaded.env_id, **kwargs)
    shape = loaded.policy.observation_space.shape
    if env.observation_space.shape != shape:
        env.close()
        raise ValueError(f"env observation shape {env.observation_space.shape} (kwargs {kwargs}) does not "
                         f"match the policy's {shape}")
    if loaded.vecnormalize is not None and loaded.vecnormalize.norm_obs:
        env = NormalizeObservationFrom(env, loaded.vecnormalize)  # shared: the statistics are frozen
    return env


__all__ = [
    "LoadedAgent",
    "NormalizeObservationFrom",
    "RunConfig",
    "apply_overrides",
    "config_yaml",
    "default_config_path",
    "default_run_dir",
    "check_scenario_value",
    "env_name",
    "eval_env_kwargs",
    "load_agent",
    "load_config",
    "make_eval_env",
    "parse_override",
    "read_entry",
    "resolve_config",
    "write_config",
]
