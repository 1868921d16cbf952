"""A study's rows folder as tidy frames and, per task and row, arrays ``[run, scenario, episode]``.

:func:`load_rows` reads the CSVs a study leaves in its rows folder
(:mod:`agents.experiments.study.stores`): ``episodes.csv`` (evaluation
episodes), ``curves.csv`` (learning-curve episodes), ``trials.csv``,
``sessions.csv`` and, for a study with tuning, ``tuning.csv``. A missing file
the study needs is a ``ValueError`` naming it. Each episode row gets its table
*row* (a baseline's ``policy``: ``pd``, ``pd@paper``, ``pd@tuned``; a trial's
``<family>`` or ``<family>[<prior>]``), its ``run`` (the training seed, 0 for
a baseline), its scenario ``group``, its ``score``
(:func:`agents.experiments.study.scoring.episode_score`: the capped headline
error, the failure value for an early end) and ``failed`` (1 for an early end,
else 0).

:class:`TaskRows` holds a task's arrays on the episodes every row shares.
Only complete runs enter (every evaluation episode of every scenario): the
runs left out are listed in :attr:`TaskRows.incomplete`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from agents.experiments.study.config import StudyConfig
from agents.experiments.study.plan import evaluation_scenarios
from agents.experiments.study.scoring import episode_score, is_failure
from agents.experiments.study.stores import CURVES_CSV, SESSIONS_CSV, TRIALS_CSV, TUNING_CSV
from agents.experiments.study.trials import plan_trials

#: The safety columns kept beside the score (SI units: steps, m, N, N m per physics step).
SAFETY_COLUMNS = ("collision_steps", "min_clearance", "force_max", "chattering")
#: Derived per-episode columns: ``failed`` (ended early) and ``collided`` (any collision step).
DERIVED = ("failed", "collided")
VALUE_COLUMNS = ("score",) + DERIVED + SAFETY_COLUMNS


@dataclass
class StudyRows:
    """Everything a study left in its rows folder (frames described in the module docstring)."""

    study: StudyConfig
    episodes: pd.DataFrame
    curves: pd.DataFrame
    trials: pd.DataFrame
    sessions: pd.DataFrame
    tuning: pd.DataFrame


@dataclass
class TaskRows:
    """One task's evaluation arrays: ``values[row][column]`` is ``[run, scenario, episode]``."""

    task: str
    scenarios: list[str]
    groups: dict[str, list[str]]
    episodes: list[tuple[int, int]]
    runs: dict[str, list[int]]
    values: dict[str, dict[str, np.ndarray]]
    incomplete: list[str] = field(default_factory=list)

    def of(self, row: str, column: str = "score", scenarios: list[str] | None = None) -> np.ndarray:
        """``[run, scenario, episode]`` of ``row`` (``KeyError`` naming the known rows)."""
        if row not in self.values:
            raise KeyError(f"{self.task}: no complete row {row!r}; rows: {sorted(self.values)}")
        out = self.values[row][column]
        if scenarios is None:
            return out
        return out[:, [self.scenarios.index(s) for s in scenarios], :]


def _read_csv(path: Path, required: bool, text: tuple[str, ...] = ()) -> pd.DataFrame:
    if not path.is_file():
        if required:
            raise ValueError(f"{path} is missing: the study's report needs it (run the study first)")
        return pd.DataFrame()
    if path.stat().st_size == 0:
        return pd.DataFrame()
    return pd.read_csv(path, dtype={c: object for c in text}, keep_default_na=True)


def _row_labels(df: pd.DataFrame, study: StudyConfig, source: str) -> pd.DataFrame:
    """Add the table ``row`` and the ``run`` (training seed) of every policy label."""
    trials = {t.label: t for t in plan_trials(study)}
    rows, runs = [], []
    for policy, kind in zip(df["policy"], df["policy_kind"], strict=True):
        if kind == "baseline":
            rows.append(policy)
            runs.append(0)
        elif policy in trials:
            rows.append(trials[policy].row)
            runs.append(trials[policy].seed)
        else:
            raise ValueError(f"{source}: policy {policy!r} is neither a baseline nor a trial of study "
                             f"{study.name!r}")
    return df.assign(row=rows, run=runs)


def _scored(df: pd.DataFrame, study: StudyConfig) -> pd.DataFrame:
    """Add ``score``, ``failed`` and ``collided`` (see the module docstring)."""
    if df.empty:
        return df.assign(score=[], failed=[], collided=[])
    score = np.empty(len(df))
    for task, g in df.groupby("task"):
        if task not in study.tasks:
            raise ValueError(f"rows of task {task!r}, which study {study.name!r} does not have")
        plan = study.tasks[task]
        score[df.index.get_indexer(g.index)] = [
            episode_score(None if pd.isna(v) else float(v), str(t), plan.failure_value)
            for v, t in zip(g[plan.headline], g["termination"], strict=True)]
    failed = np.array([is_failure(str(t)) for t in df["termination"]], dtype=float)
    collided = (df["collision_steps"].fillna(0).to_numpy(dtype=float) > 0).astype(float)
    return df.assign(score=score, failed=failed, collided=collided)


