"""Verdict rules: how a measured value becomes ``reproduced``, ``partly`` or ``not``.

Each rule is a small frozen object with ``verdict(value)``, the ``label``
shown in REPORT.md's rule column and a class-level ``DESCRIPTION`` (the
"Verdict rules" section is made of these, :data:`RULE_KINDS` in order). A
rule is applied to each simulation's measurement separately; a missing or
non-finite value is ``not`` (``n/a`` for :class:`AllLower`, whose runs may not
exist in a simulation). :func:`overall` combines the per-simulation verdicts
(:data:`OVERALL_RULE`) and :func:`gap` names the step at which they change.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np

from constrained_envs.model.params import THETA_NAMES

REP, PART, NOT = "reproduced", "partly", "not"
NA = "n/a"
#: The simulations whose verdicts make a row's overall verdict (ideal_euler is the diagnostic).
VERDICT_SIMS = ("ideal_rk4", "pybullet")
#: The steps between neighbouring simulations and the gap each isolates.
GAP_STEPS = (("ideal_rk4", "ideal_euler", "integration"), ("ideal_euler", "pybullet", "contact/sensing"))
#: Estimates that moved less than this (|θ̂_end − θ̂_0|) have a zero regressor column and are not judged.
MOVED = 1e-6

OVERALL_RULE = (
    "Overall verdict of a row, from the ideal-RK4 run (the continuous-time system the papers' claims are about) "
    "and the PyBullet run (the benchmark): reproduced if both reproduce, not if neither reproduces nor partly "
    "reproduces, else partly. The ideal-Euler run is the diagnostic between them: it has the ideal contact and "
    "force of ideal-RK4 and the first-order integration of PyBullet, so the gap column names the step at which "
    "the verdict changes — `integration` (ideal-RK4 → ideal-Euler) and/or `contact/sensing` (ideal-Euler → "
    "PyBullet). The reason column is filled (per claim, the likely cause) only when the overall verdict is not "
    "\"reproduced\". No measured number or verdict is written by hand: all come from the runs."
)
#: What the rule column's ``; completed run`` means.
COMPLETED_RULE = ("`; completed run` after a rule: a run that diverged or ended on a termination fails the "
                  "claim (verdict not), whatever its numbers.")


class Rule(Protocol):
    """A verdict rule: ``verdict(value)`` of a measured value, and its ``label`` in the rule column."""

    @property
    def label(self) -> str: ...

    def verdict(self, value: Any) -> str: ...


def finite(value: Any) -> bool:
    return value is not None and math.isfinite(value)


@dataclass(frozen=True)
class Factor:
    """Measured ``m`` within a factor of the paper's ``paper``."""

    paper: float
    detail: str = ""
    DESCRIPTION: ClassVar[str] = ("measured vs a paper number, ratio r = max(m/p, p/m): r ≤ 2 ⇒ reproduced, "
                                  "r ≤ 5 ⇒ partly, else not.")

    @property
    def label(self) -> str:
        return "factor" + (f" ({self.detail})" if self.detail else "")

    def verdict(self, m: float | None) -> str:
        if not finite(m) or m <= 0:
            return NOT
        r = max(m / self.paper, self.paper / m)
        return REP if r <= 2 else PART if r <= 5 else NOT


@dataclass(frozen=True)
class Ordering:
    """Values strictly decreasing in the paper's order."""

    label: ClassVar[str] = "ordering"
    DESCRIPTION: ClassVar[str] = "strictly decreasing in the paper's order ⇒ reproduced, else not."

    def verdict(self, values: Sequence[float | None] | None) -> str:
        if values is None or not all(finite(v) for v in values):
            return NOT
        return REP if all(a > b for a, b in zip(values, values[1:])) else NOT


@dataclass(frozen=True)
class Below:
    """A value the paper calls ≈ 0 or small, against ``threshold`` (shown as ``shown``)."""

    threshold: float
    shown: str
    DESCRIPTION: ClassVar[str] = ("a value the paper calls ≈ 0 or small against a threshold T (documented per "
                                  "claim): ≤ T ⇒ reproduced, ≤ 10 T ⇒ partly, else not.")

    @property
    def label(self) -> str:
        return f"below {self.shown}"

    def verdict(self, m: float | None) -> str:
        if not finite(m):
            return NOT
        return REP if m <= self.threshold else PART if m <= 10 * self.threshold else NOT


