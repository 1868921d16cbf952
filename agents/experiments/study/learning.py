"""Learning curves: the error on the curve episodes against env steps, with bands over training seeds,
the steps each agent needs to match a reference, and whether it was still improving at the end.

Every trial is evaluated every ``curve_interval`` env steps on the same curve
episodes (the training distribution on fixed reset seeds), and every baseline
row once on the same episodes (step 0 rows of ``curves.csv``). Per agent row
the curve is the IQM over training seeds of the run means (mean over the
curve episodes) at each step; its 95 % band comes from joint resamples of the
training seeds and the curve episodes (the reference's level is resampled on
the same episodes: paired).

* **Steps to match** a reference (:func:`steps_to_match`): the first curve
  step from which the curve stays at or below ``(1 + TOLERANCE)`` times the
  reference's level to the end of the budget; ``inf`` ("not within the
  budget") where its last point is above. Point and 95 % CI from the same
  resamples (a CI bound of ``inf``: fewer than 97.5 % of the resamples match).
* **End slope** (:func:`end_slope`): the least-squares slope of the curve over
  its last :func:`window` points, as the relative change of the error across
  that window (``slope · window length / final error``); "still improving"
  where its 95 % CI lies below ``-SLOPE_MARGIN`` (the error fell by more than
  1 % across the window: more budget would likely have lowered it), "rising"
  where it lies above ``+SLOPE_MARGIN``, else "flat".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from agents.experiments.study.statistics import Estimate, Resampler, iqm, run_means

#: Relative tolerance of "matching" a reference's error on the curve episodes.
TOLERANCE = 0.05
#: Smallest number of final curve points the end slope is fitted on.
MIN_WINDOW = 3
#: Relative change of the error across the end window below which a curve counts as flat.
SLOPE_MARGIN = 0.01


@dataclass
class Curves:
    """One task's curve arrays: ``agents[row]`` is ``[run, step, episode]`` on ``steps``; ``levels[row]``
    is a baseline's ``[1, 1, episode]``."""

    task: str
    steps: dict[str, np.ndarray]
    agents: dict[str, np.ndarray]
    levels: dict[str, np.ndarray]
    incomplete: list[str]


def task_curves(curves: pd.DataFrame, task: str, episodes: int) -> Curves:
    """The curve arrays of ``task`` from ``curves.csv`` rows with ``row``, ``run`` and ``score`` (runs that
    lack a step or an episode of their row are left out and listed)."""
    out = Curves(task, {}, {}, {}, [])
    if curves.empty:
        return out
    df = curves[curves["task"] == task]
    for row, g in df[df["policy_kind"] == "baseline"].groupby("row"):
        level = np.full(episodes, np.nan)
        level[g["episode"].to_numpy(dtype=int)] = g["score"].to_numpy(dtype=float)
        if np.isnan(level).any():
            out.incomplete.append(f"{row}: {int(np.isnan(level).sum())} curve episodes missing")
            continue
        out.levels[row] = level[None, None, :]
    for row, g in df[df["policy_kind"] == "agent"].groupby("row"):
        steps = np.array(sorted(g["step"].unique()), dtype=float)
        runs = []
        for run, r in g.groupby("run"):
            cube = np.full((len(steps), episodes), np.nan)
            cube[np.searchsorted(steps, r["step"].to_numpy(dtype=float)), r["episode"].to_numpy(dtype=int)] = \
                r["score"].to_numpy(dtype=float)
            if np.isnan(cube).any():
                out.incomplete.append(f"{row} run {run}: curve incomplete ({int(np.isnan(cube).sum())} of "
                                      f"{cube.size} points missing)")
                continue
            runs.append(cube)
        if runs:
            out.steps[row], out.agents[row] = steps, np.stack(runs)
    return out


def window(n_points: int) -> int:
    """The number of final curve points the end slope is fitted on: a quarter of them, at least 3."""
    return min(n_points, max(MIN_WINDOW, int(np.ceil(n_points / 4))))


