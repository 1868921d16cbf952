"""The score of an evaluation episode on the study's headline metric: lower is better, failures worst.

An episode that ran to its time limit scores its headline error capped at the
task's ``failure_value``; one that ended early (any termination but
``time_limit``: collision, force limit, unstable, workspace, joint limit …) or
whose metric is missing scores ``failure_value`` itself. With
``failure_value`` set to the task's own termination limit (the force limit,
the workspace limit), no surviving episode reaches it, so a failure can never
beat a survivor; the cap only makes that hold by construction.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

#: The termination value of an episode that ran to the end.
SURVIVED = "time_limit"


def is_failure(termination: str) -> bool:
    """True for an episode that ended before its time limit."""
    return termination != SURVIVED


def episode_score(value: float | None, termination: str, cap: float) -> float:
    """The score of one episode (see the module docstring)."""
    if is_failure(termination) or value is None or not math.isfinite(float(value)):
        return float(cap)
    return min(float(value), float(cap))


def scores(rows: Iterable[Mapping[str, Any]], headline: str, cap: float) -> np.ndarray:
    """The scores of result rows (each with ``headline`` and ``termination``)."""
    return np.array([episode_score(r.get(headline), str(r["termination"]), cap) for r in rows], dtype=float)


__all__ = ["SURVIVED", "episode_score", "is_failure", "scores"]
