"""A paper claim as data, and how it is judged against the runs.

A :class:`Claim` states what the paper says (``statement``, ``paper``), which
runs it reads (``experiment`` and run labels ``reads``), what it measures in
them (``measure``: the runs of one simulation → a :class:`Measured` value and
its text) and the :mod:`~agents.experiments.reproduction.rules` rule that
turns the value into a verdict. :func:`judge` applies a claim to every
simulation column and returns a :class:`ClaimVerdict`, the row of REPORT.md's
claims table. The claims themselves: :mod:`~agents.experiments.reproduction.paper_claims`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from agents.experiments.reproduction.rules import NA, NOT, REP, Rule, gap, overall
from agents.experiments.reproduction.runs import SIMS
from agents.experiments.reproduction.simulation import RunResult

#: Column titles of the simulations in REPORT.md.
SIM_TITLES = {"ideal_rk4": "ideal-RK4", "ideal_euler": "ideal-Euler", "pybullet": "PyBullet"}


def fmt(v: Any, spec: str = ".3g", unit: str = "") -> str:
    """``v`` formatted with ``spec`` and ``unit`` appended; ``—`` when missing or not finite."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:{spec}}{unit}"


def signed(v: float) -> str:
    """``v`` with ``:g`` and a typographic minus (``−0.2``)."""
    return f"{v:g}".replace("-", "−")


@dataclass(frozen=True)
class Measured:
    """What a claim measured in one simulation: the rule's input and the report's text."""

    value: Any
    text: str


#: The runs a claim reads in one simulation (``None`` where a run does not exist) → what it measured.
Measure = Callable[[Sequence[RunResult | None]], Measured]


@dataclass(frozen=True)
class Claim:
    """One claim of a paper (or of the SPEC) and how it is judged.

    ``columns`` maps each simulation column the claim is judged in to the ``simulation`` of the
    runs it reads there (default: every column of :data:`SIMS`, itself); a column it is not judged
    in shows ``elsewhere[column]`` and verdict ``n/a``. ``needs_completed_run``: a first run
    (``reads[0]``) that diverged or ended on a termination fails the claim whatever its numbers.
    """

    experiment: str
    reads: tuple[str, ...]
    statement: str
    paper: str
    rule: Rule
    measure: Measure
    reason: str
    needs_completed_run: bool = False
    columns: tuple[tuple[str, str], ...] = tuple((s, s) for s in SIMS)
    elsewhere: Mapping[str, str] = field(default_factory=dict)

    @property
    def rule_text(self) -> str:
        return self.rule.label + ("; completed run" if self.needs_completed_run else "")


@dataclass(frozen=True)
class ClaimVerdict:
    """A judged claim: measured text and verdict per simulation column (keys :data:`SIMS`)."""

    claim: Claim
    measured: dict[str, str]
    verdicts: dict[str, str]

    @property
    def overall(self) -> str:
        return overall(self.verdicts)

    @property
    def verdict_text(self) -> str:
        return f"{self.overall} (" + "; ".join(f"{SIM_TITLES[s]}: {self.verdicts[s]}" for s in SIMS) + ")"

    @property
    def gap(self) -> str:
        return gap(self.verdicts)

    @property
    def reason(self) -> str:
        """The likely cause, shown only when the claim is not reproduced."""
        return self.claim.reason if self.overall != REP else ""


class ResultIndex:
    """The run results by (experiment, run label, ``simulation`` column of metrics.csv)."""

    def __init__(self, results: Sequence[RunResult]) -> None:
        self.results = list(results)
        self._by = {(r.run.experiment, r.run.label, r.run.simulation): r for r in self.results}

    def get(self, experiment: str, label: str, simulation: str) -> RunResult | None:
        return self._by.get((experiment, label, simulation))


def judge(claim: Claim, index: ResultIndex) -> ClaimVerdict | None:
    """``claim`` judged in every simulation column; ``None`` when none of the runs it reads exists."""
    columns = dict(claim.columns)
    measured, verdicts = {}, {}
    present = False
    for column in SIMS:
        if column not in columns:
            measured[column], verdicts[column] = claim.elsewhere[column], NA
            continue
        runs = [index.get(claim.experiment, label, columns[column]) for label in claim.reads]
        present = present or any(r is not None for r in runs)
        got = claim.measure(runs)
        failed = claim.needs_completed_run and not (runs[0] is not None and runs[0].completed)
        measured[column], verdicts[column] = got.text, NOT if failed else claim.rule.verdict(got.value)
    return ClaimVerdict(claim, measured, verdicts) if present else None


def judge_all(claims: Sequence[Claim], index: ResultIndex) -> list[ClaimVerdict]:
    """The verdicts of the ``claims`` whose runs exist, in order."""
    return [v for v in (judge(c, index) for c in claims) if v is not None]


# --- measures shared by several claims ----------------------------------------------------------
def derived_of(run: RunResult | None, key: str) -> Any:
    """``run.derived[key]``; ``None`` when the run or the key is missing."""
    return run.derived.get(key) if run is not None else None


def metric_of(run: RunResult | None, key: str) -> Any:
    """``run.row[key]`` (metrics.csv); ``None`` when the run is missing."""
    return run.row[key] if run is not None else None


__all__ = ["SIM_TITLES", "Claim", "ClaimVerdict", "Measure", "Measured", "ResultIndex", "derived_of", "fmt", "judge",
           "judge_all", "metric_of", "signed"]
