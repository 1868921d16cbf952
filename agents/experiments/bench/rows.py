"""One benchmark figure (:class:`Row`, the CSV's columns) and the median over repeats."""

from __future__ import annotations

import statistics
from collections.abc import Callable
from dataclasses import dataclass

#: The CSV's columns (``value`` is the median over ``repeats``).
COLUMNS = ("group", "name", "task", "metric", "value", "unit", "repeats")


@dataclass
class Row:
    """One figure: what was measured (``group``, ``name``, ``task``, ``metric``), its value and unit."""

    group: str
    name: str
    task: str
    metric: str
    value: float
    unit: str
    repeats: int


def median_of(repeats: int, fn: Callable[..., float], *args: object, **kwargs: object) -> float:
    """Median of ``repeats`` calls ``fn(*args, **kwargs)`` (each returns one measurement)."""
    return statistics.median(fn(*args, **kwargs) for _ in range(repeats))


__all__ = ["COLUMNS", "Row", "median_of"]