@dataclass(frozen=True)
class RatioAtLeast:
    """A ratio the SPEC's reference reports (≥ ``ratio``)."""

    ratio: float
    DESCRIPTION: ClassVar[str] = ("a ratio the SPEC's reference reports (≥ R): ≥ R ⇒ reproduced, ≥ R/10 ⇒ partly, "
                                  "else not.")

    @property
    def label(self) -> str:
        return f"ratio ≥ {self.ratio:g}"

    def verdict(self, m: float | None) -> str:
        if not finite(m):
            return NOT
        return REP if m >= self.ratio else PART if m >= self.ratio / 10 else NOT


def _moved_errors(d: Mapping[str, Any] | None) -> tuple[np.ndarray, np.ndarray, np.ndarray] | str:
    """(errors at start, errors at end, mask of estimates that moved), or why the estimates cannot be judged."""
    if not d or "theta_err_start" not in d:
        return "no estimates"
    s, e = np.array(d["theta_err_start"]), np.array(d["theta_err_end"])
    moved = np.abs(np.array(d["theta_hat_end"]) - np.array(d["theta_hat_start"])) > MOVED
    if not np.any(moved) or not np.all(np.isfinite(e)):
        return "estimates did not move / not finite"
    return s, e, moved


def estimate_change(d: Mapping[str, Any] | None) -> str:
    """``Σ|θ̂−θ| a → b (names)`` over the estimates that moved (the measured text of :class:`Converge`)."""
    got = _moved_errors(d)
    if isinstance(got, str):
        return got
    s, e, moved = got
    names = [n for n, m in zip(THETA_NAMES, moved) if m]
    return f"Σ|θ̂−θ| {s[moved].sum():.3g} → {e[moved].sum():.3g} ({', '.join(names)})"


@dataclass(frozen=True)
class Converge:
    """Parameter estimates converge toward the true parameters (value: a run's derived numbers)."""

    label: ClassVar[str] = "converge"
    DESCRIPTION: ClassVar[str] = (
        f"parameter estimates: only parameters whose estimate moved (|θ̂_end − θ̂_0| > {MOVED:g}; the others have "
        "a zero regressor column, e.g. the gravity parameters at g = 0) count; every one's error |θ̂ − θ| down "
        "by ≥ 50 % ⇒ reproduced, the summed error down ⇒ partly, else not.")

    def verdict(self, d: Mapping[str, Any] | None) -> str:
        got = _moved_errors(d)
        if isinstance(got, str):
            return NOT
        s, e, moved = got
        if np.all(e[moved] <= 0.5 * s[moved]):
            return REP
        return PART if e[moved].sum() < s[moved].sum() else NOT


@dataclass(frozen=True)
class ConvergesBy:
    """Position and force errors small at ``time`` (value: the run's derived numbers).

    Bounds: ``fraction`` of the initial position error and of ``force_scale`` (N).
    """

    time: float
    fraction: float
    force_scale: float
    DESCRIPTION: ClassVar[str] = (
        "convergence within a few seconds (WallPolish), rule `converge (t, f)`: at t, |Δz| ≤ f·|Δz(0)| and "
        "|Δf| ≤ f·(the mean desired force) ⇒ reproduced; the final values inside these bounds ⇒ partly; else not.")

    @property
    def label(self) -> str:
        return f"converge ({self.time:g} s, {100 * self.fraction:g} %)"

    def verdict(self, d: Mapping[str, Any] | None) -> str:
        if not d:
            return NOT
        zt, ft = self.fraction * d["dz0"], self.fraction * self.force_scale
        if d.get(f"dz_{self.time:g}s", math.inf) <= zt and d.get(f"df_{self.time:g}s", math.inf) <= ft:
            return REP
        return PART if d["dz_final"] <= zt and d["df_final"] <= ft else NOT


@dataclass(frozen=True)
class AllLower:
    """Every compared error lower in the second run (value: one bool per error, ``None``: runs missing)."""

    label: ClassVar[str] = "all lower / some / none"
    DESCRIPTION: ClassVar[str] = ("errors of two runs compared (which: per claim): all lower in the second ⇒ "
                                  "reproduced, some ⇒ partly, none ⇒ not; n/a where the runs do not exist.")

    def verdict(self, better: Sequence[bool] | None) -> str:
        if better is None:
            return NA
        return REP if all(better) else PART if any(better) else NOT


