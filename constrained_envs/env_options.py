"""The environment's own arguments: constructor defaults and schema, the episode-length limit, the action check.

:class:`~constrained_envs.env.ConstrainedArmEnv` takes ``sim_hz``,
``control_hz``, ``prior``, ``residual_scale``, ``render_mode``,
``render_width``, ``render_height``, ``record_trace`` and ``scenario`` besides the task fields (validated by the
task's schema, :mod:`constrained_envs.tasks.base`). The numbers and flags are
validated here (:class:`EnvOptions`); ``prior`` by the controller registry and
``scenario`` by :mod:`constrained_envs.scenarios`. An episode's tables hold one
row per physics step, so ``duration × sim_hz`` is capped at
:data:`MAX_PHYSICS_STEPS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from pydantic import model_validator

from constrained_envs.schema import Bool, StrictModel, choice, integer, real, validate

DEFAULT_SIM_HZ = 1000
DEFAULT_CONTROL_HZ = 100
#: Residual authority with a prior (fraction of the torque limit) when none is given.
DEFAULT_RESIDUAL_SCALE = 0.2
RENDER_MODES = ("rgb_array", "human")
#: Default size (pixels) of a rendered frame.
DEFAULT_RENDER_WIDTH, DEFAULT_RENDER_HEIGHT = 640, 480
#: What ``step`` puts into ``info``: everything (``full``, the default) or what learners read (``lean``).
INFO_MODES = ("full", "lean")
#: Longest episode in physics steps (an hour at 1 kHz; the trace grows to one row of ~100 bytes per step).
MAX_PHYSICS_STEPS = 3_600_000


class RenderModes(list):
    """The render modes, whose membership test rejects a non-string: ``gym.make`` calls string
    methods on a ``render_mode`` it does not find here, so a ``True`` or a list would otherwise
    end in gymnasium's ``AttributeError`` instead of the env's ``ValueError`` naming the argument.
    A list, because Gymnasium's ``RenderCollection`` (``render_mode="rgb_array_list"``) appends to it."""

    def __contains__(self, mode: object) -> bool:
        if mode is not None and not isinstance(mode, str):
            raise ValueError(f"ConstrainedArmEnv.render_mode must be one of {list(self)} or None, got {mode!r}")
        return list.__contains__(self, mode)


class EnvOptions(StrictModel):
    """``sim_hz`` and ``control_hz`` (Hz, integers; ``control_hz`` divides ``sim_hz``),
    ``residual_scale`` (fraction of the torque limit, ``None`` = none given),
    ``render_mode``, ``render_width`` and ``render_height`` (pixels of a frame), ``record_trace`` and
    ``info`` (one of :data:`INFO_MODES`)."""

    sim_hz: integer(100, 100_000, unit="Hz")
    control_hz: integer(1, 100_000, unit="Hz")
    residual_scale: real(0.0, 1.0, nullable=True)
    render_mode: choice(None, *RENDER_MODES)
    render_width: integer(16, 8192, unit="px")
    render_height: integer(16, 8192, unit="px")
    record_trace: Bool
    info: choice(*INFO_MODES)

    @model_validator(mode="after")
    def _control_divides_physics(self) -> EnvOptions:
        if self.sim_hz % self.control_hz:
            raise ValueError(f"sim_hz ({self.sim_hz}) must be a multiple of control_hz ({self.control_hz})")
        return self


def check_options(**options: Any) -> EnvOptions:
    """The validated :class:`EnvOptions` (``ValueError`` naming ``ConstrainedArmEnv.<argument>``)."""
    return validate(EnvOptions, options, "ConstrainedArmEnv")


def check_action(action: Any) -> tuple[float, float]:
    """The action as two floats clipped to [-1, 1].

    It must be two real numbers (a float or integer array or sequence of shape
    (2,)): booleans, complex numbers, strings, ``None``, dicts and other objects,
    another shape, NaN and ±inf raise ``ValueError`` naming the action.
    """
    if isinstance(action, (list, tuple)) and any(isinstance(v, (bool, np.bool_)) for v in action):
        raise ValueError(f"action must be two real numbers, got booleans in {action!r}")
    try:
        a = np.asarray(action)
    except ValueError as exc:  # ragged nesting
        raise ValueError(f"action must be two real numbers of shape (2,), got {action!r}") from exc
    if a.dtype.kind not in "iuf":
        raise ValueError(f"action must be two real numbers (float or int), got {action!r} (dtype {a.dtype})")
    if a.shape != (2,):
        raise ValueError(f"action must have shape (2,), got shape {a.shape}: {action!r}")
    a0, a1 = a.tolist()
    a0, a1 = float(a0), float(a1)
    if not (math.isfinite(a0) and math.isfinite(a1)):
        raise ValueError(f"action must be finite, got {action!r}")
    return min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)


