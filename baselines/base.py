"""Base class, registry and gain loading shared by every baseline controller.

A controller is a :class:`~constrained_envs.interfaces.Controller`: reset with
a :class:`~constrained_envs.interfaces.ControllerContext`, then called every
physics step. Its gains are a frozen pydantic schema (``Gains``, a
:class:`~constrained_envs.schema.StrictModel`) whose fields are the only keys
accepted from ``configs/baselines/<name>.yaml`` or keyword overrides, and all
of them are required: the YAML entry sets every gain (no gain has a default in
code). An unknown, missing or out-of-range gain is a ``ValueError`` naming it
(``pd.K_P must be ...``). The schemas live in :mod:`baselines.gains` and
:mod:`baselines.ndof.gains`; a controller class names its own with
:class:`lazy_schema`, which imports it (and pydantic) on first access, so that
importing the controllers needs numpy alone.

Gain files (``configs/baselines/<name>.yaml``, package data read with
:mod:`constrained_envs.config_files`) map a task name, or ``default``, to
either one complete gain set or to labelled sets ``paper`` and ``stable``
(``stable`` is used unless a set is named; the file says why the paper's set
is unstable in the physical simulation). A missing file, or a task with
neither its own entry nor a ``default``, is a ``ValueError`` naming the file.
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from constrained_envs.config_files import packaged_path, read_mapping
from constrained_envs.interfaces import ControllerContext, Measurement, Reference
from constrained_envs.model.params import THETA_NAMES
from constrained_envs.registration import PANDA_TASK_NAMES, TASK_NAMES

if TYPE_CHECKING:
    from constrained_envs.schema import StrictModel

#: Keys of the parameter estimates θ̂ in every controller's :meth:`~BaseController.signals`.
THETA_HAT_KEYS = tuple(f"{name}_hat" for name in THETA_NAMES)
GAIN_SETS = ("paper", "stable")

_REGISTRY: dict[str, type[BaseController]] = {}
#: The n-joint forms (:mod:`baselines.ndof`), by the same names; the Panda tasks use them.
_NDOF_REGISTRY: dict[str, type[BaseController]] = {}
#: Gain files of the Panda tasks: ``configs/panda_baselines/<name>.yaml`` (gains per robot).
PANDA_GAINS = "panda_baselines"


class lazy_schema:
    """A class attribute naming a gain schema by module and class name, imported on first access.

    ``Gains = lazy_schema("baselines.gains", "PDGains")`` makes ``PD.Gains`` (on the class or an
    instance) the class ``baselines.gains.PDGains``, imported with :func:`importlib.import_module` the
    first time it is read and kept; importing the controller's module imports neither the schema's
    module nor pydantic.
    """

    def __init__(self, module: str, name: str) -> None:
        self.module, self.name = module, name
        self._schema: type[StrictModel] | None = None

    def __get__(self, instance: object, owner: type | None = None) -> type[StrictModel]:
        if self._schema is None:
            self._schema = getattr(importlib.import_module(self.module), self.name)
        return self._schema


def register(cls: type[BaseController]) -> type[BaseController]:
    """Class decorator adding a controller to the registry under ``cls.name``."""
    if cls.name in _REGISTRY:
        raise ValueError(f"controller name {cls.name!r} registered twice")
    _REGISTRY[cls.name] = cls
    return cls


def register_ndof(cls: type[BaseController]) -> type[BaseController]:
    """Class decorator adding a controller's n-joint form under ``cls.name``."""
    if cls.name in _NDOF_REGISTRY:
        raise ValueError(f"n-joint controller name {cls.name!r} registered twice")
    _NDOF_REGISTRY[cls.name] = cls
    return cls


def ndof_controller_class(name: str) -> type[BaseController]:
    """The n-joint form of controller ``name`` (``ValueError`` when it has none)."""
    controller_class(name)
    try:
        return _NDOF_REGISTRY[name]
    except KeyError:
        raise ValueError(f"controller {name!r} has no n-joint form (for the Panda tasks); those with one: "
                         f"{sorted(_NDOF_REGISTRY)}") from None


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
    """Gain dict for controller ``name`` on ``task`` from its packaged YAML file.

    Looks up ``task`` then ``default`` (in ``configs/panda_baselines/`` for a Panda task);
    an entry with labelled sets returns
    ``gain_set`` (default ``"stable"``). ``ValueError`` naming the file when it
    is missing, has neither entry, or lacks the set asked for.
    """
    controller_class(name)
    folder = PANDA_GAINS if task in PANDA_TASK_NAMES else "baselines"
    if folder == PANDA_GAINS:
        ndof_controller_class(name)
    label = f"configs/{folder}/{name}.yaml"
    table = read_mapping(packaged_path(folder, name), label)
    key = task if task in table else "default"
    if key not in table:
        raise ValueError(f"{label} has no entry for task {task!r} and no 'default' entry")
    entry = table[key]
    if not isinstance(entry, dict) or not entry:
        raise ValueError(f"{label}: entry {key!r} must be a mapping of gains (or of gain sets), got {entry!r:.80}")
    if any(k in GAIN_SETS for k in entry):
        if set(entry) - set(GAIN_SETS):
            raise ValueError(f"{label}: entry {key!r} mixes gain sets {list(GAIN_SETS)} with gains "
                             f"{sorted(set(entry) - set(GAIN_SETS))}")
        chosen = gain_set or "stable"
        if chosen not in entry:
            raise ValueError(f"gain_set {chosen!r} not in {label} for task {task!r}; have {sorted(entry)}")
        if not isinstance(entry[chosen], dict):
            raise ValueError(f"{label}: gain set {key}/{chosen} must be a mapping of gains, got {entry[chosen]!r:.80}")
        return dict(entry[chosen])
    if gain_set not in (None, "paper"):
        raise ValueError(f"{label} has a single gain set for task {task!r}; gain_set must be None or 'paper'")
    return dict(entry)


def make_controller(
    name: str, task: str | None = None, gain_set: str | None = None, **overrides: Any
) -> BaseController:
    """Build controller ``name`` with the gains of ``task`` from its YAML file, then overrides
    (a Panda task gets the n-joint form, :mod:`baselines.ndof`).

    An unknown ``task`` is a ``ValueError`` naming the known ones (``None``: the file's ``default`` entry)."""
    if task is not None and task not in TASK_NAMES and task not in PANDA_TASK_NAMES:
        raise ValueError(f"unknown task {task!r}; known: {list(TASK_NAMES) + list(PANDA_TASK_NAMES)}")
    cls = ndof_controller_class(name) if task in PANDA_TASK_NAMES else controller_class(name)
    gains = load_gains(name, task, gain_set)
    gains.update(overrides)
    return cls(**gains)


class BaseController(ABC):
    """Common plumbing: gains from keyword arguments, context checks, signals.

    Subclasses set ``name``, a :class:`~constrained_envs.schema.StrictModel`
    ``Gains`` (every field required; a :class:`lazy_schema` naming it in
    :mod:`baselines.gains`), ``needs_constraint`` and implement
    ``_reset`` and ``torque``. The context is available as ``self.context``
    after reset. Build one with :func:`make_controller` (the YAML gains).
    """

    name: ClassVar[str]
    Gains: ClassVar[type[StrictModel]]
    needs_constraint: ClassVar[bool] = False

    def __init__(self, **gains: Any) -> None:
        from constrained_envs.schema import validate  # pydantic: imported when a controller is built

        self.gains = validate(self.Gains, gains, self.name)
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