@dataclass(frozen=True)
class Toward:
    """An estimate moves toward its true value ``true`` (value: (start, end))."""

    symbol: str
    true: float
    DESCRIPTION: ClassVar[str] = ("an estimate closer to its true value at the end than at the start ⇒ reproduced, "
                                  "else not.")

    @property
    def label(self) -> str:
        return f"|{self.symbol}_end−{self.true:g}| < |{self.symbol}_0−{self.true:g}|"

    def verdict(self, start_end: tuple[float, float] | None) -> str:
        if start_end is None:
            return NOT
        start, end = start_end
        return REP if abs(end - self.true) < abs(start - self.true) else NOT


@dataclass(frozen=True)
class NeverCollides:
    """No collision step (value: the run's ``collision_steps``)."""

    label: ClassVar[str] = "0 collision steps"
    DESCRIPTION: ClassVar[str] = "collisions: \"never collides\" ⇒ reproduced iff 0 collision steps."

    def verdict(self, steps: float | None) -> str:
        return REP if steps is not None and steps == 0 else NOT


@dataclass(frozen=True)
class CollidesAt:
    """Collides first at about the paper's ``time`` (value: the first collision time, ``None``: never)."""

    time: float
    label: ClassVar[str] = "collides; time within ×2"
    DESCRIPTION: ClassVar[str] = ("collisions: \"collides at t_p\" ⇒ reproduced if it collides with the first time "
                                  "within a factor 2 of t_p, partly if it collides at another time, not if it "
                                  "never does.")

    def verdict(self, first: float | None) -> str:
        if first is None:
            return NOT
        return REP if Factor(self.time).verdict(first) == REP else PART


@dataclass(frozen=True)
class DoesNotComplete:
    """The run fails: it diverges or ends on a termination (value: whether it completed)."""

    label: ClassVar[str] = "reproduced iff the run does not complete"
    DESCRIPTION: ClassVar[str] = "a statement that a run diverges ⇒ reproduced iff it does not complete."

    def verdict(self, completed: bool | None) -> str:
        return REP if completed is False else NOT


#: Every rule kind, in the order of REPORT.md's "Verdict rules" section.
RULE_KINDS = (Factor, Ordering, Below, RatioAtLeast, Converge, ConvergesBy, AllLower, Toward, NeverCollides,
              CollidesAt, DoesNotComplete)
#: The name of each rule kind in that section.
RULE_NAMES = {Factor: "factor", Ordering: "ordering", Below: "below", RatioAtLeast: "ratio_at_least",
              Converge: "converge", ConvergesBy: "converges_by", AllLower: "all_lower", Toward: "toward",
              NeverCollides: "never_collides", CollidesAt: "collides_at", DoesNotComplete: "does_not_complete"}


def overall(verdicts: Mapping[str, str]) -> str:
    """The overall verdict from those of :data:`VERDICT_SIMS` (see :data:`OVERALL_RULE`)."""
    vs = [verdicts[s] for s in VERDICT_SIMS if verdicts[s] != NA]
    if not vs:
        return NA
    if all(v == REP for v in vs):
        return REP
    if all(v == NOT for v in vs):
        return NOT
    return PART


def gap(verdicts: Mapping[str, str]) -> str:
    """Which step changes the verdict: RK4 → Euler (integration), Euler → PyBullet (contact/sensing)."""
    gaps = [name for a, b, name in GAP_STEPS if NA not in (verdicts[a], verdicts[b]) and verdicts[a] != verdicts[b]]
    return ", ".join(gaps) or "—"


__all__ = ["COMPLETED_RULE", "GAP_STEPS", "NA", "NOT", "OVERALL_RULE", "PART", "REP", "RULE_KINDS", "RULE_NAMES",
           "VERDICT_SIMS", "AllLower", "Below", "CollidesAt", "Converge", "ConvergesBy", "DoesNotComplete", "Factor",
           "NeverCollides", "Ordering", "RatioAtLeast", "Rule", "Toward", "estimate_change", "gap", "overall"]