def _grouped(df: pd.DataFrame, study: StudyConfig) -> pd.DataFrame:
    lookup = {(task, s): g for task in study.tasks for g, names in evaluation_scenarios(study, task).items()
              for s in names}
    group = [lookup.get((t, s)) for t, s in zip(df["task"], df["scenario"], strict=True)]
    return df.assign(group=group)[[g is not None for g in group]]


def load_rows(study: StudyConfig, folder: str | Path) -> StudyRows:
    """The study's frames from its rows ``folder`` (see the module docstring)."""
    from agents.results import EPISODES_CSV, STRING_COLUMNS, read_episodes

    folder = Path(folder)
    if not (folder / EPISODES_CSV).is_file():
        raise ValueError(f"{folder / EPISODES_CSV} is missing: run the study first")
    episodes = read_episodes(folder / EPISODES_CSV)
    if episodes.empty:
        raise ValueError(f"{folder / EPISODES_CSV} holds no evaluation episode: run the study first")
    episodes = _grouped(_scored(_row_labels(episodes, study, EPISODES_CSV), study), study)
    curves = _read_csv(folder / CURVES_CSV, required=True, text=STRING_COLUMNS)
    if len(curves):
        curves = _scored(_row_labels(curves, study, CURVES_CSV), study)
    trials = _read_csv(folder / TRIALS_CSV, required=True, text=("label", "family", "algo", "task", "prior",
                                                                  "status", "resumed_from", "error"))
    sessions = _read_csv(folder / SESSIONS_CSV, required=True)
    tuning = _read_csv(folder / TUNING_CSV, required=study.tuning is not None,
                       text=("method", "kind", "name", "task", "prior", "state", "intermediate", "params"))
    return StudyRows(study, episodes.reset_index(drop=True), curves, trials, sessions, tuning)


def task_rows(rows: StudyRows, task: str) -> TaskRows:
    """``task``'s arrays of every row on the shared evaluation episodes (complete runs only)."""
    study = rows.study
    groups = evaluation_scenarios(study, task)
    scenarios = [s for names in groups.values() for s in names]
    keys = [(int(s), e) for s in study.evaluation.seeds for e in range(study.evaluation.episodes)]
    index = {k: i for i, k in enumerate(keys)}
    df = rows.episodes[rows.episodes["task"] == task]
    out = TaskRows(task, scenarios, groups, keys, {}, {})
    for row, g in df.groupby("row", sort=True):
        arrays, complete = {}, []
        for run, r in g.groupby("run", sort=True):
            cube = {c: np.full((len(scenarios), len(keys)), np.nan) for c in VALUE_COLUMNS}
            filled = np.zeros((len(scenarios), len(keys)), dtype=bool)
            s_i = [scenarios.index(s) for s in r["scenario"]]
            e_i = [index.get((int(a), int(b)), -1) for a, b in zip(r["seed"], r["episode"], strict=True)]
            keep = [i for i, e in enumerate(e_i) if e >= 0]
            for c in VALUE_COLUMNS:
                cube[c][[s_i[i] for i in keep], [e_i[i] for i in keep]] = r[c].to_numpy(dtype=float)[keep]
            filled[[s_i[i] for i in keep], [e_i[i] for i in keep]] = True
            if filled.all():
                complete.append(int(run))
                arrays[int(run)] = cube
            else:
                out.incomplete.append(f"{row} run {run}: {int(filled.sum())} of {filled.size} evaluation episodes")
        if complete:
            out.runs[row] = complete
            out.values[row] = {c: np.stack([arrays[r][c] for r in complete]) for c in VALUE_COLUMNS}
    planned: dict[str, list[int]] = {}
    for t in plan_trials(study):
        if t.task == task:
            planned.setdefault(t.row, []).append(t.seed)
    for row, seeds in planned.items():
        missing = sorted(set(seeds) - set(out.runs.get(row, [])))
        if missing:
            out.incomplete.append(f"{row}: training seeds {missing} not (fully) evaluated")
    return out


def tuning_summary(rows: StudyRows) -> pd.DataFrame:
    """Per tuned method: the default's objective (trial 0), the best objective and its trial, trials
    complete / pruned / failed, CPU core-minutes (empty for a study without tuning)."""
    t = rows.tuning
    if t.empty:
        return pd.DataFrame()
    out = []
    for method, g in t.groupby("method", sort=False):
        done = g[g["state"] == "COMPLETE"]
        first = g[g["number"] == 0]
        default = float(first["value"].iloc[0]) if len(first) and first["state"].iloc[0] == "COMPLETE" else np.nan
        top = done.sort_values(["value", "number"]).iloc[0] if len(done) else None
        out.append({"method": method, "kind": g["kind"].iloc[0], "name": g["name"].iloc[0], "task": g["task"].iloc[0],
                    "prior": g["prior"].iloc[0], "default": default,
                    "best": float(top["value"]) if top is not None else np.nan,
                    "best_trial": int(top["number"]) if top is not None else -1,
                    "complete": len(done), "pruned": int((g["state"] == "PRUNED").sum()),
                    "failed": int((g["state"] == "FAIL").sum()), "cpu_min": float(g["cpu_s"].fillna(0).sum()) / 60})
    return pd.DataFrame(out)


__all__ = ["DERIVED", "SAFETY_COLUMNS", "StudyRows", "TaskRows", "VALUE_COLUMNS", "load_rows", "task_rows",
           "tuning_summary"]
