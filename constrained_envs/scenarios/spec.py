"""The :class:`Scenario` value: validated perturbation fields, drawn at reset.

Every field is named ``section.field`` (``sensor.force_noise``,
``disturbance.step.torque1``) and is documented in :data:`FIELDS` with its
unit and bounds; :mod:`constrained_envs.scenarios` explains what each does.
A field holds a number or a ``[low, high]`` range drawn uniformly at reset
(integers for integer fields, both ends included). The sections are validated
by the pydantic schema :class:`ScenarioBody`, built from :data:`FIELDS`
(unknown sections or fields, non-finite, out-of-range or non-numeric values,
ranges with ``low > high``: a ``ValueError`` naming ``section.field``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from pydantic import create_model, model_validator

from constrained_envs.model.params import ERROR_FIELDS
from constrained_envs.schema import StrictModel, choice, ranged, validate
from constrained_envs.sim.contact import MAX_FRICTION
from constrained_envs.tasks.config import MAX_DURATION

Value = float | int | tuple[float, float]


@dataclass(frozen=True)
class Field:
    """One perturbation parameter: unit, meaning, bounds (``None`` = unbounded), integer or real,
    and whether a ``[low, high]`` range is allowed."""

    unit: str
    doc: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    ranged: bool = True

    def schema_type(self) -> Any:
        """The validated type of this field (:func:`constrained_envs.schema.ranged`); unset is ``None``."""
        return ranged(self.low, self.high, low_open=self.low_open, high_open=self.high_open,
                      unit="" if self.unit == "1" else self.unit, integral=self.integer, allow_range=self.ranged)


def _time_fields(prefix: str, what: str) -> dict[str, Field]:
    """``<prefix>time`` (s) and ``<prefix>time_fraction`` (of the duration)."""
    return {
        f"{prefix}time": Field("s", f"start time of the {what} (default 0; or give time_fraction)", low=0.0,
                               high=MAX_DURATION),
        f"{prefix}time_fraction": Field("1", f"start time of the {what} as a fraction of the task duration",
                                         low=0.0, high=1.0),
    }


_FRACTION = dict(low=-1.0, low_open=True, high=10.0)
#: Joints a ``torque<j>`` / ``start.q<j>`` field may name (the Panda's 7; an arm with fewer joints rejects the
#: fields of joints it does not have: :func:`joint_fields_beyond`).
MAX_JOINTS = 7
#: Every scenario field (``section.field``) with its unit, meaning and bounds, in draw order.
FIELDS: dict[str, Field] = {
    **{f"model_error.{p}": Field("1", f"controllers' relative error of {p} (estimate = true · (1 + e))",
                                 **_FRACTION) for p in ERROR_FIELDS},
    "payload.mass": Field("kg", "point mass on link 2 from the episode start", low=0.0, high=100.0),
    "payload.position": Field("m", "distance of the payload from joint 2 along link 2 (default l2: the tool "
                              "centre); fixed, no range", low=0.0, high=10.0, ranged=False),
    "payload.jump_mass": Field("kg", "payload mass from jump time on", low=0.0, high=100.0),
    **_time_fields("payload.jump_", "payload change"),
    "contact.friction": Field("1", "Coulomb coefficient μ tool-surface", low=0.0, high=MAX_FRICTION),
    "contact.stiffness": Field("N/m", "compliant contact stiffness (default: the task's contact)",
                               low=0.0, low_open=True, high=1e9),
    "contact.damping": Field("N s/m", "contact damping (default: critical, 2 sqrt(k m_eff))", low=0.0, high=1e7),
    "surface.offset": Field("m", "true surface moved along its normal, away from the robot (plane: x_w + offset; "
                            "circle: r − offset)", low=-0.2, high=0.2),
    "surface.tilt": Field("rad", "true plane rotated (about −y, like q) about the nominal point nearest the start",
                          low=-math.pi / 4, high=math.pi / 4),
    "sensor.force_noise": Field("N", "Gaussian noise std per axis of the force reading", low=0.0, high=1000.0),
    "sensor.force_bias_x": Field("N", "constant bias of the force reading, motion-plane x", low=-1000.0,
                                 high=1000.0),
    "sensor.force_bias_z": Field("N", "constant bias of the force reading, motion-plane z", low=-1000.0,
                                 high=1000.0),
    "sensor.force_cutoff": Field("Hz", "first-order low-pass cutoff of the force reading (below the Nyquist "
                                 "frequency sim_hz / 2)", low=0.0, low_open=True, high=1e5),
    "sensor.force_delay": Field("physics steps", "delay of the force reading (at most the episode's steps)", low=0,
                                high=10**6, integer=True),
    "sensor.force_resolution": Field("N", "quantisation step of the force reading (0: none)", low=0.0, high=1000.0),
    "sensor.encoder_noise": Field("rad", "Gaussian noise std of the joint-angle reading", low=0.0, high=1.0),
    "sensor.velocity_noise": Field("rad/s", "Gaussian noise std of the joint-velocity reading (default 0)",
                                   low=0.0, high=10.0),
    **{f"disturbance.{kind}.torque{j}": Field("N m", f"{kind} disturbance torque at joint {j}"
                                              + (" (amplitude)" if kind == "sinusoid" else ""),
                                              low=-1e4, high=1e4)
       for kind in ("step", "impulse", "sinusoid") for j in range(1, MAX_JOINTS + 1)},
    **_time_fields("disturbance.step.", "step"),
    "disturbance.step.duration": Field("s", "duration of the step (default: to the episode end)",
                                       low=0.0, low_open=True, high=MAX_DURATION),
    **_time_fields("disturbance.impulse.", "impulse"),
    "disturbance.impulse.duration": Field("s", "duration of the impulse (default 0.01 s)", low=0.0, low_open=True,
                                          high=MAX_DURATION),
    **_time_fields("disturbance.sinusoid.", "sinusoid"),
    "disturbance.sinusoid.frequency": Field("Hz", "frequency of the sinusoid", low=0.0, high=1e4),
    "disturbance.sinusoid.phase": Field("rad", "phase of the sinusoid at its start time", low=-10.0, high=10.0),
    "actuator.torque_scale": Field("1", "applied torque clipped at torque_scale · torque_limit",
                                   low=0.0, low_open=True, high=10.0),
    # Appended last: a scenario without a start section draws exactly as before.
    "start.q1": Field("rad", "offset added to the task's start angle of joint 1 (on a surface task: applied "
                      "to the independent joint, the dependent one is re-solved on the surface)",
                      low=-math.pi, high=math.pi),
    "start.q2": Field("rad", "offset added to the task's start angle of joint 2 (as start.q1)",
                      low=-math.pi, high=math.pi),
    "start.dq1": Field("rad/s", "offset added to the task's start velocity of joint 1 (on a surface task: "
                       "the dependent joint's velocity keeps dφ/dt nominal)", low=-10.0, high=10.0),
    "start.dq2": Field("rad/s", "offset added to the task's start velocity of joint 2 (as start.dq1)",
                       low=-10.0, high=10.0),
    # Joints 3 and up (the Panda's), after the planar arm's: its draws stay as they were.
    **{f"start.{kind}{j}": Field(unit, f"offset added to the task's start {what} of joint {j} (as start.{kind}1)",
                                 low=-bound, high=bound)
       for kind, unit, what, bound in (("q", "rad", "angle", math.pi), ("dq", "rad/s", "velocity", 10.0))
       for j in range(3, MAX_JOINTS + 1)},
}
SECTIONS = ("model_error", "payload", "contact", "surface", "sensor", "disturbance", "actuator", "start")
#: ``model_error.base``: ``none`` (the scenario's errors replace the task's) or ``task`` (extend them).
MODEL_ERROR_BASES = ("none", "task")
_START_PREFIXES = ("payload.jump_", "disturbance.step.", "disturbance.impulse.", "disturbance.sinusoid.")


def joint_fields_beyond(params: Mapping[str, Any], n: int) -> list[str]:
    """The fields of ``params`` that name a joint above ``n`` (``disturbance.*.torque<j>``, ``start.q<j>``,
    ``start.dq<j>``), sorted."""
    out = []
    for key in params:
        leaf = key.rsplit(".", 1)[-1]
        for stem in ("torque", "dq", "q"):
            if (key.startswith("disturbance.") or key.startswith("start.")) and leaf.startswith(stem) \
                    and leaf[len(stem):].isdigit():
                if int(leaf[len(stem):]) > n:
                    out.append(key)
                break
    return sorted(out)


def _section_model(model_name: str, prefix: str, extra: dict[str, Any] | None = None) -> type[StrictModel]:
    """A schema whose fields are the :data:`FIELDS` directly under ``prefix`` (all optional: unset = ``None``)."""
    fields: dict[str, Any] = {key[len(prefix):]: (spec.schema_type(), None) for key, spec in FIELDS.items()
                              if key.startswith(prefix) and "." not in key[len(prefix):]}
    return create_model(model_name, __base__=StrictModel, **fields, **(extra or {}))


class _TimedSection(StrictModel):
    """A section with a start time given as ``time`` (s) or ``time_fraction``, not both."""

    @model_validator(mode="after")
    def _one_start_time(self) -> _TimedSection:
        if getattr(self, "time", None) is not None and getattr(self, "time_fraction", None) is not None:
            raise ValueError("give time or time_fraction, not both")
        return self


def _timed_model(model_name: str, prefix: str) -> type[StrictModel]:
    fields = {key[len(prefix):]: (spec.schema_type(), None) for key, spec in FIELDS.items() if key.startswith(prefix)}
    return create_model(model_name, __base__=_TimedSection, **fields)


class _PayloadBase(StrictModel):
    @model_validator(mode="after")
    def _jump_complete(self) -> _PayloadBase:
        if self.jump_time is not None and self.jump_time_fraction is not None:
            raise ValueError("give jump_time or jump_time_fraction, not both")
        if (self.jump_time is not None or self.jump_time_fraction is not None) != (self.jump_mass is not None):
            raise ValueError("jump_mass and jump_time (or jump_time_fraction) go together")
        return self


ModelErrorSection = _section_model("ModelErrorSection", "model_error.",
                                   {"base": (choice(*MODEL_ERROR_BASES) | None, None)})
PayloadSection = create_model("PayloadSection", __base__=_PayloadBase,
                              **{key.split(".", 1)[1]: (spec.schema_type(), None) for key, spec in FIELDS.items()
                                 if key.startswith("payload.")})
DisturbanceSection = create_model(
    "DisturbanceSection", __base__=StrictModel,
    **{kind: (_timed_model(f"{kind.capitalize()}Disturbance", f"disturbance.{kind}.") | None, None)
       for kind in ("step", "impulse", "sinusoid")})


ContactSection = _section_model("ContactSection", "contact.")
SurfaceSection = _section_model("SurfaceSection", "surface.")
SensorSection = _section_model("SensorSection", "sensor.")
ActuatorSection = _section_model("ActuatorSection", "actuator.")
StartSection = _section_model("StartSection", "start.")
#: The schema of a scenario body: every section of :data:`SECTIONS`, each optional.
ScenarioBody = create_model("ScenarioBody", __base__=StrictModel,
                           **{section: (globals()[f"{section.title().replace('_', '')}Section"] | None, None)
                              for section in SECTIONS})


def _flatten(prefix: str, mapping: Mapping[str, Any], out: dict[str, Any]) -> None:
    for key, value in mapping.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            _flatten(name, value, out)
        else:
            out[name] = value


def _unflatten(name: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """``{"sensor.force_noise": v}`` -> ``{"sensor": {"force_noise": v}}``."""
    body: dict[str, Any] = {}
    for key, value in params.items():
        node = body
        *parents, leaf = str(key).split(".")
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f"scenario {name!r}: {key!r} is inside a field, not a section")
        node[leaf] = value
    return body


def _validated(name: str, body: Mapping[str, Any]) -> dict[str, Any]:
    """The flat ``section.field`` values of ``body`` after :class:`ScenarioBody` validation (unset dropped)."""
    model = validate(ScenarioBody, dict(body), f"scenario {name!r}")
    flat: dict[str, Any] = {}
    _flatten("", model.model_dump(exclude_none=True), flat)
    return flat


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
        if self.model_error_base not in MODEL_ERROR_BASES:
            raise ValueError(f"scenario {self.name!r}: model_error.base must be one of {list(MODEL_ERROR_BASES)}, "
                             f"got {self.model_error_base!r}")
        if not isinstance(self.params, Mapping):
            raise ValueError(f"scenario {self.name!r}: params must be a mapping of section.field names")
        checked = _validated(self.name, _unflatten(self.name, self.params))
        if "model_error.base" in checked:
            raise ValueError(f"scenario {self.name!r}: give model_error.base as model_error_base, not in params")
        object.__setattr__(self, "params", MappingProxyType(checked))

    def __reduce__(self):
        # params is a read-only mappingproxy, which pickle and deepcopy cannot copy: rebuild from a dict
        return type(self), (self.name, self.description, dict(self.params), self.model_error_base)

    @classmethod
    def from_dict(cls, name: str, body: Mapping[str, Any], description: str = "") -> Scenario:
        """A scenario from nested sections (``{"sensor": {"force_noise": 0.5}}``); ``include`` must be resolved."""
        if not isinstance(body, Mapping):
            raise ValueError(f"scenario {name!r} must be a mapping of sections, got {body!r:.80}")
        body = dict(body)
        description = str(body.pop("description", description) or "")
        body.pop("name", None)
        if "include" in body:
            raise ValueError(f"scenario {name!r}: resolve 'include' with load_scenario")
        body = {k: v for k, v in body.items() if v is not None}
        flat = _validated(name, body)
        own_errors = any(k.startswith("model_error.") and k != "model_error.base" for k in flat)
        base = flat.pop("model_error.base", "none" if own_errors else "task")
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
