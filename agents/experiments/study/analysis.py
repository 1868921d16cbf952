"""The study's numbers: per task and scenario group, every family's IQM, ratio to the prior,
P(improvement), and the sample cost read off the learning curves.

A task's rows are its best baseline (lowest in-distribution IQM among the
baselines), its priors, then every agent family: ``residual_sac[<prior>]``,
``residual_ppo[<prior>]``, ``sac``, ``ppo``. A residual family is compared with
its own prior, a pure one with the task's first prior (the paper's controller).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from agents.experiments.study.config import RESIDUAL, STUDY_ALGOS
from agents.experiments.study.evaluation import evaluation_scenarios
from agents.experiments.study.statistics import Estimate, improvement_probability, iqm, ratio
from agents.experiments.study.tables import StudyResults, cube
from agents.experiments.study.trials import family_name

GROUPS = ("in_distribution", "held_out")
AGENT_ORDER = STUDY_ALGOS


@dataclass
class Cell:
    """One family in one scenario group: IQM, ratio to its reference prior, P(better than it)."""

    iqm: Estimate
    ratio: Estimate | None = None
    p_improve: Estimate | None = None
    terminations: dict[str, int] = field(default_factory=dict)
    episodes: int = 0


@dataclass
class FamilyRow:
    family: str
    kind: str  # "best baseline", "prior", "best baseline, prior", "agent"
    reference: str | None  # the prior this row is compared with
    runs: int
    cells: dict[str, Cell]
    steps_to_prior: int | None = None
    steps_to_best: int | None = None
    budget: int | None = None


@dataclass
class TaskAnalysis:
    task: str
    headline: str
    best_baseline: str | None
    rows: list[FamilyRow]
    levels: dict[str, float]  # curve-episode level of the priors and the best baseline


def agent_families(results: StudyResults, task: str) -> list[tuple[str, str, str]]:
    """``(family, algo, reference prior)`` of every agent family of ``task`` in table order."""
    study = results.study
    priors = study.tasks[task].priors
    out = []
    for algo in AGENT_ORDER:
        if algo not in study.algorithms:
            continue
        if algo in RESIDUAL:
            out += [(family_name(algo, p), algo, p) for p in priors]
        else:
            out.append((algo, algo, priors[0]))
    return out


def _baseline_families(results: StudyResults, task: str) -> list[str]:
    df = results.episodes
    return sorted(df[(df["task"] == task) & (df["policy_kind"] == "baseline")]["family"].unique())


def _cell(results: StudyResults, family: str, task: str, scenarios: list[str], reference: str | None,
          seed: int) -> Cell | None:
    reps = results.study.bootstrap_reps
    c = cube(results.episodes, family, task, scenarios)
    if c is None:
        return None
    df = results.episodes
    rows = df[(df["family"] == family) & (df["task"] == task) & df["scenario"].isin(scenarios)]
    cell = Cell(iqm(c, reps, seed), terminations=rows["termination"].value_counts().to_dict(), episodes=len(rows))
    if reference is not None and reference != family:
        p = cube(results.episodes, reference, task, scenarios)
        if p is not None:
            cell.ratio = ratio(c, p, reps, seed)
            if c.shape[0] > 1:
                cell.p_improve = improvement_probability(c, p, reps, seed)
    return cell


def curve_table(results: StudyResults, family: str, task: str) -> pd.DataFrame:
    """Per env step, the median and quartiles over training seeds of the mean curve score."""
    df = results.curves
    if df.empty:
        return pd.DataFrame(columns=["step", "median", "q25", "q75", "seeds"])
    rows = df[(df["family"] == family) & (df["task"] == task)]
    per_seed = rows.groupby(["step", "run"])["score"].mean().reset_index()
    g = per_seed.groupby("step")["score"]
    return pd.DataFrame({"median": g.median(), "q25": g.quantile(0.25), "q75": g.quantile(0.75),
                         "seeds": g.count()}).reset_index()


def curve_level(results: StudyResults, baseline: str, task: str) -> float | None:
    """A baseline's mean score on the curve episodes (the horizontal line of the curve plots)."""
    df = results.baseline_curves
    if df.empty:
        return None
    rows = df[(df["family"] == baseline) & (df["task"] == task)]
    return float(rows["score"].mean()) if len(rows) else None


def steps_to_reach(table: pd.DataFrame, level: float | None) -> int | None:
    """The first curve step from which the median curve stays strictly below ``level`` to the end of the
    budget (None if it does not end below it). Strict, because a residual agent starts exactly at its
    prior's level; "stays", because a curve that dips below once and rises again has not matched it."""
    if level is None or table.empty:
        return None
    table = table.sort_values("step")
    below = (table["median"] < level).to_numpy()
    if not below[-1]:
        return None
    first = 0 if below.all() else len(below) - int(np.argmin(below[::-1]))  # start of the last run below
    return int(table["step"].iloc[first])


def analyse_task(results: StudyResults, task: str, seed: int = 0) -> TaskAnalysis:
    """Every row of ``task``'s table (see the module docstring)."""
    study = results.study
    plan = study.tasks[task]
    groups = evaluation_scenarios(study, task)
    baselines = _baseline_families(results, task)
    ranking = {}
    for b in baselines:
        c = cube(results.episodes, b, task, groups["in_distribution"])
        if c is not None:
            ranking[b] = iqm(c, study.bootstrap_reps, seed).value
    best = min(ranking, key=ranking.get) if ranking else None
    rows: list[FamilyRow] = []
    shown = ([best] if best else []) + [p for p in plan.priors if p != best]
    for b in shown:
        kind = ", ".join(k for k, on in (("best baseline", b == best), ("prior", b in plan.priors)) if on)
        cells = {g: _cell(results, b, task, groups[g], plan.priors[0] if b != plan.priors[0] else None, seed)
                 for g in GROUPS}
        rows.append(FamilyRow(b, kind, plan.priors[0] if b != plan.priors[0] else None, 1,
                              {g: c for g, c in cells.items() if c is not None}))
    levels = {b: lv for b in set(shown) if (lv := curve_level(results, b, task)) is not None}
    for family, algo, reference in agent_families(results, task):
        cells = {g: _cell(results, family, task, groups[g], reference, seed) for g in GROUPS}
        cells = {g: c for g, c in cells.items() if c is not None}
        table = curve_table(results, family, task)
        runs = int(results.episodes[(results.episodes["family"] == family)
                                    & (results.episodes["task"] == task)]["run"].nunique()) if cells else 0
        rows.append(FamilyRow(family, "agent", reference, runs, cells,
                              steps_to_reach(table, levels.get(reference)),
                              steps_to_reach(table, levels.get(best)) if best else None,
                              study.algorithms[algo].timesteps))
    return TaskAnalysis(task, plan.headline, best, rows, levels)


__all__ = ["GROUPS", "Cell", "FamilyRow", "TaskAnalysis", "agent_families", "analyse_task", "curve_level",
           "curve_table", "steps_to_reach"]
