"""The tables of a study's ``summary.md`` as Markdown lines, from its task findings.

* :func:`primary_table`: one task and scenario (or the held-out aggregate):
  per row the error, failures, ratios to the references, P(improvement), the
  safety means and the verdicts;
* :func:`fault_table`: each held-out fault's effect on the reference
  controllers against the no-fault control, flagged where it is not measurable;
* :func:`sample_cost_table`: steps to match the references and the end slope;
* :func:`ablation_table`, :func:`gains_table`, :func:`tuning_table`.

Errors are shown in the headline's display unit (:func:`unit`).
"""

from __future__ import annotations

import math

import pandas as pd

from agents.experiments.study.analysis import HELD_OUT, Cell, Comparison, why_unresolved
from agents.experiments.study.findings import TaskFindings, scenario_columns
from agents.experiments.study.learning import TOLERANCE, still_improving
from agents.experiments.study.safety import GUARDS
from agents.experiments.study.statistics import Estimate, fmt

#: Display unit and scale of a headline metric, by its name's prefix.
UNITS = (("force_err", "N", 1.0), ("task_err", "mm", 1e3), ("joint_err", "mrad", 1e3))
REFERENCE_TITLES = {"prior": "own prior", "best": "best tuned"}


def unit(metric: str) -> tuple[str, float]:
    """``(unit, scale from SI)`` of a headline metric column (``ValueError`` for one without a unit here)."""
    for prefix, u, scale in UNITS:
        if metric.startswith(prefix):
            return u, scale
    raise ValueError(f"no display unit for headline {metric!r}; known prefixes: {[p for p, _, _ in UNITS]}")


def _ratio(c: Comparison | None) -> str:
    return "—" if c is None else f"×{c.ratio.text()}"


def _p_improve(c: Comparison | None) -> str:
    return "—" if c is None or c.improvement is None else c.improvement.text(digits=2)


def verdict_text(c: Comparison | None) -> str:
    """``better (p_adj …)``, ``worse (…)``, ``unresolved: <why>`` or ``—`` (no claim)."""
    if c is None or not c.claim:
        return "—"
    if c.verdict == "unresolved":
        return f"unresolved: {why_unresolved(c)} (p_adj {fmt(c.p_adjusted, 2)})"
    return f"**{c.verdict}** (p_adj {fmt(c.p_adjusted, 2)})"


def _safety(cell: Cell) -> list[str]:
    out = []
    for spec in GUARDS[1:]:
        e = cell.safety[spec.name]
        out.append("n/a" if math.isnan(e.value) else fmt(e.value * spec.scale))
    return out


def primary_table(f: TaskFindings, scenario: str) -> list[str]:
    """The rows of ``f.task`` on ``scenario`` (or :data:`HELD_OUT`: geometric means over the held-out faults)."""
    u, scale = unit(f.headline)
    units = " | ".join(f"{g.name} [{g.unit}]" for g in GUARDS[1:])
    header = (f"| row | seeds | error [{u}] | failures [%] | × own prior | × best tuned | P(better than best tuned) | "
              f"{units} | verdict vs own prior | verdict vs best tuned |")
    lines = [header, "|---" * (header.count("|") - 1) + "|"]
    for c in (c for c in f.cells if c.scenario == scenario):
        prior, best = c.comparisons.get("prior"), c.comparisons.get("best")
        name = f"`{c.row}`" + (" (reference)" if c.row == f.best.row else "")
        lines.append(f"| {name} | {c.seeds} | {c.error.text(scale)} | {c.failures.text(100)} | {_ratio(prior)} | "
                     f"{_ratio(best)} | {_p_improve(best)} | {' | '.join(_safety(c))} | {verdict_text(prior)} | "
                     f"{verdict_text(best)} |")
    return lines


def fault_table(f: TaskFindings) -> list[str]:
    """Each held-out fault against ``control`` for the reference controllers (paired difference, ratio)."""
    u, scale = unit(f.headline)
    lines = [f"| controller | fault | error − control [{u}] | error / control | measurable? |", "|---|---|---|---|---|"]
    for x in f.faults:
        flag = "yes" if x.measurable else "**no: the fault does not measurably change this controller's error**"
        lines.append(f"| `{x.controller}` | `{x.scenario}` | {x.difference.text(scale)} | ×{x.ratio.text()} | {flag} |")
    return lines