def resolved_residual_scale(scale: float | None, has_prior: bool) -> float:
    """The residual scale to use: :data:`DEFAULT_RESIDUAL_SCALE` with a prior when ``None``, 1 without a
    prior (the action is the whole torque); a scale without a prior is a ``ValueError``."""
    if not has_prior:
        if scale is not None:
            raise ValueError("ConstrainedArmEnv.residual_scale needs a prior controller (prior=...)")
        return 1.0
    return DEFAULT_RESIDUAL_SCALE if scale is None else scale


def episode_steps(duration: float, sim_hz: int, control_hz: int) -> int:
    """Env steps of an episode, ``round(duration · control_hz)``; ``ValueError`` when it is 0 or when
    ``duration · sim_hz`` exceeds :data:`MAX_PHYSICS_STEPS`."""
    steps = int(round(duration * control_hz))
    if steps < 1:
        raise ValueError(f"duration ({duration} s) is shorter than one control period (1 / control_hz = "
                         f"{1 / control_hz:g} s)")
    physics = steps * (sim_hz // control_hz)
    if physics > MAX_PHYSICS_STEPS:
        raise ValueError(f"duration × sim_hz = {duration} s × {sim_hz} Hz = {physics} physics steps exceeds the "
                         f"limit of {MAX_PHYSICS_STEPS} (one row each in the episode's tables): shorten duration "
                         "or lower sim_hz")
    return steps


#: The env's own keyword arguments and their defaults (:class:`~constrained_envs.env.ConstrainedArmEnv`'s
#: signature uses these; tests/test_config_schema.py checks that they agree). Every other keyword is a task field.
ENV_DEFAULTS: dict[str, Any] = {"sim_hz": DEFAULT_SIM_HZ, "control_hz": DEFAULT_CONTROL_HZ, "prior": None,
                                "residual_scale": None, "render_mode": None, "render_width": DEFAULT_RENDER_WIDTH,
                                "render_height": DEFAULT_RENDER_HEIGHT, "record_trace": False, "info": "full",
                                "scenario": None}
ENV_ARGUMENTS = tuple(ENV_DEFAULTS)


def check_env_kwargs(task: str, kwargs: Mapping[str, Any]) -> None:
    """Validate ``gym.make`` keyword arguments of ``task`` without building the simulation.

    Checks the task fields (schema, reference and start), the env's own
    arguments (:class:`EnvOptions`, the prior's name and gains, the episode
    length) and the scenario names or bodies; the scenario checks that need the
    built env (delays against the episode, payload position, start ranges) run
    when it is built. ``ValueError`` naming the field.
    """
    from constrained_envs.controllers import resolve_prior
    from constrained_envs.scenarios import load_scenarios
    from constrained_envs.tasks import make_task

    if not isinstance(kwargs, Mapping):
        raise ValueError(f"env kwargs must be a mapping, got {kwargs!r:.80}")
    given = {k: kwargs[k] if k in kwargs else default for k, default in ENV_DEFAULTS.items()}
    spec = make_task(task, **{k: v for k, v in kwargs.items() if k not in ENV_ARGUMENTS})
    options = check_options(**{k: given[k] for k in ("sim_hz", "control_hz", "residual_scale", "render_mode",
                                                      "render_width", "render_height", "record_trace", "info")})
    prior = resolve_prior(given["prior"], spec.name)
    resolved_residual_scale(options.residual_scale, prior is not None)
    episode_steps(spec.config.duration, options.sim_hz, options.control_hz)
    load_scenarios(given["scenario"])


__all__ = ["DEFAULT_CONTROL_HZ", "DEFAULT_RENDER_HEIGHT", "DEFAULT_RENDER_WIDTH", "DEFAULT_RESIDUAL_SCALE",
           "DEFAULT_SIM_HZ", "ENV_ARGUMENTS", "ENV_DEFAULTS", "INFO_MODES", "MAX_PHYSICS_STEPS", "RENDER_MODES",
           "EnvOptions",
           "RenderModes", "check_action", "check_env_kwargs", "check_options", "episode_steps",
           "resolved_residual_scale"]
