"""The study's results as tidy tables: evaluation episodes, learning curves and trials of one output folder.

:func:`load_results` reads ``<out>/results.sqlite`` (evaluation episodes),
every trial's ``curve.sqlite`` and ``<out>/study.sqlite`` (baseline curve
levels, trial outcomes) into pandas frames with a ``family`` column (the row of
the study's tables: a baseline name, ``<algo>`` or ``<algo>[<prior>]``), a
``run`` column (the training seed; 0 for baselines), the scenario ``group``
(``in_distribution`` / ``held_out``) and the headline ``score``
(:func:`agents.experiments.study.statistics.episode_scores`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from agents.experiments.study.config import StudyConfig
from agents.experiments.study.curves import curve_store
from agents.experiments.study.evaluation import evaluation_scenarios
from agents.experiments.study.statistics import episode_scores
from agents.experiments.study.trials import plan_trials


@dataclass
class StudyResults:
    """Everything the report needs (frames described in the module docstring)."""

    study: StudyConfig
    episodes: pd.DataFrame
    curves: pd.DataFrame
    baseline_curves: pd.DataFrame
    trials: pd.DataFrame


def _score(df: pd.DataFrame, study: StudyConfig) -> pd.Series:
    out = pd.Series(np.nan, index=df.index)
    for task, g in df.groupby("task"):
        plan = study.tasks[task]
        values = [None if pd.isna(v) else float(v) for v in g[plan.headline]]
        out.loc[g.index] = episode_scores(values, list(g["termination"]), plan.failure_value)
    return out


def _label_families(df: pd.DataFrame, study: StudyConfig) -> pd.DataFrame:
    trials = {t.label: t for t in plan_trials(study)}
    fam, run = [], []
    for policy, kind in zip(df["policy"], df["policy_kind"], strict=True):
        if kind == "baseline":
            fam.append(policy)
            run.append(0)
        else:
            t = trials[policy]
            fam.append(t.family)
            run.append(t.seed)
    return df.assign(family=fam, run=run)


def _group(df: pd.DataFrame, study: StudyConfig) -> pd.Series:
    lookup = {(task, s): g for task in study.tasks for g, names in evaluation_scenarios(study, task).items()
              for s in names}
    return pd.Series([lookup.get((t, s)) for t, s in zip(df["task"], df["scenario"], strict=True)], index=df.index)


def load_results(study: StudyConfig, out: str | Path) -> StudyResults:
    """The study's frames from ``out`` (see the module docstring)."""
    from agents.experiments.study.runner import baseline_curve_store, trial_store
    from agents.results import EPISODES_CSV, read_episodes

    out = Path(out)
    episodes = read_episodes(out / EPISODES_CSV)
    if len(episodes):
        episodes = _label_families(episodes, study)
        episodes = episodes.assign(group=_group(episodes, study), score=_score(episodes, study))
        episodes = episodes[episodes["group"].notna()]
    frames = []
    for trial in plan_trials(study):
        run_dir = trial.run_dir(out)
        if (run_dir / "curve.sqlite").exists():
            with curve_store(run_dir) as store:
                frames.append(store.frame())
    frames = [f for f in frames if len(f)]
    curves = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    if len(curves):
        curves = _label_families(curves, study)
        curves = curves.assign(score=_score(curves, study))
    with baseline_curve_store(out) as store:
        bcurves = store.frame()
    if len(bcurves):
        bcurves = bcurves.assign(family=bcurves["policy"], run=0, score=_score(bcurves, study))
    with trial_store(out) as store:
        trials = store.frame()
    return StudyResults(study, episodes, curves, bcurves, trials)


def cube(episodes: pd.DataFrame, family: str, task: str, scenarios: list[str]) -> np.ndarray | None:
    """The ``[run, scenario, episode]`` score cube of ``family`` on ``task`` (``None`` if it has no rows).

    Every run must have every scenario's episodes (``ValueError`` naming the gap otherwise)."""
    rows = episodes[(episodes["family"] == family) & (episodes["task"] == task)
                    & episodes["scenario"].isin(scenarios)]
    if rows.empty:
        return None
    runs = sorted(rows["run"].unique())
    keys = sorted({(int(s), int(e)) for s, e in zip(rows["seed"], rows["episode"], strict=True)})
    index = {k: i for i, k in enumerate(keys)}
    out = np.full((len(runs), len(scenarios), len(keys)), np.nan)
    r_index = {r: i for i, r in enumerate(runs)}
    s_index = {s: i for i, s in enumerate(scenarios)}
    for r, s, seed, ep, score in zip(rows["run"], rows["scenario"], rows["seed"], rows["episode"], rows["score"],
                                     strict=True):
        out[r_index[r], s_index[s], index[(int(seed), int(ep))]] = score
    if np.isnan(out).any():
        missing = int(np.isnan(out).sum())
        raise ValueError(f"{family} on {task}: {missing} evaluation episodes missing (incomplete study: "
                         "run it again to finish)")
    return out


__all__ = ["StudyResults", "cube", "load_results"]
