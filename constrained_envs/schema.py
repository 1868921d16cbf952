"""Validated value types shared by every configuration schema, and their error messages (pydantic v2).

Every user-facing configuration (task fields, ``gym.make`` arguments, scenario
sections, controller gains, agent and run configs) is a :class:`StrictModel`:
unknown keys are errors (``extra="forbid"``), instances are frozen, and each
field has one of the types below, which accept only what they say: booleans
are not numbers, strings are not numbers, numbers are finite and inside their
range, lists have their length. A failed validation is a ``ValueError`` from
:func:`validate` whose lines name the field path and what is allowed, e.g.
``WallPolish.path_speed must be a finite number in (0, 10] m/s, got nan``.

Types: :func:`real` (a bounded finite float), :func:`integer`, :data:`Bool`,
:func:`choice`, :func:`pair` / :func:`vector` (fixed-length tuples; a vector
also takes one number for all entries), :func:`ranged` (a number or a
``[low, high]`` range, for values drawn at reset), :func:`name` (a non-empty
string). Validation runs once, when a configuration is built; nothing on a
per-step path goes through pydantic.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Annotated, Any, TypeVar, get_args

import numpy as np
from pydantic import BaseModel, ConfigDict, PlainValidator, ValidationError
from pydantic_core import PydanticCustomError

M = TypeVar("M", bound=BaseModel)
_NUMBER_TYPES = (int, float, np.integer, np.floating)
_SEQUENCE_TYPES = (list, tuple, np.ndarray)


class StrictModel(BaseModel):
    """Base of every configuration schema: unknown keys rejected, frozen, no type coercion."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


def _fail(allowed: str, value: Any) -> PydanticCustomError:
    return PydanticCustomError("config", "must be {allowed}, got {got}", {"allowed": allowed, "got": _show(value)})


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _bounds(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high:g}"
    return ""


def _in_bounds(v: float, low: float | None, high: float | None, low_open: bool, high_open: bool) -> bool:
    if low is not None and (v <= low if low_open else v < low):
        return False
    return not (high is not None and (v >= high if high_open else v > high))


def _describe(kind: str, bounds: str, unit: str) -> str:
    return " ".join(part for part in (kind, bounds, unit) if part)


def _is_number(value: Any) -> bool:
    return isinstance(value, _NUMBER_TYPES) and not isinstance(value, (bool, np.bool_))


def _bounded_number(value: Any, allowed: str, low: float | None, high: float | None, low_open: bool,
                    high_open: bool, *, integral: bool) -> float | int:
    """``value`` as an int (``integral``: an integer, not a bool or float) or a finite float within the
    bounds; else the field error saying ``allowed``."""
    if integral:
        if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
            raise _fail(allowed, value)
        v: float | int = int(value)
    else:
        if not _is_number(value) or not math.isfinite(value):
            raise _fail(allowed, value)
        v = float(value)
    if not _in_bounds(v, low, high, low_open, high_open):
        raise _fail(allowed, value)
    return v


def real_check(low: float | None = None, high: float | None = None, *, low_open: bool = False,
               high_open: bool = False, unit: str = "") -> tuple[Callable[[Any], float], str]:
    """The check of :func:`real` as a plain function (``value -> float``) and its description."""
    allowed = _describe("a finite number", _bounds(low, high, low_open, high_open), unit)

    def check(value: Any) -> float:
        return _bounded_number(value, allowed, low, high, low_open, high_open, integral=False)

    return check, allowed


def _nullable(check: Callable[[Any], Any], allowed: str, nullable: bool) -> Callable[[Any], Any]:
    if not nullable:
        return check

    def check_or_none(value: Any) -> Any:
        if value is None:
            return None
        try:
            return check(value)
        except PydanticCustomError:
            raise _fail(f"{allowed} or null", value) from None

    return check_or_none


def real(low: float | None = None, high: float | None = None, *, low_open: bool = False, high_open: bool = False,
         unit: str = "", nullable: bool = False) -> Any:
    """A finite float in ``[low, high]`` (``low_open``/``high_open`` exclude the ends); ints are accepted
    and converted, booleans and strings are not. ``nullable`` also accepts ``None``."""
    check, allowed = real_check(low, high, low_open=low_open, high_open=high_open, unit=unit)
    return Annotated[float | None if nullable else float, PlainValidator(_nullable(check, allowed, nullable))]


def integer(low: int | None = None, high: int | None = None, *, unit: str = "", integral_floats: bool = False) -> Any:
    """An integer (not a bool, not a float) in ``[low, high]``; ``integral_floats`` also takes a float
    with an integer value (rl-baselines3-zoo files write counts as ``!!float 1e6``)."""
    allowed = _describe("an integer", _bounds(low, high, False, False), unit)

    def check(value: Any) -> int:
        if integral_floats and isinstance(value, (float, np.floating)) and math.isfinite(value) \
                and value == int(value):
            value = int(value)
        if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
            raise _fail(allowed, value)
        if not _in_bounds(int(value), low, high, False, False):
            raise _fail(allowed, value)
        return int(value)

    return Annotated[int, PlainValidator(check)]


