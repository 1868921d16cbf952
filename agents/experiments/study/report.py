"""``summary.md`` of a study: verdict tables, sentences computed from the numbers, sample cost, cost of the run.

Opens with one table per task (rows: best baseline, prior(s), residual SAC,
residual PPO, SAC, PPO; columns: in-distribution and held-out; cells: IQM
[95 % CI] and the ratio to the row's reference prior [95 % CI]), then one
paragraph per task whose sentences are computed from those numbers: a ratio
whose CI lies below 1 "cuts" the error, above 1 "worsens" it, else the change
is "not resolved". Then the sample cost (env steps until the median learning
curve reaches the prior's and the best baseline's level, or "not within" the
budget), the per-scenario IQMs, failures and the method.
"""

from __future__ import annotations

from pathlib import Path

from agents.atomic import atomic_write_text
from agents.experiments.study.analysis import GROUPS, Cell, FamilyRow, TaskAnalysis
from agents.experiments.study.statistics import Estimate

GROUP_TITLES = {"in_distribution": "in-distribution", "held_out": "held-out"}
#: Display unit and scale of a headline metric, by its name's prefix.
UNITS = (("force_err", "N", 1.0), ("task_err", "mm", 1e3), ("joint_err", "mrad", 1e3),
         ("min_clearance", "mm", 1e3), ("force_max", "N", 1.0))


def unit(metric: str) -> tuple[str, float]:
    """``(unit, scale from SI)`` of a metric column."""
    for prefix, u, scale in UNITS:
        if metric.startswith(prefix):
            return u, scale
    return "", 1.0


def _ratio_text(r: Estimate | None) -> str:
    return "" if r is None else f" (×{r.value:.3g} [{r.low:.3g}, {r.high:.3g}])"


def _cell_text(cell: Cell | None, scale: float) -> str:
    if cell is None:
        return "not evaluated"
    early = sum(v for k, v in cell.terminations.items() if k != "time_limit")
    tail = f"; {early}/{cell.episodes} ended early" if early else ""
    spread = " (no spread: every run scored the same)" if cell.iqm.low == cell.iqm.high else ""
    return cell.iqm.text(scale) + spread + _ratio_text(cell.ratio) + tail


def _p_text(row: FamilyRow) -> str:
    parts = [f"{GROUP_TITLES[g]} {c.p_improve.text(digits=2)}" for g in GROUPS
             if (c := row.cells.get(g)) is not None and c.p_improve is not None]
    return "; ".join(parts) if parts else "—"


def task_table(a: TaskAnalysis) -> list[str]:
    u, scale = unit(a.headline)
    lines = ["| row | kind | runs | in-distribution IQM [95 % CI] (× ref.) | held-out IQM [95 % CI] (× ref.) | "
             "P(better than ref.) | ref. |", "|---|---|---|---|---|---|---|"]
    for row in a.rows:
        lines.append(f"| `{row.family}` | {row.kind} | {row.runs} | "
                     f"{_cell_text(row.cells.get('in_distribution'), scale)} | "
                     f"{_cell_text(row.cells.get('held_out'), scale)} | {_p_text(row)} | "
                     f"{'`' + row.reference + '`' if row.reference else '—'} |")
    return [f"Headline: `{a.headline}` [{u}] (lower is better; an episode that ends early scores the failure "
            "value).", ""] + lines


def _factor(v: float) -> str:
    """``v`` to 2 significant digits, 3 where 2 would print a factor that is not 1 as ``1``."""
    text = f"{v:.2g}"
    return f"{v:.3g}" if text == "1" and v != 1 else text


def _change(r: Estimate) -> str:
    if r.high < 1:
        return f"cuts it {_factor(1 / r.value)}× [{_factor(1 / r.high)}, {_factor(1 / r.low)}]"
    if r.low > 1:
        return f"worsens it {_factor(r.value)}× [{_factor(r.low)}, {_factor(r.high)}]"
    return f"leaves it unresolved (×{_factor(r.value)} [{_factor(r.low)}, {_factor(r.high)}], the CI includes 1)"