def percent(e: Estimate) -> str:
    """A relative change as ``+1.2 % [-0.3, +2.5]`` (one decimal: round-off shows as ±0.0)."""
    def f(x: float) -> str:
        return fmt(x) if not math.isfinite(x) else f"{100 * x:+.1f}"

    return f"{f(e.value)} % [{f(e.low)}, {f(e.high)}]"


def _steps(e: Estimate | None) -> str:
    if e is None:
        return "—"
    if math.isinf(e.value):
        return f"not within the budget [{fmt(e.low, 3)}, {fmt(e.high, 3)}]"
    return e.text(digits=3)


def sample_cost_table(findings: list[TaskFindings]) -> list[str]:
    """Per task and agent row: budget, steps to match each reference, and the end slope."""
    lines = ["| task | row | budget [env steps] | steps to match own prior | steps to match best tuned | "
             "end slope (relative change over the last points) | at the end |", "|---|---|---|---|---|---|---|"]
    for f in findings:
        for a in f.agents:
            if a.row not in f.curves.curves.agents:
                lines.append(f"| {f.task} | `{a.row}` | — | no learning curve | | | |")
                continue
            match = {k: f.curves.steps_to_match(a.row, ref) if ref in f.curves.curves.levels else None
                     for k, ref in a.references.items()}
            slope = f.curves.end_slope(a.row)
            budget = int(f.curves.curves.steps[a.row][-1])
            lines.append(f"| {f.task} | `{a.row}` | {budget} | {_steps(match.get('prior'))} | "
                         f"{_steps(match.get('best'))} | {percent(slope)} | {still_improving(slope)} |")
    return lines


def ablation_table(findings: list[TaskFindings]) -> list[str]:
    """Each variant against its source family: the error ratio per scenario and held-out aggregate."""
    lines = ["| task | variant | source | what differs | " + " | ".join(["scenario: variant / source"]) + " |",
             "|---|---|---|---|---|"]
    found = False
    for f in findings:
        for a in f.ablations:
            found = True
            cells = "; ".join(f"`{s}` ×{e.text()}" for s, e in a.cells.items())
            lines.append(f"| {f.task} | `{a.variant}` | `{a.source}` | {a.what} | {cells} |")
    return lines if found else ["No ablation families in this study (none shares a tuning source with another "
                                "family of its algorithm)."]


def gains_table(f: TaskFindings) -> list[str]:
    """Every baseline row (each controller with its paper, default and tuned gains) per scenario."""
    u, scale = unit(f.headline)
    columns = scenario_columns(f.data)
    lines = ["| row | " + " | ".join(f"`{s}` [{u}]" if s != HELD_OUT else f"{s} [{u}]" for s in columns) + " |",
             "|---" * (len(columns) + 1) + "|"]
    for row in sorted(f.gains, key=lambda r: (r.split("@")[0], r)):
        lines.append(f"| `{row}` | " + " | ".join(f.gains[row][s].text(scale) for s in columns) + " |")
    return lines


def tuning_table(summary: pd.DataFrame, headlines: dict[str, str]) -> list[str]:
    """Per tuned method: objective of the default (trial 0) and of the best trial, trials by state (the CPU
    time is in ``cost.md``: timing is not a result)."""
    if summary.empty:
        return ["The study has no tuning."]
    lines = ["| method | default objective (trial 0) | best objective (trial) | best / default | complete | "
             "pruned | failed |", "|---|---|---|---|---|---|---|"]
    for r in summary.to_dict("records"):
        u, scale = unit(headlines[r["task"]])
        rel = r["best"] / r["default"] if r["default"] and not math.isnan(r["default"]) else float("nan")
        lines.append(f"| `{r['method']}` | {fmt(r['default'] * scale)} {u} | {fmt(r['best'] * scale)} {u} "
                     f"({r['best_trial']}) | ×{fmt(rel)} | {r['complete']} | {r['pruned']} | {r['failed']} |")
    return lines