def _check_bool(value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise _fail("true or false", value)
    return bool(value)


#: A boolean (``true``/``false``; not 0/1, not a string).
Bool = Annotated[bool, PlainValidator(_check_bool)]


def choice(*values: Any) -> Any:
    """One of ``values``, of the same type (``1`` is not ``True``, ``"1"`` is not ``1``)."""
    allowed = "one of " + ", ".join(repr(v) for v in values)

    def check(value: Any) -> Any:
        for v in values:
            if type(value) is type(v) and value == v:
                return v
        raise _fail(allowed, value)

    return Annotated[Any, PlainValidator(check)]


def name(what: str = "a non-empty string") -> Any:
    """A non-empty string."""

    def check(value: Any) -> str:
        if not isinstance(value, str) or not value:
            raise _fail(what, value)
        return value

    return Annotated[str, PlainValidator(check)]


def vector(n: int, low: float | None = None, high: float | None = None, *, low_open: bool = False,
           high_open: bool = False, unit: str = "", broadcast: bool = True, nullable: bool = False) -> Any:
    """A tuple of ``n`` finite floats in ``[low, high]``; with ``broadcast`` one number stands for all ``n``."""
    item, item_allowed = real_check(low, high, low_open=low_open, high_open=high_open, unit="")
    bounds = _bounds(low, high, low_open, high_open)
    allowed = (f"{'a finite number or ' if broadcast else ''}a list of {n} finite numbers"
               f"{' ' + bounds if bounds else ''}{' ' + unit if unit else ''}")

    def check(value: Any) -> tuple[float, ...]:
        if broadcast and _is_number(value):
            values = [value] * n
        elif isinstance(value, _SEQUENCE_TYPES) and np.ndim(value) == 1 and len(value) == n:
            values = list(value)
        else:
            raise _fail(allowed, value)
        try:
            return tuple(item(v) for v in values)
        except PydanticCustomError:
            raise _fail(allowed, value) from None

    return Annotated[tuple[float, ...] | None if nullable else tuple[float, ...],
                     PlainValidator(_nullable(check, allowed, nullable))]


def pair(low: float | None = None, high: float | None = None, *, low_open: bool = False, high_open: bool = False,
         unit: str = "") -> Any:
    """Exactly two finite floats in ``[low, high]`` (a list or tuple), as a tuple."""
    return vector(2, low, high, low_open=low_open, high_open=high_open, unit=unit, broadcast=False)


def ranged(low: float | None = None, high: float | None = None, *, low_open: bool = False, high_open: bool = False,
           unit: str = "", integral: bool = False, allow_range: bool = True) -> Any:
    """A number, or a ``[low, high]`` range of them (``low <= high``; equal ends give the number).

    Both in ``[low, high]`` of the field; ``integral`` numbers are integers (not bools or floats).
    ``allow_range=False`` accepts a fixed number only."""
    kind = "an integer" if integral else "a finite number"
    one = _describe(kind, _bounds(low, high, low_open, high_open), unit)
    allowed = one + (" or a [low, high] range of them" if allow_range else " (a fixed value, no range)")

    def item(value: Any) -> float | int:
        return _bounded_number(value, allowed, low, high, low_open, high_open, integral=integral)

    def check(value: Any) -> float | int | tuple:
        if allow_range and isinstance(value, _SEQUENCE_TYPES):
            if np.ndim(value) != 1 or len(value) != 2:
                raise _fail(allowed, value)
            try:
                lo, hi = item(value[0]), item(value[1])
            except PydanticCustomError:
                raise _fail(allowed, value) from None
            if lo > hi:
                raise _fail(f"{allowed} (low <= high)", value)
            return (lo, hi) if lo != hi else lo
        return item(value)

    return Annotated[Any, PlainValidator(check)]


# --- errors ----------------------------------------------------------------------------------------
def validate(model: type[M], data: Any, where: str) -> M:
    """``model`` validated from ``data``; a ``ValueError`` of :func:`format_errors` (prefixed ``where``) if not."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ValueError(format_errors(exc, where, model)) from None


def format_errors(exc: ValidationError, where: str, model: type[BaseModel] | None = None) -> str:
    """One line per error: ``<where>.<field path> <what is wrong and what is allowed>``."""
    lines = [_line(err, where, model) for err in exc.errors(include_url=False)]
    return lines[0] if len(lines) == 1 else f"{len(lines)} errors: " + "; ".join(lines)


def _line(err: Mapping[str, Any], where: str, model: type[BaseModel] | None) -> str:
    loc = tuple(str(p) for p in err["loc"])
    if not where or not loc:
        path = where or ".".join(loc)
    else:  # "WallPolish.path_speed", "scenario 'stress': sensor.force_noise"
        path = f"{where}{'.' if where.isidentifier() else ': '}{'.'.join(loc)}"
    kind, value = err["type"], err.get("input")
    if kind == "config":
        return f"{path} {err['msg']}"
    if kind == "missing":
        return f"{path} is missing (required)"
    if kind == "extra_forbidden":
        allowed = _fields_at(model, loc[:-1])
        return f"{path} is not a known field" + (f"; allowed: {allowed}" if allowed else "")
    if kind in ("model_type", "model_attributes_type", "dict_type", "mapping_type"):
        allowed = _fields_at(model, loc)
        fields = f" of {allowed}" if allowed else ""
        return f"{path} must be a mapping{fields}, got {_show(value)}"
    if kind == "frozen_instance":
        return f"{path} cannot be changed (the configuration is frozen)"
    message = str(err["msg"]).removeprefix("Value error, ").removeprefix("Assertion failed, ")
    if kind == "value_error":  # a model validator's cross-field check: its message names the fields
        return f"{path}: {message}"
    return f"{path}: {message} (got {_show(value)})"


def _fields_at(model: type[BaseModel] | None, loc: tuple[str, ...]) -> list[str] | None:
    """The field names of the sub-model of ``model`` at ``loc``, or ``None`` if there is none."""
    for part in loc:
        if model is None or part not in model.model_fields:
            return None
        candidates = (model.model_fields[part].annotation, *get_args(model.model_fields[part].annotation))
        model = next((c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None)
    return list(model.model_fields) if model is not None else None


__all__ = ["Bool", "StrictModel", "choice", "format_errors", "integer", "name", "pair", "ranged", "real",
           "real_check", "validate", "vector"]
