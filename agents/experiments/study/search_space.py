"""Tuning search spaces: what Optuna may change, read from ``configs/tuning/``.

``configs/tuning/agents.yaml`` maps an algorithm name (``sac``, ``ppo``,
``residual_sac``, ``residual_ppo``) to its hyperparameters, each a dotted key
of the zoo entry (``learning_rate``, ``policy_kwargs.net_arch``,
``env_kwargs.residual_scale``) with one distribution:

``{log: [low, high]}``, ``{uniform: [low, high]}`` (floats), ``{int: [low, high]}``,
``{choice: [a, b, ...]}`` (numbers, strings, booleans) or ``{choice: {label: value, ...}}``
(any YAML values, e.g. network sizes; Optuna records the label).

``configs/tuning/controllers.yaml`` maps a controller name to ``gains`` (the
names of the gains tuned) and ``factor`` F: each gain is its task's default
value times a factor drawn log-uniformly in ``[1/F, F]`` (a vector gain takes
one common factor, so its shape is kept), the same rule for every controller.

Every method's first trial is its default (the zoo config; factors 1), so a
tuned method is never worse on the objective than its default by
construction of the search. A default outside its space is a ``ValueError``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

from constrained_envs.config_files import read_packaged

TUNING_FOLDER = "tuning"
_KINDS = ("log", "uniform", "int", "choice")


@dataclass(frozen=True)
class Distribution:
    """One hyperparameter's distribution (see the module docstring)."""

    key: str
    kind: str
    low: float | None = None
    high: float | None = None
    labels: tuple[str, ...] = ()
    values: tuple[Any, ...] = ()

    def optuna(self) -> Any:
        import optuna

        if self.kind in ("log", "uniform"):
            return optuna.distributions.FloatDistribution(self.low, self.high, log=self.kind == "log")
        if self.kind == "int":
            return optuna.distributions.IntDistribution(int(self.low), int(self.high))
        return optuna.distributions.CategoricalDistribution(self.labels)

    def value(self, drawn: Any) -> Any:
        """The config value of Optuna's draw (a choice's label -> its value)."""
        return self.values[self.labels.index(drawn)] if self.kind == "choice" else drawn

    def param(self, value: Any) -> Any:
        """Optuna's parameter for a config ``value`` (``ValueError`` if the space does not hold it)."""
        if self.kind == "choice":
            for label, v in zip(self.labels, self.values, strict=True):
                if v == value:
                    return label
            raise ValueError(f"{self.key}: the default {value!r} is not among the choices {list(self.values)}")
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not self.low <= value <= self.high:
            raise ValueError(f"{self.key}: the default {value!r} lies outside [{self.low}, {self.high}]")
        return int(value) if self.kind == "int" else float(value)


def _distribution(where: str, key: str, spec: Any) -> Distribution:
    if not isinstance(spec, Mapping) or len(spec) != 1 or next(iter(spec)) not in _KINDS:
        raise ValueError(f"{where}.{key} must be one of {{log|uniform|int|choice: ...}}, got {spec!r}")
    kind, arg = next(iter(spec.items()))
    if kind == "choice":
        if isinstance(arg, Mapping) and arg:
            return Distribution(key, kind, labels=tuple(str(k) for k in arg), values=tuple(arg.values()))
        if isinstance(arg, list) and arg and all(isinstance(v, (int, float, str, bool)) for v in arg):
            return Distribution(key, kind, labels=tuple(arg), values=tuple(arg))
        raise ValueError(f"{where}.{key}.choice must be a non-empty list of numbers/strings or a mapping, "
                         f"got {arg!r}")
    ok = (isinstance(arg, list) and len(arg) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                          and math.isfinite(v) for v in arg) and arg[0] < arg[1])
    if not ok or (kind == "log" and arg[0] <= 0) or (kind == "int" and not all(float(v).is_integer() for v in arg)):
        raise ValueError(f"{where}.{key}.{kind} must be [low, high] with low < high"
                         f"{' and low > 0' if kind == 'log' else ''}, got {arg!r}")
    return Distribution(key, kind, float(arg[0]), float(arg[1]))


@cache
def agent_space(algo: str) -> tuple[Distribution, ...]:
    """The search space of ``algo`` (``configs/tuning/agents.yaml``)."""
    spaces = read_packaged(TUNING_FOLDER, "agents")
    if algo not in spaces:
        raise ValueError(f"configs/tuning/agents.yaml has no space for {algo!r}; it has {sorted(spaces)}")
    entry = spaces[algo]
    if not isinstance(entry, Mapping) or not entry:
        raise ValueError(f"configs/tuning/agents.yaml: {algo} must map hyperparameters to distributions")
    return tuple(_distribution(f"configs/tuning/agents.yaml: {algo}", k, v) for k, v in entry.items())


@dataclass(frozen=True)
class GainSpace:
    """The gains of one controller that are tuned, and the factor range ``[1/factor, factor]``."""

    controller: str
    gains: tuple[str, ...]
    factor: float

    def distributions(self) -> tuple[Distribution, ...]:
        return tuple(Distribution(g, "log", 1.0 / self.factor, self.factor) for g in self.gains)

    def gains_of(self, defaults: Mapping[str, Any], factors: Mapping[str, float]) -> dict[str, Any]:
        """The tuned gains: each tuned default scaled by its factor (vectors elementwise by one factor)."""
        out = dict(defaults)
        for g in self.gains:
            v, f = defaults[g], float(factors[g])
            out[g] = [float(x) * f for x in v] if isinstance(v, (list, tuple)) else float(v) * f
        return out


@cache
def gain_space(controller: str) -> GainSpace:
    """The gain space of ``controller`` (``configs/tuning/controllers.yaml``)."""
    spaces = read_packaged(TUNING_FOLDER, "controllers")
    where = "configs/tuning/controllers.yaml"
    if controller not in spaces:
        raise ValueError(f"{where} has no entry for {controller!r}; it has {sorted(spaces)}")
    entry = spaces[controller]
    if not isinstance(entry, Mapping) or set(entry) != {"gains", "factor"}:
        raise ValueError(f"{where}: {controller} must have exactly gains and factor, got {entry!r}")
    gains, factor = entry["gains"], entry["factor"]
    if not isinstance(gains, list) or not gains or not all(isinstance(g, str) for g in gains):
        raise ValueError(f"{where}: {controller}.gains must be a non-empty list of gain names, got {gains!r}")
    if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not factor > 1:
        raise ValueError(f"{where}: {controller}.factor must be a number > 1, got {factor!r}")
    return GainSpace(controller, tuple(gains), float(factor))


def check_gain_defaults(space: GainSpace, defaults: Mapping[str, Any], task: str) -> None:
    """Every tuned gain must exist and be a positive number or a vector with a positive entry."""
    for g in space.gains:
        if g not in defaults:
            raise ValueError(f"configs/tuning/controllers.yaml: {space.controller} tunes {g!r}, which is not a "
                             f"gain of it on {task}; its gains: {sorted(defaults)}")
        v = defaults[g]
        values = list(v) if isinstance(v, (list, tuple)) else [v]
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in values) or max(values) <= 0:
            raise ValueError(f"configs/tuning/controllers.yaml: {space.controller}.{g} on {task} is {v!r}: only "
                             "positive numeric gains can be scaled")


__all__ = ["Distribution", "GainSpace", "agent_space", "check_gain_defaults", "gain_space"]
