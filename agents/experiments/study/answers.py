"""The study's answers, sentence by sentence, computed from its findings (the opening of ``summary.md``).

Per task and held-out fault: does residual RL beat the best tuned analytical
controller (by how much, with what probability, at what sample and safety
cost); does pure RL ever match it (ratio's 95 % CI below ``1 + TOLERANCE``);
which of reward, budget or tuning could explain each shortfall; and whether
the target — a residual row with ≥ :data:`TARGET_FACTOR`× lower held-out
error than the best tuned controller and P(better) ≥ :data:`TARGET_P` — is
met (point estimates) and met with confidence (95 % bounds).

The three explanations of a shortfall, each from its own evidence:

* **reward**: the family's reward ablation partner (same algorithm and tuning,
  the other reward variant) has a lower error on that fault (the ratio's 95 %
  CI excludes 1);
* **budget**: the family's learning curve is still improving at the end
  (:func:`~agents.experiments.study.learning.still_improving`);
* **tuning**: the family was not tuned (``tuning: none``), or its tuning moved
  the objective by more than :data:`TUNING_SENSITIVE` (best / default below
  ``1 − TUNING_SENSITIVE``): the objective is sensitive to hyperparameters,
  so a larger search could close part of the gap.
"""

from __future__ import annotations

import math

import pandas as pd

from agents.experiments.study.analysis import HELD_OUT, Cell, Comparison
from agents.experiments.study.config import StudyConfig
from agents.experiments.study.findings import AgentRow, TaskFindings, held_out_summary, scenario_columns
from agents.experiments.study.learning import TOLERANCE, still_improving
from agents.experiments.study.report import percent, unit, verdict_text
from agents.experiments.study.statistics import ALPHA, fmt

TARGET_FACTOR = 5.0
TARGET_P = 0.9
TUNING_SENSITIVE = 0.10


def _cell(f: TaskFindings, row: str, scenario: str) -> Cell:
    return next(c for c in f.cells if c.row == row and c.scenario == scenario)


def _factor(c: Comparison) -> str:
    r = c.ratio
    if r.value < 1:
        return (f"{fmt(1 / r.value, 2)}× lower error [{fmt(1 / r.high, 2)}, {fmt(1 / r.low, 2)}]"
                if r.value > 0 else "zero error")
    return f"{fmt(r.value, 2)}× higher error [{fmt(r.low, 2)}, {fmt(r.high, 2)}]"


def _safety_cost(c: Comparison) -> str:
    failing = [f"{g.spec.name} {fmt(g.row * g.spec.scale)} vs {fmt(g.reference * g.spec.scale)} {g.spec.unit}"
               for g in c.guards if not g.holds(ALPHA)]
    return "no safety cost shown (every guard within its margin)" if not failing else \
        "safety not shown within the margin: " + "; ".join(failing)


def _sample_cost(f: TaskFindings, a: AgentRow) -> str:
    if a.row not in f.curves.curves.agents or f.best.row not in f.curves.curves.levels:
        return "no learning curve against the best tuned controller"
    e = f.curves.steps_to_match(a.row, f.best.row)
    budget = int(f.curves.curves.steps[a.row][-1])
    if math.isinf(e.value):
        return f"its learning curve does not come within {TOLERANCE:.0%} of it within {budget} env steps"
    return (f"its learning curve comes within {TOLERANCE:.0%} of it from {fmt(e.value)} env steps "
            f"[{fmt(e.low)}, {fmt(e.high)}] of {budget}")


def residual_answers(f: TaskFindings) -> list[str]:
    """Per residual row and held-out fault (and the aggregate): against the best tuned controller."""
    out = []
    for a in (a for a in f.agents if a.prior is not None):
        for scenario in [s for s in scenario_columns(f.data) if s == HELD_OUT or s in f.data.groups["held_out"]]:
            c = _cell(f, a.row, scenario).comparisons.get("best")
            if c is None:
                continue
            where = "across the held-out faults" if scenario == HELD_OUT else f"under `{scenario}`"
            p = c.improvement.text(digits=2) if c.improvement else "n/a"
            out.append(f"- `{a.row}` {where} vs `{f.best.row}`: {_factor(c)}, P(better) {p}; verdict "
                       f"{verdict_text(c)}; {_safety_cost(c)}.")
        out.append(f"  - Sample cost of `{a.row}`: {_sample_cost(f, a)}.")
    return out or ["- (no residual rows)"]


def _matched(c: Comparison) -> bool:
    return c.ratio.high <= 1 + TOLERANCE


def pure_answers(f: TaskFindings) -> list[str]:
    """Per pure RL row: the scenarios on which it matches the best tuned controller (none: it never does)."""
    out = []
    for a in (a for a in f.agents if a.prior is None):
        matched = [c.scenario for c in f.cells if c.row == a.row and (b := c.comparisons.get("best")) and _matched(b)]
        ratios = "; ".join(f"`{c.scenario}` ×{fmt(c.comparisons['best'].ratio.value, 2)}" for c in f.cells
                           if c.row == a.row and "best" in c.comparisons)
        verdict = f"matches it on {', '.join(f'`{s}`' for s in matched)}" if matched else "never matches it"
        out.append(f"- `{a.row}` {verdict} (error ratio to `{f.best.row}`: {ratios}); {_sample_cost(f, a)}.")
    return out or ["- (no pure RL rows)"]


