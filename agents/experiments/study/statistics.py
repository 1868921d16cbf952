"""Paired bootstrap statistics of a study: IQM, ratios, probability of improvement, p-values, Holm.

Every policy of a task runs the same evaluation episodes, so one task's scores
form arrays ``[run, scenario, episode]`` whose episode axis is shared by every
row: agents have one run per training seed, a baseline (no training) one run.
A *run mean* is a run's mean over a scenario's episodes.

* **IQM** (interquartile mean, as ``rliable.metrics.aggregate_iqm``:
  ``scipy.stats.trim_mean(·, 0.25)``) over training seeds of the run means;
  for a baseline, its run mean. In the metric's SI unit.
* **Joint resampling** (:class:`Resampler`): a resample draws the task's
  shared episodes with replacement once — the same episode indices for every
  row, so an agent and its reference are compared on the same episodes in
  every resample (paired) — and each row's training seeds with replacement,
  from a stream of its own (independent trainings). Episode draws are
  multinomial weights over the episodes (the same for every scenario: episode
  ``e`` of each scenario starts from the same reset seed). Resampling both
  factors of this crossed design (training seeds × episodes) is the two-way
  "pigeonhole" bootstrap (Owen 2007, Ann. Appl. Stat. 1(2)), mildly
  conservative: it counts each factor's variance, seed-only resampling would
  leave out the episodes'.
* **Percentile CI**: the 2.5 and 97.5 % empirical quantiles (no
  interpolation, so an infinite draw such as "never matched" stays infinite)
  of a statistic over the resamples (:class:`Estimate`); one-sided bootstrap **p-values**
  ``(1 + #{draws on the null side}) / (B + 1)`` (:func:`p_not_below`,
  :func:`p_not_above`, :func:`p_exceeds`): the smallest possible is
  ``1 / (B + 1)``.
* **Holm–Bonferroni** (:func:`holm`, ``statsmodels``' step-down) corrects a
  family of p-values for the number of claims.

All draws come from ``numpy.random.default_rng`` seeded by the caller's seed
and the names of the task and row (CRC-32), so numbers do not depend on the
order in which rows are analysed and are the same on every machine.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

#: Two-sided level of every confidence interval and of the familywise error of the verdicts.
ALPHA = 0.05
#: Fraction trimmed from each end by the interquartile mean.
TRIM = 0.25


def iqm(x: np.ndarray, axis: int) -> np.ndarray:
    """Interquartile mean along ``axis`` (``scipy.stats.trim_mean(x, 0.25)``, rliable's IQM)."""
    from scipy.stats import trim_mean

    return np.asarray(trim_mean(x, TRIM, axis=axis))


@dataclass(frozen=True)
class Estimate:
    """A point estimate, its 95 % percentile-bootstrap CI and the draws it came from (same unit)."""

    value: float
    low: float
    high: float
    draws: np.ndarray = field(repr=False, compare=False)

    @classmethod
    def of(cls, value: float, draws: np.ndarray) -> Estimate:
        """The estimate of ``value`` with the CI of its bootstrap ``draws`` (may hold ``inf``, not NaN)."""
        draws = np.asarray(draws, dtype=float)
        if np.isnan(draws).any() or math.isnan(value):
            raise ValueError("a bootstrap statistic must not be NaN (0/0 or a missing value)")
        low, high = np.quantile(draws, [ALPHA / 2, 1 - ALPHA / 2], method="inverted_cdf")
        return cls(float(value), float(low), float(high), draws)

    def text(self, scale: float = 1.0, digits: int = 3) -> str:
        """``value [low, high]`` in ``scale`` units (e.g. 1e3 for mm)."""
        return f"{fmt(self.value * scale, digits)} [{fmt(self.low * scale, digits)}, {fmt(self.high * scale, digits)}]"


def fmt(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits; ``∞`` and ``n/a`` for non-finite values."""
    if math.isnan(x):
        return "n/a"
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    return f"{x:.{digits}g}"


def _stream(seed: int, *names: str) -> np.random.Generator:
    return np.random.default_rng([seed, *(zlib.crc32(n.encode()) for n in names)])


class Resampler:
    """``reps`` joint resamples of one task's shared episodes and of each row's training seeds."""

    def __init__(self, n_episodes: int, reps: int, seed: int, task: str) -> None:
        if n_episodes < 1 or reps < 1:
            raise ValueError(f"a resampler needs >= 1 episode and >= 1 resample, got {n_episodes}, {reps}")
        self.reps, self.seed, self.task = reps, seed, task
        counts = _stream(seed, task, "episodes").multinomial(n_episodes, np.full(n_episodes, 1 / n_episodes),
                                                             size=reps)
        self.weights = counts / n_episodes  # [B, E], each row sums to 1

    def seed_indices(self, row: str, runs: int) -> np.ndarray:
        """``[B, runs]`` indices of ``row``'s training seeds (all 0 for a one-run baseline)."""
        if runs == 1:
            return np.zeros((self.reps, 1), dtype=int)
        return _stream(self.seed, self.task, "seeds", row).integers(0, runs, size=(self.reps, runs))

    def run_means(self, row: str, values: np.ndarray) -> np.ndarray:
        """``[B, run, scenario]`` resampled run means of ``values [run, scenario, episode]`` (NaN-aware:
        a run mean over the episodes that have a value; NaN where none has)."""
        values = np.asarray(values, dtype=float)
        if values.ndim != 3 or values.shape[2] != self.weights.shape[1]:
            raise ValueError(f"{row}: values must be [run, scenario, {self.weights.shape[1]} episodes], got "
                             f"{values.shape}")
        present = ~np.isnan(values)
        num = np.einsum("ske,be->bsk", np.where(present, values, 0.0), self.weights)
        den = np.einsum("ske,be->bsk", present.astype(float), self.weights)
        with np.errstate(invalid="ignore"):  # 0 / 0 where no drawn episode has a value (num is 0 where den is)
            means = num / den
        means[den == 0] = np.nan
        picks = self.seed_indices(row, values.shape[0])
        return np.take_along_axis(means, picks[:, :, None], axis=1)


def run_means(values: np.ndarray) -> np.ndarray:
    """``[run, scenario]`` run means of ``values [run, scenario, episode]`` (NaN-aware; NaN where no
    episode has a value)."""
    values = np.asarray(values, dtype=float)
    present = ~np.isnan(values)
    count = present.sum(axis=2)
    with np.errstate(invalid="ignore"):  # 0 / 0 where no episode has a value
        out = np.where(present, values, 0.0).sum(axis=2) / count
    out[count == 0] = np.nan
    return out


def wins(row: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``[run, scenario, episode]``: 1 where ``row``'s error is below the one-run ``reference``'s on the same
    episode, 0.5 on a tie, 0 above (the paired probability of improvement, ties counted half)."""
    row, reference = np.asarray(row, dtype=float), np.asarray(reference, dtype=float)
    if reference.shape[0] != 1 or reference.shape[1:] != row.shape[1:]:
        raise ValueError(f"the reference must be one run on the same episodes: {row.shape} vs {reference.shape}")
    return (row < reference).astype(float) + 0.5 * (row == reference)


def ratio(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a / b`` elementwise with ``0 / 0 = 1`` (two perfect scores) and ``a / 0 = inf``."""
    a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    with np.errstate(invalid="ignore", divide="ignore"):
        out = a / b
    return np.where((a == 0) & (b == 0), 1.0, out)


def geometric_mean(x: np.ndarray, axis: int) -> np.ndarray:
    """Geometric mean along ``axis`` (``exp`` of the mean ``log``; 0 and ``inf`` propagate)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.exp(np.mean(np.log(x), axis=axis))


def p_not_below(draws: np.ndarray, bound: float) -> float:
    """One-sided bootstrap p-value of "the statistic is below ``bound``" (H0: it is ≥ ``bound``)."""
    draws = np.asarray(draws)
    return float((1 + np.count_nonzero(draws >= bound)) / (len(draws) + 1))


def p_not_above(draws: np.ndarray, bound: float) -> float:
    """One-sided bootstrap p-value of "the statistic is above ``bound``" (H0: it is ≤ ``bound``)."""
    draws = np.asarray(draws)
    return float((1 + np.count_nonzero(draws <= bound)) / (len(draws) + 1))


def p_exceeds(excess: np.ndarray) -> float:
    """One-sided bootstrap p-value of "``excess`` ≤ 0" (H0: it is > 0; a tie at 0 counts for H1)."""
    excess = np.asarray(excess)
    return float((1 + np.count_nonzero(excess > 0)) / (len(excess) + 1))


def holm(p_values: Sequence[float], alpha: float = ALPHA) -> tuple[np.ndarray, np.ndarray]:
    """Holm–Bonferroni step-down (``statsmodels.stats.multitest.multipletests``): ``(reject, adjusted p)``."""
    from statsmodels.stats.multitest import multipletests

    p = np.asarray(p_values, dtype=float)
    if p.size == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    reject, adjusted, _, _ = multipletests(p, alpha=alpha, method="holm")
    return reject, adjusted


def smallest_p(reps: int) -> float:
    """The smallest two-sided bootstrap p-value ``reps`` resamples can give: ``2 / (B + 1)``."""
    return 2.0 / (reps + 1)


__all__ = ["ALPHA", "Estimate", "Resampler", "fmt", "geometric_mean", "holm", "iqm", "p_exceeds", "p_not_above",
           "p_not_below", "ratio", "run_means", "smallest_p", "wins"]
