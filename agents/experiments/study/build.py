"""Write a study's report from its rows folder: ``summary.md``, ``cost.md``, ``figures/`` and ``tables/``.

``make_report(study, rows_folder)`` reads only the rows the study stored
(:func:`~agents.experiments.study.tables.load_rows`), so it can be re-made at
any time and covers every session. Every number is computed from the rows;
the tables are also written as CSVs under ``tables/`` (and every figure's data
beside it), so a reproduction compares data, not Markdown or PNG bytes.
``summary.md`` holds results only (a rerun reproduces it); the timing is in
``cost.md``.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from agents.atomic import atomic_write_text
from agents.experiments.study import report
from agents.experiments.study.analysis import HELD_OUT, decide
from agents.experiments.study.answers import task_answers
from agents.experiments.study.config import StudyConfig
from agents.experiments.study.cost import cost_lines
from agents.experiments.study.figures import ablation_curves, learning_curves, ratio_data, ratio_plot
from agents.experiments.study.findings import TaskFindings, analyse_task, scenario_columns
from agents.experiments.study.statistics import ALPHA
from agents.experiments.study.tables import StudyRows, load_rows, tuning_summary

#: Seed of every bootstrap of the report.
BOOTSTRAP_SEED = 0


def design_lines(study: StudyConfig) -> list[str]:
    """The study's design: agent families and tasks."""
    lines = ["| family | algorithm | reward | budget [env steps] | training seeds | curve interval | tuning | "
             "overrides |", "|---|---|---|---|---|---|---|---|"]
    for family, p in study.agents.items():
        lines.append(f"| `{family}` | `{p.algo}` | {p.reward} | {p.timesteps} | {len(p.seeds)} | {p.curve_interval} | "
                     f"{p.tuning} | {', '.join(p.overrides) or '—'} |")
    lines += ["", "| task | priors | headline | failure value | training | in-distribution | control | held-out |",
              "|---|---|---|---|---|---|---|---|"]
    for task, p in study.tasks.items():
        u, scale = report.unit(p.headline)
        lines.append(f"| {task} | {', '.join(f'`{x}`' for x in p.priors)} | `{p.headline}` | "
                     f"{p.failure_value * scale:g} {u} | {', '.join(p.train_scenarios)} | "
                     f"{', '.join(p.in_distribution)} | {p.control} | {', '.join(p.held_out)} |")
    e = study.evaluation
    lines += ["", f"Evaluation: {len(e.seeds)} seed(s) × {e.episodes} episodes = {len(e.seeds) * e.episodes} shared "
                  f"episodes per scenario and policy. Learning curves: {study.curves.episodes} curve episodes "
                  f"(reset seeds {study.curves.seed} · 1000 + e)."]
    if study.tuning is not None:
        t = study.tuning
        lines.append(f"Tuning: {t.trials} Optuna trials per method and task (TPE, median pruner), each agent trial "
                     f"trained for {t.budget_share:g} of its family's budget, objective on {t.episodes} episodes "
                     f"(reset seeds {t.seed} · 1000 + e).")
    return lines


def _primary_section(findings: list[TaskFindings]) -> list[str]:
    lines = []
    for f in findings:
        lines += [f"### {f.task}", ""]
        for scenario in scenario_columns(f.data):
            title = scenario if scenario == HELD_OUT else \
                f"`{scenario}` ({next(g for g, n in f.data.groups.items() if scenario in n).replace('_', '-')})"
            lines += [f"#### {title}", ""] + report.primary_table(f, scenario) + [""]
    return lines


