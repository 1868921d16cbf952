"""Base class, registry and gain loading shared by every baseline controller.

A controller is a :class:`~constrained_envs.interfaces.Controller`: reset with
a :class:`~constrained_envs.interfaces.ControllerContext`, then called every
physics step. Its gains are a frozen dataclass (``Gains``) whose fields are
the only keys accepted from ``configs/baselines/<name>.yaml`` or keyword
overrides: an unknown key is a ``ValueError`` that names it.

Gain files (``configs/baselines/<name>.yaml``) map a task name, or
``default``, to either one flat gain dict or to labelled sets ``paper`` and
``stable`` (``stable`` is used unless a set is named; the file says why the
paper's set is unstable in the physical simulation).
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import yaml

from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model.params import THETA_NAMES

CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs" / "baselines"
#: Keys of the parameter estimates θ̂ in every controller's :meth:`~BaseController.signals`.
THETA_HAT_KEYS = tuple(f"{name}_hat" for name in THETA_NAMES)
GAIN_SETS = ("paper", "stable")

_REGISTRY: dict[str, type[BaseController]] = {}


def register(cls: type[BaseController]) -> type[BaseController]:
    """Class decorator adding a controller to the registry under ``cls.name``."""
    if cls.name in _REGISTRY:
        raise ValueError(f"controller name {cls.name!r} registered twice")
    _REGISTRY[cls.name] = cls
    return cls


def controller_names() -> list[str]:
    """Registered controller names, sorted."""
    return sorted(_REGISTRY)


def controller_class(name: str) -> type[BaseController]:
    """The controller class registered as ``name`` (error lists the known names)."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; known: {controller_names()}") from None


def load_gains(name: str, task: str | None, gain_set: str | None = None) -> dict[str, Any]:
    """Gain dict for controller ``name`` on ``task`` from its YAML file.

    Looks up ``task`` then ``default``; an entry with labelled sets returns
    ``gain_set`` (default ``"stable"``). Missing file or entry gives ``{}``.
    """
    path = CONFIG_DIR / f"{name}.yaml"
    if not path.exists():
        return {}
    table = yaml.safe_load(path.read_text()) or {}
    entry = table.get(task) if task in table else table.get("default", {})
    entry = entry or {}
    if any(k in GAIN_SETS for k in entry):
        chosen = gain_set or "stable"
        if chosen not in entry:
            raise ValueError(
                f"gain_set {chosen!r} not in {path.name} for task {task!r}; have {sorted(entry)}"
            )
        return dict(entry[chosen])
    if gain_set not in (None, "paper"):
        raise ValueError(f"{path.name} has a single gain set for task {task!r}; gain_set must be None or 'paper'")
    return dict(entry)


def make_controller(
    name: str, task: str | None = None, gain_set: str | None = None, **overrides: Any
) -> BaseController:
    """Build controller ``name`` with the gains of ``task`` from its YAML file, then overrides."""
    cls = controller_class(name)
    gains = load_gains(name, task, gain_set)
    gains.update(overrides)
    return cls(**gains)


def as_vector(value: Any, field: str, n: int = 2, positive: bool = True) -> np.ndarray:
    """Gain as an ``n``-vector (a scalar broadcasts); the error names ``field``."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"gain {field!r} must be a finite scalar or a length-{n} list, got {value!r}")
    if positive and np.any(arr <= 0):
        raise ValueError(f"gain {field!r} must be > 0, got {value!r}")
    return arr


def check_positive(value: float, field: str, allow_zero: bool = False) -> float:
    """A finite scalar gain > 0 (or >= 0); the error names ``field``."""
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"gain {field!r} must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return v


class BaseController(ABC):
    """Common plumbing: gains from keyword arguments, context checks, signals.

    Subclasses set ``name``, a frozen dataclass ``Gains`` (validated in its
    ``__post_init__``), ``needs_constraint`` and implement ``_reset`` and
    ``torque``. The context is available as ``self.context`` after reset.
    """

    name: ClassVar[str]
    Gains: ClassVar[type]
    needs_constraint: ClassVar[bool] = False

    def __init__(self, **gains: Any) -> None:
        allowed = {f.name for f in dataclasses.fields(self.Gains)}
        unknown = set(gains) - allowed
        if unknown:
            raise ValueError(
                f"unknown gain(s) {sorted(unknown)} for controller {self.name!r}; allowed: {sorted(allowed)}"
            )
        self.gains = self.Gains(**gains)
        self.context: ControllerContext | None = None
        self._signals: dict[str, float] = {}

    def reset(self, context: ControllerContext) -> None:
        """Take the episode's context and clear all internal state."""
        if self.needs_constraint and context.constraint is None:
            raise ValueError(
                f"controller {self.name!r} needs a task with a constraint surface; "
                f"task {context.task!r} has none"
            )
        self.context = context
        self._signals = {}
        self._reset(context)

    @abstractmethod
    def _reset(self, context: ControllerContext) -> None:
        """Clear integrators and estimates at the start of an episode."""

    @abstractmethod
    def torque(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        """Joint torques (N m) for this physics step."""

    def signals(self) -> dict[str, float]:
        """Internal signals of the last ``torque`` call (copy)."""
        return dict(self._signals)