def _tuning_evidence(study: StudyConfig, tuning: pd.DataFrame, a: AgentRow, task: str) -> tuple[bool, str]:
    source = study.tuned_family(a.family)
    if source is None:
        return True, "not tuned (zoo hyperparameters)"
    key = f"agent:{source}/{task}" + (f"[{a.prior}]" if a.prior else "")
    row = tuning[tuning["method"] == key] if not tuning.empty else tuning
    if row.empty:
        return True, f"no tuning record for {key}"
    r = row.iloc[0]
    rel = r["best"] / r["default"] if r["default"] else float("nan")
    if math.isnan(rel):
        return True, "the default trial has no objective value"
    sensitive = rel < 1 - TUNING_SENSITIVE
    word = "sensitive" if sensitive else "insensitive"
    return sensitive, f"tuning moved its objective ×{fmt(rel, 2)} from the default ({word})"


def _reward_evidence(f: TaskFindings, a: AgentRow, scenario: str) -> tuple[bool, str]:
    for ab in f.ablations:
        if "reward" not in ab.what or a.row not in (ab.variant, ab.source):
            continue
        r = ab.cells[scenario]  # variant / source
        partner = ab.source if a.row == ab.variant else ab.variant
        better = r.low > 1 if a.row == ab.variant else r.high < 1
        return better, f"`{partner}` (other reward) ×{r.text()} (variant / source)"
    return False, "no reward ablation"


def shortfalls(f: TaskFindings, study: StudyConfig, tuning: pd.DataFrame) -> list[str]:
    """Each agent row that does not beat (residual) or match (pure) the best tuned controller on a held-out
    fault: what reward, budget and tuning say about it."""
    out = []
    for a in f.agents:
        failed = [s for s in f.data.groups["held_out"]
                  if (c := _cell(f, a.row, s).comparisons.get("best")) is not None
                  and ((a.prior is not None and c.verdict != "better") or (a.prior is None and not _matched(c)))]
        if not failed:
            continue
        slope = f.curves.end_slope(a.row) if a.row in f.curves.curves.agents else None
        budget = slope is not None and still_improving(slope) == "still improving"
        budget_text = "no curve" if slope is None else f"end slope {percent(slope)} ({still_improving(slope)})"
        tuned, tuning_text = _tuning_evidence(study, tuning, a, f.task)
        for s in failed:
            c = _cell(f, a.row, s).comparisons["best"]
            unsafe = [g.spec.name for g in c.guards if not g.holds(ALPHA)]
            if c.ratio.high < 1 and unsafe:
                out.append(f"- `{a.row}` under `{s}`: the error is lower (×{c.ratio.text()}); the verdict fails on "
                           f"safety: {', '.join(unsafe)} not shown within the margin.")
                continue
            reward, reward_text = _reward_evidence(f, a, s)
            causes = [n for n, on in (("reward", reward), ("budget", budget), ("tuning", tuned)) if on]
            verdict = ", ".join(causes) if causes else "none of the three (the gap is the method's, as far as this " \
                                                      "study can tell)"
            out.append(f"- `{a.row}` under `{s}`: could be explained by **{verdict}** — reward: {reward_text}; "
                       f"budget: {budget_text}; tuning: {tuning_text}.")
    return out or ["- none: every agent row beats or matches the best tuned controller on every held-out fault"]


def target(f: TaskFindings) -> list[str]:
    """Whether a residual row meets the target across the held-out faults (and on which single faults)."""
    out = []
    for a in (a for a in f.agents if a.prior is not None):
        where = held_out_summary(f.data)
        c = _cell(f, a.row, where).comparisons.get("best") if where else None
        if c is None or c.improvement is None:
            continue
        r, p = c.ratio, c.improvement
        point = r.value <= 1 / TARGET_FACTOR and p.value >= TARGET_P
        sure = r.high <= 1 / TARGET_FACTOR and p.low >= TARGET_P
        state = "**met with confidence**" if sure else "**met (point estimates only)**" if point else "**not met**"
        faults = [s for s in f.data.groups["held_out"] if (x := _cell(f, a.row, s).comparisons.get("best"))
                  and x.improvement and x.ratio.value <= 1 / TARGET_FACTOR and x.improvement.value >= TARGET_P]
        caveat = "" if c.verdict == "better" or not (point or sure) else \
            f" Its held-out verdict is nevertheless {verdict_text(c)}."
        out.append(f"- `{a.row}`: {state} — held-out ratio ×{r.text()} (target ≤ ×{1 / TARGET_FACTOR:g}), P(better) "
                   f"{p.text(digits=2)} (target ≥ {TARGET_P:g}); single faults meeting it: "
                   f"{', '.join(f'`{s}`' for s in faults) or 'none'}.{caveat}")
    return out or ["- no residual row with a held-out comparison"]


def task_answers(f: TaskFindings, study: StudyConfig, tuning: pd.DataFrame) -> list[str]:
    """The answer section of one task."""
    u, scale = unit(f.headline)
    where = held_out_summary(f.data)
    ref = _cell(f, f.best.row, where).error.text(scale) if where else "n/a"
    return ([f"Best tuned analytical controller: `{f.best.row}` ({f.best.basis}); held-out error {ref} {u}.", "",
             "**Does residual RL beat it?**", ""] + residual_answers(f)
            + ["", f"**Does pure RL match it?** (the error ratio's 95 % CI ends at or below {1 + TOLERANCE:g})", ""]
            + pure_answers(f)
            + ["", "**What explains each shortfall?**", ""] + shortfalls(f, study, tuning)
            + ["", f"**Target** (≥ {TARGET_FACTOR:g}× lower held-out error than the best tuned controller, "
                   f"P(better) ≥ {TARGET_P:g}):", ""] + target(f))


__all__ = ["TARGET_FACTOR", "TARGET_P", "TUNING_SENSITIVE", "pure_answers", "residual_answers", "shortfalls",
           "target", "task_answers"]
