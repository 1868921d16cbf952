"""The study's primary numbers: per task, scenario and row the error, the failure rate, the safety
metrics and the paired comparison with each reference; the same across the held-out scenarios.

A *cell* is one row on one scenario (or on the held-out scenarios together):
its headline error (IQM over training seeds of the run means, SI unit), its
failure rate and its safety means, each with a 95 % CI from the task's joint
resamples (:class:`~agents.experiments.study.statistics.Resampler`). A
*comparison* is a cell against a reference row
(:mod:`~agents.experiments.study.references`) on the same resamples:

* the ratio of the errors (for the held-out scenarios together: the
  geometric mean of the per-scenario ratios, which no small denominator can
  dominate: a 10× on one scenario and a 0.1× on another average to 1×);
* the paired probability of improvement: the fraction of (training seed,
  shared episode) pairs on which the row's error is below the reference's,
  ties counted half (averaged over the scenarios);
* the safety guards (:mod:`~agents.experiments.study.safety`);
* two one-sided p-values: ``p_better`` of "ratio < 1 and every guard within
  its margin" (an intersection-union test: the largest of the component
  p-values) and ``p_worse`` of "ratio > 1"; the comparison's p-value is twice
  the smaller, in the direction of its point estimate.

Agent rows' comparisons are the study's claims: :func:`decide` corrects them
together (Holm–Bonferroni) and gives each its verdict ``better``, ``worse``
or ``unresolved``. Baseline rows' comparisons are descriptive (no verdict).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from agents.experiments.study.safety import GUARDS, GuardResult, guard
from agents.experiments.study.statistics import (
    ALPHA,
    Estimate,
    Resampler,
    geometric_mean,
    holm,
    iqm,
    p_not_above,
    p_not_below,
    ratio,
    run_means,
    wins,
)
from agents.experiments.study.tables import TaskRows

#: The name of the held-out aggregate "scenario".
HELD_OUT = "held-out (geometric mean)"
#: The pair of statistics every quantity is kept as: the point ``[scenario]`` and the draws ``[B, scenario]``.
Stat = tuple[np.ndarray, np.ndarray]


class TaskStats:
    """Cached point estimates and joint resamples of one task's rows (see the module docstring)."""

    def __init__(self, data: TaskRows, reps: int, seed: int) -> None:
        self.data = data
        self.resampler = Resampler(len(data.episodes), reps, seed, data.task)
        self._cache: dict[tuple[str, ...], Stat] = {}

    def _means(self, row: str, column: str, values: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        v = self.data.of(row, column) if values is None else values
        return run_means(v), self.resampler.run_means(row, v)

    def error(self, row: str) -> Stat:
        """IQM over training seeds of the run means of the score, ``[K]`` and ``[B, K]``."""
        key = ("error", row)
        if key not in self._cache:
            point, draws = self._means(row, "score")
            self._cache[key] = (iqm(point, 0), iqm(draws, 1))
        return self._cache[key]

    def mean(self, row: str, column: str) -> Stat:
        """Mean over training seeds of the run means of ``column`` (NaN where no episode has a value)."""
        key = ("mean", row, column)
        if key not in self._cache:
            point, draws = self._means(row, column)
            self._cache[key] = (_nanmean(point, 0), _nanmean(draws, 1))
        return self._cache[key]

    def improvement(self, row: str, reference: str) -> Stat:
        """Paired probability that ``row``'s error is below ``reference``'s (ties half), per scenario."""
        key = ("improve", row, reference)
        if key not in self._cache:
            w = wins(self.data.of(row), self.data.of(reference))
            point, draws = self._means(row, "score", w)
            self._cache[key] = (point.mean(axis=0), draws.mean(axis=1))
        return self._cache[key]


def _nanmean(x: np.ndarray, axis: int) -> np.ndarray:
    """``np.nanmean`` without the warning for an all-NaN slice (its NaN is the answer: no value)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(x, axis=axis)


def _over(stat: Stat, ks: list[int], how: str) -> tuple[float, np.ndarray]:
    """A statistic over scenario indices ``ks``: one scenario as is, several by ``how`` (``mean`` or ``gmean``)."""
    point, draws = stat
    if how == "gmean":
        return float(geometric_mean(point[ks], 0)), geometric_mean(draws[:, ks], 1)
    return float(_nanmean(point[ks], 0)), _nanmean(draws[:, ks], 1)


@dataclass
class Comparison:
    """A cell against one reference (see the module docstring); ``claim`` marks a counted claim."""

    reference: str
    ratio: Estimate
    improvement: Estimate | None
    guards: list[GuardResult]
    p_ratio: float  # two-sided, of the ratio alone
    p: float  # two-sided, of the claim in the point estimate's direction (guards included for "better")
    claim: bool
    p_adjusted: float = float("nan")
    verdict: str = ""

    @property
    def direction(self) -> str:
        return "better" if self.ratio.value < 1 else "worse"


@dataclass
class Cell:
    """One row on one scenario (``scenario``) or on the held-out scenarios together (:data:`HELD_OUT`)."""

    task: str
    scenario: str
    group: str
    row: str
    seeds: int
    error: Estimate
    failures: Estimate
    safety: dict[str, Estimate]
    comparisons: dict[str, Comparison] = field(default_factory=dict)  # by reference kind: prior, best


def _estimate(stat: Stat, ks: list[int], how: str = "mean") -> Estimate:
    """The estimate over ``ks``; NaN throughout where the metric does not apply, and the CI of the draws
    that have a value where a few resamples drew no episode with one."""
    value, draws = _over(stat, ks, how)
    if np.isnan(value):
        return Estimate(float("nan"), float("nan"), float("nan"), draws)
    return Estimate.of(value, draws[~np.isnan(draws)])


def compare(stats: TaskStats, row: str, reference: str, ks: list[int], claim: bool) -> Comparison:
    """``row`` against ``reference`` on scenario indices ``ks`` (several: the geometric mean of ratios)."""
    ra, rb = stats.error(row), stats.error(reference)
    per_scenario = (ratio(ra[0], rb[0]), ratio(ra[1], rb[1]))
    value, draws = _over(per_scenario, ks, "gmean")
    r = Estimate.of(value, draws)
    improvement = None
    if stats.data.of(reference).shape[0] == 1:
        improvement = Estimate.of(*_over(stats.improvement(row, reference), ks, "mean"))
    guards = [g for spec in GUARDS if (g := guard(spec, _over(stats.mean(row, spec.column), ks, "mean"),
                                                  _over(stats.mean(reference, spec.column), ks, "mean")))]
    p_below, p_above = p_not_below(draws, 1.0), p_not_above(draws, 1.0)
    p_better = max([p_below] + [g.p for g in guards])
    p = min(1.0, 2 * (p_better if r.value < 1 else p_above))
    return Comparison(reference, r, improvement, guards, min(1.0, 2 * min(p_below, p_above)), p, claim)


def cell(stats: TaskStats, row: str, scenario: str, references: dict[str, str], claim: bool) -> Cell:
    """The cell of ``row`` on ``scenario`` (or :data:`HELD_OUT`) with its comparisons to ``references``
    (``{kind: row}``; the row itself is skipped)."""
    data = stats.data
    if scenario == HELD_OUT:
        ks, group = [data.scenarios.index(s) for s in data.groups["held_out"]], "held_out"
    else:
        ks = [data.scenarios.index(scenario)]
        group = next(g for g, names in data.groups.items() if scenario in names)
    error = _estimate(stats.error(row), ks, "gmean" if scenario == HELD_OUT else "mean")
    safety = {spec.name: _estimate(stats.mean(row, spec.column), ks) for spec in GUARDS}
    out = Cell(data.task, scenario, group, row, data.of(row).shape[0], error, safety.pop("failures"), safety)
    for kind, reference in references.items():
        if reference != row and reference in data.values:
            out.comparisons[kind] = compare(stats, row, reference, ks, claim)
    return out


def decide(cells: list[Cell], alpha: float = ALPHA) -> int:
    """Holm–Bonferroni over every claimed comparison of ``cells``; sets each one's adjusted p-value and
    verdict; returns the number of claims."""
    claims = [c for cell_ in cells for c in cell_.comparisons.values() if c.claim]
    reject, adjusted = holm([c.p for c in claims], alpha)
    for c, rej, adj in zip(claims, reject, adjusted, strict=True):
        c.p_adjusted = float(adj)
        c.verdict = c.direction if rej else "unresolved"
    return len(claims)


def why_unresolved(c: Comparison, alpha: float = ALPHA) -> str:
    """A short reason for an unresolved verdict: the ratio's CI, or the guards a lower error failed."""
    if c.ratio.high < 1:
        failing = [g.spec.name for g in c.guards if not g.holds(alpha)]
        if failing:
            return "lower error, but not shown within the margin: " + ", ".join(failing)
        return "95 % CI below 1, not after the Holm correction"
    if c.ratio.low > 1:
        return "95 % CI above 1, not after the Holm correction"
    return "the 95 % CI includes 1"


__all__ = ["HELD_OUT", "Cell", "Comparison", "TaskStats", "cell", "compare", "decide", "why_unresolved"]