def method_lines(claims: int, reps: int, alpha: float) -> list[str]:
    """The method section: scores, statistics, references, guards, multiplicity, curves."""
    from agents.experiments.study.statistics import smallest_p

    floor = smallest_p(reps)
    resolvable = ("" if claims == 0 or floor <= alpha / claims else
                  f" **With {reps} resamples the smallest p-value is {floor:.2g}, above the strictest Holm step "
                  f"{alpha / claims:.2g}: no claim can be resolved; raise `bootstrap_reps` to at least "
                  f"{math.ceil(2 * claims / alpha)}.**")
    margins = "; ".join(f"{g.name}: {g.floor * g.scale:g} {g.unit}" if g.relative == 0 else
                        f"{g.name}: {g.relative:.0%} of the reference" for g in GUARDS)
    return [
        "- **Scores.** Every policy runs the same evaluation episodes (`reset(seed = seed · 1000 + episode)`). An "
        "episode scores its headline error capped at the task's failure value; an episode that ends early scores "
        "the failure value (so a failure never beats a survivor) and counts in the failure rate.",
        "- **Error of a row.** The IQM (`scipy.stats.trim_mean(·, 0.25)`, as rliable) over training seeds of the "
        "run means (a run's mean over a scenario's episodes); a baseline has one run. Across the held-out faults: "
        "the geometric mean of the per-fault errors, and of the per-fault ratios, so that no fault with a tiny "
        "error dominates.",
        f"- **Intervals.** 95 % percentile intervals of {reps} joint bootstrap resamples: each resample draws the "
        "task's shared episodes with replacement once (the same indices for a row and its reference: paired) and "
        "each row's training seeds with replacement; seeded, reproducible.",
        "- **P(better)**: the fraction of (training seed, shared episode) pairs on which the row's error is below "
        "the reference's, ties counted half; averaged over the held-out faults for the aggregate.",
        "- **References, chosen without evaluation data.** *Own prior*: the controller a residual agent was "
        "trained on, with the gains it trained on. *Best tuned*: per task, the analytical controller whose tuning "
        "objective (mean capped error on the tuning episodes, disjoint from the evaluation episodes) is lowest, "
        "with its tuned gains.",
        f"- **Safety guards (non-inferiority).** A row is *better* only if its error ratio is below 1 and, for "
        f"each guard, the one-sided bootstrap p-value of \"the row is worse than the reference by more than the "
        f"margin\" is small: failures and collisions as the fraction of episodes, minimum clearance, peak normal "
        f"force and chattering as means over seeds (not IQMs); margins: {margins}. The p-value of *better* is the "
        "largest of the ratio's and the guards' (an intersection-union test); of *worse*, the ratio's alone.",
        f"- **Multiplicity.** The claims are every agent row × scenario (and the held-out aggregate, with two or "
        f"more faults) × reference: "
        f"**{claims} simultaneous claims**, corrected together by Holm–Bonferroni on the two-sided bootstrap "
        f"p-values (familywise error ≤ {alpha:.0%}). The intervals shown are the unadjusted 95 % ones; the verdicts "
        f"use the adjusted p-values (p_adj): *better* / *worse* where p_adj < {alpha}, else *unresolved*. Baseline "
        "rows, the fault check and the ablation and gain tables are descriptive (no verdicts, not counted)."
        + resolvable,
        f"- **Learning curves.** IQM over training seeds of the mean over the curve episodes, 95 % band from joint "
        f"resamples of seeds and curve episodes; steps to match: the first curve step from which the curve stays "
        f"within {TOLERANCE:.0%} of the reference's level on the same episodes to the end of the budget. The end "
        "slope is the least-squares slope over the last quarter of the points (at least 3), as the relative "
        "change across them; *still improving* where its 95 % interval is below −1 %.",
    ]


__all__ = ["REFERENCE_TITLES", "UNITS", "ablation_table", "fault_table", "gains_table", "method_lines",
           "percent", "primary_table", "sample_cost_table", "tuning_table", "unit", "verdict_text"]
