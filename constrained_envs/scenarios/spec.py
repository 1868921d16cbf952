"""The :class:`Scenario` value: validated perturbation fields, drawn at reset.

Every field is named ``section.field`` (``sensor.force_noise``,
``disturbance.step.torque1``) and is documented in :data:`FIELDS` with its
unit and bounds; :mod:`constrained_envs.scenarios` explains what each does.
A field holds a number or a ``[low, high]`` range drawn uniformly at reset
(integers for integer fields, both ends included).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from constrained_envs.model.params import ERROR_FIELDS
from constrained_envs.sim.contact import MAX_FRICTION

Value = float | int | tuple[float, float]


@dataclass(frozen=True)
class Field:
    """One perturbation parameter: unit, bounds (``None`` = unbounded), integer or real,
    and whether a ``[low, high]`` range is allowed."""

    unit: str
    doc: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    ranged: bool = True

    def check(self, name: str, v: Any) -> float | int:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
            raise ValueError(f"{name} must be a finite number ({self.unit}), got {v!r}")
        if self.integer:
            if float(v) != int(v):
                raise ValueError(f"{name} must be an integer ({self.unit}), got {v!r}")
            v = int(v)
        else:
            v = float(v)
        lo, hi = self.low, self.high
        if lo is not None and (v <= lo if self.low_open else v < lo):
            raise ValueError(f"{name} must be {'>' if self.low_open else '>='} {lo} ({self.unit}), got {v!r}")
        if hi is not None and (v >= hi if self.high_open else v > hi):
            raise ValueError(f"{name} must be {'<' if self.high_open else '<='} {hi} ({self.unit}), got {v!r}")
        return v


def _time_fields(prefix: str, what: str) -> dict[str, Field]:
    """``<prefix>time`` (s) and ``<prefix>time_fraction`` (of the duration)."""
    return {
        f"{prefix}time": Field("s", f"start time of the {what} (default 0; or give time_fraction)", low=0.0),
        f"{prefix}time_fraction": Field("1", f"start time of the {what} as a fraction of the task duration",
                                         low=0.0, high=1.0),
    }


_FRACTION = dict(low=-1.0, low_open=True, high=10.0)
#: Every scenario field (``section.field``) with its unit, meaning and bounds.
FIELDS: dict[str, Field] = {
    **{f"model_error.{p}": Field("1", f"controllers' relative error of {p} (estimate = true · (1 + e))",
                                 **_FRACTION) for p in ERROR_FIELDS},
    "payload.mass": Field("kg", "point mass on link 2 from the episode start", low=0.0),
    "payload.position": Field("m", "distance of the payload from joint 2 along link 2 (default l2: the tool "
                              "centre); fixed, no range", low=0.0, ranged=False),
    "payload.jump_mass": Field("kg", "payload mass from jump time on", low=0.0),
    **_time_fields("payload.jump_", "payload change"),
    "contact.friction": Field("1", "Coulomb coefficient μ tool-surface", low=0.0, high=MAX_FRICTION),
    "contact.stiffness": Field("N/m", "compliant contact stiffness (default: the task's contact)",
                               low=0.0, low_open=True),
    "contact.damping": Field("N s/m", "contact damping (default: critical, 2 sqrt(k m_eff))", low=0.0),
    "surface.offset": Field("m", "true surface moved along its normal, away from the robot (plane: x_w + offset; "
                            "circle: r − offset)", low=-0.2, high=0.2),
    "surface.tilt": Field("rad", "true plane rotated (about −y, like q) about the nominal point nearest the start",
                          low=-math.pi / 4, high=math.pi / 4),
    "sensor.force_noise": Field("N", "Gaussian noise std per axis of the force reading", low=0.0),
    "sensor.force_bias_x": Field("N", "constant bias of the force reading, motion-plane x"),
    "sensor.force_bias_z": Field("N", "constant bias of the force reading, motion-plane z"),
    "sensor.force_cutoff": Field("Hz", "first-order low-pass cutoff of the force reading", low=0.0, low_open=True),
    "sensor.force_delay": Field("physics steps", "delay of the force reading", low=0, integer=True),
    "sensor.force_resolution": Field("N", "quantisation step of the force reading (0: none)", low=0.0),
    "sensor.encoder_noise": Field("rad", "Gaussian noise std of the joint-angle reading", low=0.0),
    "sensor.velocity_noise": Field("rad/s", "Gaussian noise std of the joint-velocity reading (default 0)",
                                   low=0.0),
    **{f"disturbance.{kind}.torque{j}": Field("N m", f"{kind} disturbance torque at joint {j}"
                                              + (" (amplitude)" if kind == "sinusoid" else ""))
       for kind in ("step", "impulse", "sinusoid") for j in (1, 2)},
    **_time_fields("disturbance.step.", "step"),
    "disturbance.step.duration": Field("s", "duration of the step (default: to the episode end)",
                                       low=0.0, low_open=True),
    **_time_fields("disturbance.impulse.", "impulse"),
    "disturbance.impulse.duration": Field("s", "duration of the impulse (default 0.01 s)", low=0.0, low_open=True),
    **_time_fields("disturbance.sinusoid.", "sinusoid"),
    "disturbance.sinusoid.frequency": Field("Hz", "frequency of the sinusoid", low=0.0),
    "disturbance.sinusoid.phase": Field("rad", "phase of the sinusoid at its start time"),
    "actuator.torque_scale": Field("1", "applied torque clipped at torque_scale · torque_limit",
                                   low=0.0, low_open=True, high=10.0),
}
SECTIONS = ("model_error", "payload", "contact", "surface", "sensor", "disturbance", "actuator")
#: ``model_error.base``: ``none`` (the scenario's errors replace the task's) or ``task`` (extend them).
MODEL_ERROR_BASES = ("none", "task")


def _flatten(prefix: str, mapping: Mapping[str, Any], out: dict[str, Any]) -> None:
    for key, value in mapping.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            _flatten(name, value, out)
        else:
            out[name] = value


@dataclass(frozen=True)
class Scenario:
    """A named, validated set of perturbations (see :mod:`constrained_envs.scenarios`).

    ``params`` maps ``section.field`` names of :data:`FIELDS` to a number or a
    ``(low, high)`` range; ``model_error_base`` is ``"none"`` (the scenario's
    ``model_error`` section, if any, replaces the task's) or ``"task"``
    (extends it, scenario keys win). An empty scenario is the nominal env.
    """

    name: str = "nominal"
    description: str = ""
    params: Mapping[str, Value] = field(default_factory=dict)
    model_error_base: str = "task"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"scenario name must be a non-empty string, got {self.name!r}")
        checked: dict[str, Value] = {}
        for key, value in self.params.items():
            spec = FIELDS.get(key)
            if spec is None:
                section = key.split(".")[0]
                if section not in SECTIONS:
                    raise ValueError(f"scenario {self.name!r}: unknown section {section!r} (in {key!r}); "
                                     f"known: {list(SECTIONS)}")
                raise ValueError(f"scenario {self.name!r}: unknown perturbation {key!r}; known in {section}: "
                                 f"{[k for k in FIELDS if k.startswith(section + '.')]}")
            checked[key] = _check_value(f"scenario {self.name!r}: {key}", spec, value)
        for prefix in ("payload.jump_", "disturbance.step.", "disturbance.impulse.", "disturbance.sinusoid."):
            if f"{prefix}time" in checked and f"{prefix}time_fraction" in checked:
                raise ValueError(f"scenario {self.name!r}: give {prefix}time or {prefix}time_fraction, not both")
        jump = ("payload.jump_time" in checked) or ("payload.jump_time_fraction" in checked)
        if jump != ("payload.jump_mass" in checked):
            raise ValueError(f"scenario {self.name!r}: payload.jump_mass and payload.jump_time "
                             "(or jump_time_fraction) go together")
        if self.model_error_base not in MODEL_ERROR_BASES:
            raise ValueError(f"scenario {self.name!r}: model_error.base must be one of {list(MODEL_ERROR_BASES)}, "
                             f"got {self.model_error_base!r}")
        object.__setattr__(self, "params", MappingProxyType(checked))

    @classmethod
    def from_dict(cls, name: str, body: Mapping[str, Any], description: str = "") -> Scenario:
        """A scenario from nested sections (``{"sensor": {"force_noise": 0.5}}``); ``include`` must be resolved."""
        body = dict(body)
        description = str(body.pop("description", description) or "")
        body.pop("name", None)
        if "include" in body:
            raise ValueError(f"scenario {name!r}: resolve 'include' with load_scenario")
        unknown = set(body) - set(SECTIONS)
        if unknown:
            raise ValueError(f"scenario {name!r}: unknown section(s) {sorted(unknown)}; known: {list(SECTIONS)}")
        for section, value in body.items():
            if value is not None and not isinstance(value, Mapping):
                raise ValueError(f"scenario {name!r}: section {section!r} must be a mapping, got {value!r}")
        model_error = dict(body.get("model_error") or {})
        base = model_error.pop("base", "none" if model_error else "task")
        flat: dict[str, Any] = {}
        _flatten("", {**{k: v for k, v in body.items() if k != "model_error" and v is not None},
                      "model_error": model_error}, flat)
        return cls(name=name, description=description, params=flat, model_error_base=base)

    # --- queries -------------------------------------------------------------------------
    def has(self, section: str) -> bool:
        """True when a field of ``section`` (``sensor``, ``disturbance.step``, …) is set."""
        return any(k.startswith(section + ".") for k in self.params)

    @property
    def is_nominal(self) -> bool:
        """True when the scenario changes nothing (the env's nominal behaviour)."""
        return not self.params and self.model_error_base == "task"

    def ranges(self) -> dict[str, tuple[float, float]]:
        """The fields drawn at reset and their ranges."""
        return {k: v for k, v in self.params.items() if isinstance(v, tuple)}

    def draw(self, rng: np.random.Generator) -> dict[str, float | int]:
        """One draw: every field's value (ranges drawn with ``rng`` in :data:`FIELDS` order,
        fixed values consume no randomness). The same ``rng`` state gives the same draw."""
        out: dict[str, float | int] = {}
        for key in FIELDS:
            if key not in self.params:
                continue
            v = self.params[key]
            if isinstance(v, tuple):
                lo, hi = v
                v = int(rng.integers(lo, hi + 1)) if FIELDS[key].integer else float(rng.uniform(lo, hi))
            out[key] = v
        return out


def _check_value(name: str, spec: Field, value: Any) -> Value:
    if isinstance(value, (list, tuple)):
        if not spec.ranged:
            raise ValueError(f"{name} must be a fixed number ({spec.unit}), not a range: {value!r}")
        if len(value) != 2:
            raise ValueError(f"{name} must be a number or a [low, high] range ({spec.unit}), got {value!r}")
        lo, hi = spec.check(name + " (low)", value[0]), spec.check(name + " (high)", value[1])
        if lo > hi:
            raise ValueError(f"{name}: range low {lo} > high {hi}")
        return (lo, hi) if lo != hi else lo
    return spec.check(name, value)