def summary_lines(rows: StudyRows, findings: list[TaskFindings], claims: int) -> list[str]:
    """Every line of ``summary.md``."""
    study = rows.study
    tuning = tuning_summary(rows)
    headlines = {t: p.headline for t, p in study.tasks.items()}
    lines = [f"# Study `{study.name}`", "", study.description.strip(), "", "## Answers", ""]
    for f in findings:
        lines += [f"### {f.task}", ""] + task_answers(f, study, tuning) + [""]
    lines += ["## Design", ""] + design_lines(study) + [""]
    lines += ["## Per scenario (primary results)", "",
              "Error: IQM over training seeds of the run means [95 % CI]; ratios and P(better) against the own prior "
              "and the best tuned controller on the same episodes; safety: means over seeds and episodes; "
              "verdicts: see the method.", ""] + _primary_section(findings)
    lines += ["## Held-out fault check", "",
              "Each held-out fault against the no-fault control, for the controllers the agents are compared with "
              "(paired: the same episodes).", ""]
    for f in findings:
        lines += [f"### {f.task}", ""] + report.fault_table(f) + [""]
    lines += ["## Sample cost (learning curves on the training distribution)", ""] + report.sample_cost_table(findings)
    links = [("learning curves", "learning_curves")] + ([("ablations", "ablation_curves")]
                                                        if any(f.ablations for f in findings) else [])
    links.append(("per-scenario ratios", "ratios"))
    lines += ["", "Figures: " + ", ".join(f"[{t}](figures/{n}.png)" for t, n in links)
              + " (each with its data as a CSV beside it).", ""]
    lines += ["## Ablations", ""] + report.ablation_table(findings) + [""]
    lines += ["## Baselines: paper, default and tuned gains", ""]
    for f in findings:
        lines += [f"### {f.task}", ""] + report.gains_table(f) + [""]
    lines += ["## Tuning", ""] + report.tuning_table(tuning, headlines) + [""]
    lines += ["## Method", ""] + report.method_lines(claims, study.bootstrap_reps, ALPHA) + [""]
    lines += ["## Incomplete or failed", ""] + _incomplete(rows, findings)
    lines += ["", "Cost of the run: [`cost.md`](cost.md)."]
    return lines


def _incomplete(rows: StudyRows, findings: list[TaskFindings]) -> list[str]:
    out = [f"- {f.task}: {x}" for f in findings for x in f.data.incomplete + f.curves.curves.incomplete]
    t = rows.trials
    if len(t):
        out += [f"- trial `{r['label']}` failed: {r['error']}" for r in t.to_dict("records") if r["status"] == "failed"]
    return out or ["- none"]


def table_frames(findings: list[TaskFindings]) -> dict[str, pd.DataFrame]:
    """The report's tables as frames (written to ``tables/<name>.csv``)."""
    cells, faults, gains = [], [], []
    for f in findings:
        for c in f.cells:
            base = {"task": f.task, "scenario": c.scenario, "group": c.group, "row": c.row, "seeds": c.seeds,
                    "error": c.error.value, "error_low": c.error.low, "error_high": c.error.high,
                    "failures": c.failures.value, **{k: e.value for k, e in c.safety.items()}}
            cells.append(base | {"reference": "", "reference_kind": ""})
            for kind, cmp in c.comparisons.items():
                cells.append(base | {"reference": cmp.reference, "reference_kind": kind, "ratio": cmp.ratio.value,
                                     "ratio_low": cmp.ratio.low, "ratio_high": cmp.ratio.high,
                                     "p_better": cmp.improvement.value if cmp.improvement else math.nan,
                                     "p": cmp.p, "p_adjusted": cmp.p_adjusted, "verdict": cmp.verdict})
        faults += [{"task": f.task, "controller": x.controller, "scenario": x.scenario,
                    "difference": x.difference.value, "low": x.difference.low, "high": x.difference.high,
                    "ratio": x.ratio.value, "measurable": x.measurable} for x in f.faults]
        gains += [{"task": f.task, "row": r, "scenario": s, "error": e.value, "low": e.low, "high": e.high}
                  for r, by in f.gains.items() for s, e in by.items()]
    return {"cells": pd.DataFrame(cells), "faults": pd.DataFrame(faults), "gains": pd.DataFrame(gains),
            "ratios": ratio_data(findings)}


def make_report(study: StudyConfig, rows_folder: str | Path) -> Path:
    """Write the report files of ``rows_folder`` (see the module docstring); returns ``summary.md``'s path."""
    folder = Path(rows_folder)
    rows = load_rows(study, folder)
    findings = [analyse_task(rows, task, BOOTSTRAP_SEED) for task in study.tasks]
    claims = decide([c for f in findings for c in f.cells])
    figures = folder / "figures"
    figures.mkdir(exist_ok=True)
    learning_curves(findings, figures)
    ablation_curves(findings, figures)
    ratio_plot(findings, figures)
    tables = folder / "tables"
    tables.mkdir(exist_ok=True)
    tuning = tuning_summary(rows).drop(columns=["cpu_min"], errors="ignore")  # timing lives in cost.md
    for name, frame in (table_frames(findings) | {"tuning": tuning}).items():
        atomic_write_text(tables / f"{name}.csv", frame.to_csv(index=False, float_format="%.10g"))
    atomic_write_text(folder / "cost.md", "\n".join(cost_lines(rows)) + "\n")
    return atomic_write_text(folder / "summary.md", "\n".join(summary_lines(rows, findings, claims)).rstrip() + "\n")


__all__ = ["BOOTSTRAP_SEED", "design_lines", "make_report", "summary_lines", "table_frames"]