def match_steps(curve: np.ndarray, level: np.ndarray, steps: np.ndarray, tolerance: float = TOLERANCE
                ) -> np.ndarray:
    """Per leading index, the first of ``steps`` from which ``curve [..., T]`` stays at or below
    ``(1 + tolerance) · level [...]`` to the end; ``inf`` where the last point is above."""
    matched = curve <= (1 + tolerance) * np.asarray(level)[..., None]
    stays = np.flip(np.logical_and.accumulate(np.flip(matched, -1), axis=-1), -1)
    first = np.argmax(stays, axis=-1)
    return np.where(stays[..., -1], steps[first], np.inf)


@dataclass
class CurveStats:
    """One agent row's curve: the IQM at each step with its band (``table``), and its resampled draws."""

    row: str
    steps: np.ndarray
    table: pd.DataFrame  # step, iqm, low, high, seeds
    point: np.ndarray  # [T]
    draws: np.ndarray  # [B, T]


class CurveAnalysis:
    """Joint resamples of one task's curve episodes and training seeds (see the module docstring)."""

    def __init__(self, curves: Curves, episodes: int, reps: int, seed: int) -> None:
        self.curves = curves
        self.resampler = Resampler(episodes, reps, seed, f"{curves.task}/curves")
        self._curves: dict[str, CurveStats] = {}

    def curve(self, row: str) -> CurveStats:
        """``row``'s curve and band (cached)."""
        if row not in self._curves:
            self._curves[row] = self._curve(row)
        return self._curves[row]

    def _curve(self, row: str) -> CurveStats:
        values = self.curves.agents[row]
        point, draws = iqm(run_means(values), 0), iqm(self.resampler.run_means(row, values), 1)
        low, high = np.quantile(draws, [0.025, 0.975], axis=0, method="inverted_cdf")
        table = pd.DataFrame({"step": self.curves.steps[row].astype(int), "iqm": point, "low": low, "high": high,
                              "seeds": values.shape[0]})
        return CurveStats(row, self.curves.steps[row], table, point, draws)

    def level(self, reference: str) -> tuple[float, np.ndarray]:
        """A baseline's mean score on the curve episodes, and its draws on the same resamples."""
        values = self.curves.levels[reference]
        return float(run_means(values)[0, 0]), self.resampler.run_means(reference, values)[:, 0, 0]

    def steps_to_match(self, row: str, reference: str) -> Estimate:
        """Env steps until ``row``'s curve matches ``reference`` (see the module docstring)."""
        c = self.curve(row)
        value, draws = self.level(reference)
        point = float(match_steps(c.point, np.array(value), c.steps))
        return Estimate.of(point, match_steps(c.draws, draws, c.steps))

    def end_slope(self, row: str) -> Estimate:
        """Relative change of the error over the curve's last :func:`window` points (negative: falling)."""
        c = self.curve(row)
        k = window(len(c.steps))
        x = c.steps[-k:]
        span = x[-1] - x[0]

        def relative(y: np.ndarray) -> np.ndarray:  # y [T, n]
            slope = np.polyfit(x, y[-k:], 1)[0]
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.where(y[-1] > 0, slope * span / y[-1], 0.0)
        if k < 2 or span <= 0:
            return Estimate(float("nan"), float("nan"), float("nan"), np.zeros(0))
        return Estimate.of(float(relative(c.point[:, None])[0]), relative(c.draws.T))


def still_improving(slope: Estimate) -> str:
    """``still improving`` (CI below ``-SLOPE_MARGIN``), ``rising`` (above ``+SLOPE_MARGIN``) or ``flat``."""
    if np.isnan(slope.value):
        return "too few points"
    if slope.high < -SLOPE_MARGIN:
        return "still improving"
    if slope.low > SLOPE_MARGIN:
        return "rising"
    return "flat"


__all__ = ["SLOPE_MARGIN", "TOLERANCE", "CurveAnalysis", "CurveStats", "Curves", "match_steps", "still_improving",
           "task_curves", "window"]