def verdicts(a: TaskAnalysis) -> list[str]:
    """One sentence per agent family, computed from the table's numbers."""
    u, scale = unit(a.headline)
    best = next((r for r in a.rows if "best baseline" in r.kind), None)
    out = []
    for row in a.rows:
        if row.kind != "agent":
            continue
        if not row.cells:
            out.append(f"`{row.family}`: no evaluated run (see the failures below).")
            continue
        parts = []
        for g in GROUPS:
            c = row.cells.get(g)
            if c is None or c.ratio is None:
                continue
            parts.append(f"on the {GROUP_TITLES[g]} scenarios it {_change(c.ratio)} against `{row.reference}`")
        if best is not None and best.family != row.reference:
            for g in GROUPS:
                c, b = row.cells.get(g), best.cells.get(g)
                if c is None or b is None:
                    continue
                if c.iqm.high < b.iqm.low:
                    parts.append(f"it beats the best baseline `{best.family}` {GROUP_TITLES[g]}")
                elif c.iqm.low > b.iqm.high:
                    parts.append(f"it stays above the best baseline `{best.family}` {GROUP_TITLES[g]} "
                                 f"({c.iqm.value * scale:.3g} vs {b.iqm.value * scale:.3g} {u})")
        cost = (f"its learning curve stays below its reference's level from {row.steps_to_prior} env steps on"
                if row.steps_to_prior is not None
                else f"its learning curve does not end below its reference's level within {row.budget} env steps")
        out.append(f"`{row.family}` ({row.runs} seeds): " + "; ".join(parts + [cost]) + ".")
    return out


def headline(a: TaskAnalysis) -> str:
    """One sentence for the task: per scenario group, the row with the lowest IQM and whether any agent
    improves on its prior with confidence (a ratio CI below 1)."""
    u, scale = unit(a.headline)
    parts = []
    for g in GROUPS:
        rows = [r for r in a.rows if g in r.cells]
        if not rows:
            continue
        best = min(rows, key=lambda r: r.cells[g].iqm.value)
        better = [r for r in rows if r.kind == "agent" and (c := r.cells[g]).ratio is not None and c.ratio.high < 1]
        gain = ("; agents that cut their prior's error: " + ", ".join(
            f"`{r.family}` {1 / r.cells[g].ratio.value:.2g}×" for r in better)) if better \
            else "; no agent cuts its prior's error with confidence"
        parts.append(f"{GROUP_TITLES[g]}: lowest `{best.family}` ({best.cells[g].iqm.value * scale:.3g} {u})" + gain)
    return f"**{a.task}** — " + "; ".join(parts) + "."


def sample_cost_table(analyses: list[TaskAnalysis]) -> list[str]:
    lines = ["| task | family | budget [env steps] | below the reference prior's level from [env steps] | "
             "below the best baseline's level from [env steps] |", "|---|---|---|---|---|"]
    for a in analyses:
        for r in a.rows:
            if r.kind != "agent":
                continue
            def f(s: int | None) -> str:
                return f"{s}" if s is not None else "not within budget"
            lines.append(f"| {a.task} | `{r.family}` | {r.budget} | {f(r.steps_to_prior)} | {f(r.steps_to_best)} |")
    return lines


def write_summary(out: str | Path, analyses: list[TaskAnalysis], *, title: str, header: list[str],
                  setup: list[str], per_scenario: list[str], failures: list[str], method: list[str]) -> Path:
    """Write ``<out>/summary.md`` (results only, so that a rerun reproduces it byte for byte; the run's
    timing is in ``cost.md``); returns its path."""
    lines = [f"# {title}", ""] + header + [""]
    for a in analyses:
        lines += [f"## {a.task}", "", headline(a), ""] + task_table(a) + [""] + [f"- {v}" for v in verdicts(a)] + [""]
    lines += ["## Setup", ""] + setup + [""]
    lines += ["## Sample cost (learning curves on the training distribution)", ""] + sample_cost_table(analyses)
    lines += ["", "## Per scenario (IQM over runs of the episode mean; display units as above)", ""]
    lines += (per_scenario or ["(none)"]) + [""]
    lines += ["## Cost of the run", "", "Wall and CPU time of every session: [`cost.md`](cost.md).", ""]
    lines += ["## Failures", ""] + (failures or ["none"]) + [""]
    lines += ["## Method", ""] + method
    return atomic_write_text(Path(out) / "summary.md", "\n".join(lines).rstrip() + "\n")


__all__ = ["GROUP_TITLES", "headline", "sample_cost_table", "task_table", "unit", "verdicts", "write_summary"]
