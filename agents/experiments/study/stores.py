"""Where a study keeps its rows, and their CSV form (what is committed under ``results/study/<name>/``).

A study has two folders: ``rows`` holds every finished unit of work as rows —
``episodes.csv`` (evaluation episodes; store ``results.sqlite``),
``curves.csv`` (learning-curve episodes of trials and baselines; store
``curves.sqlite``), ``trials.csv`` and ``sessions.csv`` (trial outcomes and the
timing of each invocation; store ``study.sqlite``), ``tuning.sqlite`` (the
Optuna records) with its export ``tuning.csv``, and ``tuned/`` (the tuned
values, one YAML per method); ``work`` holds the run directories
(``<work>/runs/…``: models, checkpoints, per-run curve stores), which are not
committed. A study run with ``--update-committed`` uses the committed folder
as ``rows``: each finished unit is there as soon as it is exported, so a study
stopped on one machine continues on another from the committed rows (the
sqlite stores are rebuilt from the CSVs when they are absent).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.experiments.study.curves import CURVE_COLUMNS
from agents.results import EPISODES_CSV, STRING_COLUMNS, ResultsWriter
from agents.store import ResultStore

STUDY_DB = "study.sqlite"
CURVES_DB = "curves.sqlite"
CURVES_CSV, TRIALS_CSV, SESSIONS_CSV, TUNING_CSV = "curves.csv", "trials.csv", "sessions.csv", "tuning.csv"
TUNED_DIR = "tuned"
#: Curve rows of every trial and baseline: the policy label identifies the trial (or baseline).
STUDY_CURVE_KEY = ("policy", "task", "step", "seed", "episode")
TRIAL_COLUMNS = ("label", "family", "algo", "task", "prior", "seed", "timesteps", "status", "num_timesteps",
                 "wall_s", "cpu_s", "curve_s", "curve_cpu_s", "resumed_from", "error", "finished_at")
TRIAL_TEXT = ("label", "family", "algo", "task", "prior", "status", "resumed_from", "error")
SESSION_COLUMNS = ("started_at", "wall_s", "ray_start_s", "num_cpus", "trials_run", "trials_failed", "train_cpu_s",
                   "curve_s", "eval_cpu_s", "tune_cpu_s", "rows_written")


@dataclass(frozen=True)
class StudyFolders:
    """The ``rows`` and ``work`` folders of one study run (see the module docstring)."""

    rows: Path
    work: Path

    def trials(self) -> ResultStore:
        """Trial outcomes, keyed by label and finish time (a failed then resumed trial keeps both rows)."""
        store = ResultStore(self.rows / STUDY_DB, "trials", TRIAL_COLUMNS, ("label", "finished_at"))
        store.import_csv(self.rows / TRIALS_CSV, TRIAL_TEXT)
        return store

    def sessions(self) -> ResultStore:
        """One row per invocation (its timing, for the cost of the run)."""
        store = ResultStore(self.rows / STUDY_DB, "sessions", SESSION_COLUMNS, ("started_at",))
        store.import_csv(self.rows / SESSIONS_CSV)
        return store

    def curves(self) -> ResultStore:
        store = ResultStore(self.rows / CURVES_DB, "curves", CURVE_COLUMNS, STUDY_CURVE_KEY)
        store.import_csv(self.rows / CURVES_CSV, STRING_COLUMNS)
        return store

    def episodes(self) -> ResultsWriter:
        return ResultsWriter(self.rows / EPISODES_CSV)

    def tuned_file(self, method_key: str) -> Path:
        """``tuned/<method>.yaml``: ``agent:sac/WallPolish`` -> ``tuned/agent_sac_WallPolish.yaml``."""
        safe = "".join(ch if ch.isalnum() or ch in "-._" else "_" for ch in method_key)
        return self.rows / TUNED_DIR / f"{safe}.yaml"


def export_csvs(folders: StudyFolders, trials: ResultStore, sessions: ResultStore, curves: ResultStore) -> None:
    """Write ``trials.csv``, ``sessions.csv`` and ``curves.csv`` from their stores (atomically)."""
    trials.export_csv(folders.rows / TRIALS_CSV)
    sessions.export_csv(folders.rows / SESSIONS_CSV)
    curves.export_csv(folders.rows / CURVES_CSV)


def completed_trial_labels(trials: ResultStore) -> set[str]:
    """Labels of trials with a row of status ``trained``, ``resumed`` or ``complete``."""
    frame = trials.frame()
    if frame.empty:
        return set()
    return set(frame.loc[frame["status"].isin(["trained", "resumed", "complete"]), "label"])


def write_tuned(path: Path, values: dict[str, Any], header: str) -> None:
    """The tuned values of one method as YAML (atomic), with a comment header."""
    import yaml

    from agents.atomic import atomic_write_text

    path.parent.mkdir(parents=True, exist_ok=True)
    text = "".join(f"# {line}\n" for line in header.splitlines()) + yaml.safe_dump(values, sort_keys=True)
    atomic_write_text(path, text)


__all__ = ["CURVES_CSV", "SESSION_COLUMNS", "STUDY_CURVE_KEY", "StudyFolders", "TRIALS_CSV", "TRIAL_COLUMNS",
           "TUNED_DIR", "TUNING_CSV", "completed_trial_labels", "export_csvs", "write_tuned"]
