"""The run-config schema: what ``config.yaml`` of a run directory holds, every field required.

:class:`RunConfig` is the fully resolved configuration of one training run
(written by :mod:`agents.training`, read back by
:func:`agents.run_dir.load_config`); :class:`HarnessKeys` the keys of a zoo
entry the harness uses itself, with their defaults (they are popped before
the SB3 constructor: :mod:`agents.config_resolution`). Invalid values are a
``ValueError`` naming the field (:func:`constrained_envs.schema.validate`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import PlainValidator
from pydantic_core import PydanticCustomError

from constrained_envs.schema import StrictModel, choice, integer, name, validate


def _error(allowed: str, got: str) -> PydanticCustomError:
    return PydanticCustomError("config", "must be {allowed}, got {got}", {"allowed": allowed, "got": got})


def _check_mapping(value: Any) -> dict[str, Any]:
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise _error("a mapping with string keys", repr(value)[:80])
    return dict(value)


def _check_scenario_names(value: Any) -> str | list[str] | None:
    if value is None or (isinstance(value, str) and value):
        return value
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, str) and v for v in value):
        return list(value)
    raise _error("a scenario or suite name, a list of them, or null", repr(value))


def _check_normalize(value: Any) -> Any:
    if isinstance(value, bool) or value is None:
        return value
    return _check_mapping(value)


def _check_overrides(value: Any) -> list[str]:
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
        raise _error("a list of key=value strings", repr(value)[:80])
    return list(value)


#: A mapping with string keys (contents checked by its consumer).
Mapping_ = Annotated[dict[str, Any], PlainValidator(_check_mapping)]
#: Scenario or suite names: one, a list, or ``None``.
ScenarioNames = Annotated[Any, PlainValidator(_check_scenario_names)]
#: Steps, seeds and counts (rl-baselines3-zoo writes totals as ``!!float 1e6``).
Count = integer(1, 10**12, integral_floats=True)
#: Parallel envs of a run.
EnvCount = integer(1, 1024)


class HarnessKeys(StrictModel):
    """The harness-only keys of a zoo entry (popped before the SB3 constructor), with their defaults."""

    n_timesteps: Count | None = None
    n_envs: EnvCount = 1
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
    n_envs: EnvCount
    normalize: Mapping_ | None
    hyperparameters: Mapping_
    eval_freq: Count
    n_eval_episodes: Count
    checkpoint_freq: Count
    torch_threads: integer(1, 1024)
    vec_env: choice("dummy", "subproc")
    config_file: name("a path") | None
    overrides: Annotated[list[str], PlainValidator(_check_overrides)]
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

    def eval_env_kwargs(self) -> dict[str, Any]:
        """The training evaluation env's kwargs: ``env_kwargs`` with ``scenario`` = ``eval_scenario``
        (removed, i.e. nominal, when that is ``None``)."""
        kwargs = {k: v for k, v in self.env_kwargs.items() if k != "scenario"}
        if self.eval_scenario is not None:
            kwargs["scenario"] = self.eval_scenario
        return kwargs


def env_name(env_id: str) -> str:
    """``constrained_envs/WallPolish-v0`` -> ``WallPolish``."""
    return re.sub(r"-v\d+$", "", env_id.rsplit("/", 1)[-1])


__all__ = ["Count", "EnvCount", "HarnessKeys", "RunConfig", "env_name"]
