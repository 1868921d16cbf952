"""The safety guards of a verdict: failures, collisions, clearance, peak force and chattering, each
non-inferior to the reference within a stated margin.

A row is "better" than its reference only if, beside a lower error, none of
these is worse than the reference's by more than its margin. Each guard is a
non-inferiority test on the paired resamples of
:mod:`agents.experiments.study.statistics`: the *harm* is the row's value
minus the reference's (the reference's minus the row's where lower is worse:
clearance), each value the mean over training seeds of the run means (a mean,
not an IQM: a rare bad seed must count), and the guard holds when the
one-sided bootstrap p-value of "harm > margin" is small
(:func:`guard`). The margin is ``max(relative · |reference value|, floor)``:

=================  =========================================  ===========  =====================
guard              per-episode value                          worse when   margin
=================  =========================================  ===========  =====================
failures           1 if the episode ended early, else 0       higher       0.05 (5 points)
collisions         1 if any collision step, else 0            higher       0.05 (5 points)
min_clearance      ``min_clearance`` (m)                      lower        10 % of the reference
force_max          ``force_max`` (N)                          higher       10 % of the reference
chattering         ``chattering`` (N m per physics step)      higher       10 % of the reference
=================  =========================================  ===========  =====================

A guard whose metric the reference does not have (``min_clearance`` where the
task presses on the surface) does not apply.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agents.experiments.study.statistics import Estimate, p_exceeds


@dataclass(frozen=True)
class GuardSpec:
    """One guard: its per-episode ``column``, whether ``higher`` values are worse, and the margin."""

    name: str
    column: str
    higher_is_worse: bool
    relative: float
    floor: float
    unit: str
    scale: float  # display scale from SI

    def margin(self, reference: np.ndarray) -> np.ndarray:
        """The non-inferiority margin (SI units) for reference values ``reference``."""
        return np.maximum(self.relative * np.abs(reference), self.floor)


GUARDS = (
    GuardSpec("failures", "failed", True, 0.0, 0.05, "%", 100.0),
    GuardSpec("collisions", "collided", True, 0.0, 0.05, "%", 100.0),
    GuardSpec("min_clearance", "min_clearance", False, 0.10, 0.0, "mm", 1e3),
    GuardSpec("force_max", "force_max", True, 0.10, 0.0, "N", 1.0),
    GuardSpec("chattering", "chattering", True, 0.10, 0.0, "N m", 1.0),
)
GUARD_NAMES = tuple(g.name for g in GUARDS)


@dataclass(frozen=True)
class GuardResult:
    """A guard on one comparison: the row's and the reference's values, the harm and the p-value of
    "harm > margin" (small: the row is shown non-inferior)."""

    spec: GuardSpec
    row: float
    reference: float
    harm: Estimate
    margin: float
    p: float

    def holds(self, level: float) -> bool:
        return self.p < level


def guard(spec: GuardSpec, row: tuple[float, np.ndarray], reference: tuple[float, np.ndarray]
          ) -> GuardResult | None:
    """The guard ``spec`` from the row's and the reference's ``(point, draws [B])`` (same resamples);
    ``None`` where the reference has no value. A draw whose harm is undefined (NaN) counts as harmful."""
    (rp, rd), (fp, fd) = row, reference
    if np.isnan(fp) or np.all(np.isnan(fd)):
        return None
    sign = 1.0 if spec.higher_is_worse else -1.0
    harm_point, harm_draws = sign * (rp - fp), sign * (np.asarray(rd) - np.asarray(fd))
    excess = np.where(np.isnan(harm_draws), np.inf, harm_draws - spec.margin(np.asarray(fd)))
    harm = Estimate.of(float(np.nan_to_num(harm_point, nan=np.inf)), np.nan_to_num(harm_draws, nan=np.inf))
    return GuardResult(spec, float(rp), float(fp), harm, float(spec.margin(np.asarray(fp))), p_exceeds(excess))


__all__ = ["GUARDS", "GUARD_NAMES", "GuardResult", "GuardSpec", "guard"]
