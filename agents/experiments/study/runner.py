"""Run a study on Ray: tuning, training and evaluation as Ray tasks, resumable, with a live display.

``run_study(study, folders)`` starts an embedded local Ray instance on this
machine's cores (``ray.init()``; nothing to start by hand) or connects to an
existing cluster (``address``; then both folders must be on a file system
every node sees, given as absolute paths, and the project installed on every
node). Every unit of work is a Ray task on one CPU:

1. **tuning** (:mod:`~agents.experiments.study.tuning`): each method's trials,
   a batch at a time; when a method is tuned its best values are written to
   ``tuned/`` and what waits for them starts;
2. **training** (:func:`~agents.experiments.study.work.train_trial`): a trial
   starts when its family's tuned values exist (at once for ``tuning: none``);
3. **evaluation**: every baseline row (``paper``/``default`` at once,
   ``tuned`` after its tuning) and every finished trial on the same episodes,
   in batches of one policy × task × scenario, and the baselines' levels on
   the curve episodes.

A task that raises is retried once (Ray's ``max_retries=1,
retry_exceptions=True``; a retried trial resumes from its checkpoint) and then
reported, and the study goes on. Resuming: tuned methods are not tuned again,
a trial with a finished row is not trained again, an evaluation or curve row
whose key is stored is not run again (the stores cannot hold a row twice). The
folders: :mod:`~agents.experiments.study.stores`.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from agents.experiments.study import plan as study_plan
from agents.experiments.study import tuning
from agents.experiments.study.config import StudyConfig
from agents.experiments.study.stores import (
    TUNING_CSV,
    StudyFolders,
    completed_trial_labels,
    export_csvs,
    write_tuned,
)
from agents.experiments.study.trials import Trial, plan_trials
from agents.experiments.study.work import (
    TrialOutcome,
    baseline_curve_rows,
    evaluate_jobs,
    train_trial,
    trial_curve_rows,
    tune_trial,
)
from agents.results import write_skipped
from agents.threads import JAX_WORKER_ENV

#: Environment of every Ray worker: one thread per process (SPEC §7), for torch, BLAS and JAX (XLA).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", **JAX_WORKER_ENV}
#: Seconds between two exports of the row CSVs (and the session's totals) while a study runs.
EXPORT_INTERVAL_S = 120.0
#: Seconds between two refreshes of the live display (each asks the progress board for its state).
DISPLAY_INTERVAL_S = 5.0


@dataclass
class StudyRun:
    """What :func:`run_study` did, with its timing (seconds) for the cost figures."""

    trials: list[TrialOutcome] = field(default_factory=list)
    failed: list[dict[str, str]] = field(default_factory=list)
    eval_errors: list[dict[str, Any]] = field(default_factory=list)
    rows_written: int = 0
    ray_start_s: float = 0.0
    wall_s: float = 0.0
    train_cpu_s: float = 0.0
    curve_s: float = 0.0
    eval_cpu_s: float = 0.0
    tune_cpu_s: float = 0.0
    num_cpus: float = 0.0


def _init_ray(address: str | None, num_cpus: int | None) -> float:
    import ray

    t0 = time.perf_counter()
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                              "runtime_env": {"env_vars": dict(WORKER_ENV)}}
    if address is None:
        kwargs["num_cpus"] = num_cpus or os.cpu_count()
    elif num_cpus is not None:
        raise ValueError("--num-cpus applies to the embedded local Ray only, not with --address")
    os.environ.setdefault("RAY_AUTH_MODE", "disabled")  # a local instance on this machine only
    ray.init(address=address, **kwargs)
    return time.perf_counter() - t0


def write_study_file(study: StudyConfig, folder: Path) -> None:
    """``<folder>/study.yaml``; an existing one must hold the same study (else ``ValueError``)."""
    path = folder / "study.yaml"
    text = yaml.safe_dump(study.model_dump(mode="json"), sort_keys=False)
    if path.exists() and path.read_text() != text:
        raise ValueError(f"{folder} holds another study ({path}); use a new folder or the same study file")
    folder.mkdir(parents=True, exist_ok=True)
    if not path.exists():
        path.write_text(text)


class _Run:
    """The event loop of one study run (see the module docstring)."""

    def __init__(self, study: StudyConfig, folders: StudyFolders, display: Any, board: Any,
                 stores: dict[str, Any]) -> None:
        import ray

        self.study, self.folders, self.display, self.board, self.stores = study, folders, display, board, stores
        self.run = StudyRun()
        remote = {"max_retries": 1, "retry_exceptions": True, "num_cpus": 1}
        self.remote = {k: ray.remote(**remote)(f) for k, f in
                       (("trial", train_trial), ("eval", evaluate_jobs), ("curve", baseline_curve_rows),
                        ("tune", tune_trial))}
        self.pending: dict[Any, tuple[str, Any]] = {}
        self.controllers = study_plan.controllers_by_task(study)
        self.methods = tuning.plan_methods(study, self.controllers)
        self.trials = plan_trials(study)
        self.batch: dict[str, dict[int, Any]] = {}  # method key -> {trial number: outcome or None}
        self.tuned: dict[str, dict[str, Any]] = {}  # method key -> tuned values
        self.skipped: list[dict[str, str]] = []
        self.submitted: set[str] = set()  # trial labels sent to training in this run
        self.tuning_changed = True  # tuning.csv is rewritten at the next save

    # --- submitting ---------------------------------------------------------------------------
    def submit(self, kind: str, payload: Any, *args: Any) -> None:
        self.pending[self.remote[kind].remote(*args)] = (kind, payload)

    def start(self) -> None:
        for method in self.methods:
            if tuning.is_tuned(self.study, method, self.folders.rows):
                self.method_tuned(method)
            else:
                self.next_batch(method)
        for task in self.study.tasks:
            for spec in study_plan.fixed_baseline_specs(self.study, task):
                self.baseline(spec, task)
        done = completed_trial_labels(self.stores["trials"])
        self.display.already_done([t.label for t in self.trials if t.label in done])
        for trial in self.trials:
            if trial.label in done:
                self.evaluate_trial(trial)
            elif self.tuned_values(trial) is not _WAIT:
                self.train(trial)

    def next_batch(self, method: tuning.Method) -> None:
        asked = tuning.next_batch(self.study, method, self.folders.rows)
        self.batch[method.key] = {a.number: None for a in asked}
        for a in asked:
            self.submit("tune", (method, a.number), a, self.study)
        self.display.tuning_total(len(asked))

    def tuned_values(self, trial: Trial) -> Any:
        """The trial's hyperparameters: ``None`` (zoo), the tuned values, or ``_WAIT`` (tuning not done)."""
        source = self.study.tuned_family(trial.family)
        if source is None:
            return None
        key = tuning.Method("agent", source, trial.task, trial.prior).key
        return self.tuned.get(key, _WAIT)

    def train(self, trial: Trial) -> None:
        if trial.label in self.submitted:
            return
        self.submitted.add(trial.label)
        self.submit("trial", trial, trial, self.study, str(self.folders.work), self.tuned_values(trial), self.board)

    def baseline(self, spec: Any, task: str) -> None:
        writer = self.stores["episodes"]
        for jobs in study_plan.batches(study_plan.jobs_of(self.study, spec, task, writer.done)):
            self.submit("eval", jobs, jobs)
            self.display.eval_total(1)
        have = {(k[0], k[1]) for k in self.stores["curves"].keys()}
        if (spec.label, task) not in have:
            self.submit("curve", (spec.label, task), spec, task, self.study)

    def evaluate_trial(self, trial: Trial) -> None:
        done = self.stores["episodes"].done
        if not study_plan.missing_rows(self.study, trial, done):
            return
        if not (trial.run_dir(self.folders.work) / "model.zip").is_file():
            self.train(trial)  # rows missing and no model (e.g. another machine): train it again
            return
        for jobs in study_plan.batches(study_plan.trial_jobs(self.study, [trial], self.folders.work, done)):
            self.submit("eval", jobs, jobs)
            self.display.eval_total(1)

    # --- completions --------------------------------------------------------------------------
    def method_tuned(self, method: tuning.Method) -> None:
        try:
            number, value, values = tuning.best(self.study, method, self.folders.rows)
        except ValueError as exc:  # every trial pruned or failed: nothing to train or evaluate with it
            self.run.failed.append({"trial": method.key, "error": str(exc)})
            return
        self.tuned[method.key] = values
        write_tuned(self.folders.tuned_file(method.key), values,
                    f"{method.key}: best of {self.study.tuning.trials} trials (trial {number}, objective "
                    f"{value:.6g}); written by constrained-study {self.study.name}")
        if method.kind == "controller":
            self.baseline(study_plan.tuned_spec(method.name, values), method.task)
            return
        for trial in self.trials:
            if trial.label not in completed_trial_labels(self.stores["trials"]) and \
                    self.study.tuned_family(trial.family) == method.name and trial.task == method.task and \
                    trial.prior == method.prior:
                self.train(trial)

    def tune_done(self, method: tuning.Method, number: int, outcome: Any) -> None:
        self.run.tune_cpu_s += outcome.cpu_s
        self.display.tuning_done()
        batch = self.batch[method.key]
        batch[number] = outcome
        if any(v is None for v in batch.values()):
            return
        tuning.record_batch(self.study, method, self.folders.rows, list(batch.values()))
        self.tuning_changed = True
        if tuning.is_tuned(self.study, method, self.folders.rows):
            self.method_tuned(method)
        else:
            self.next_batch(method)

    def trial_done(self, trial: Trial, outcome: TrialOutcome) -> None:
        self.run.trials.append(outcome)
        self.run.train_cpu_s += outcome.cpu_s
        self.run.curve_s += outcome.curve_s
        self.stores["curves"].insert_many(trial_curve_rows(trial, self.folders.work))
        self.stores["trials"].insert(_trial_row(trial, outcome.status, vars(outcome)))
        self.display.trial_done(trial, outcome)
        self.evaluate_trial(trial)

    def failed(self, kind: str, what: Any, exc: Exception) -> None:
        message = f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else ''}"
        if kind == "trial":
            self.run.failed.append({"trial": what.label, "error": message})
            self.stores["trials"].insert(_trial_row(what, "failed", {"error": message}))
            self.display.trial_failed(what, message)
        elif kind == "tune":
            method, number = what
            self.run.failed.append({"trial": f"{method.key}#{number}", "error": message})
            self.tune_done(method, number, tuning.TuneOutcome(number, (), None, 0.0, failed=True))
        else:
            self.run.eval_errors.append({"what": kind, "error": message})
            if kind == "eval":
                self.display.eval_done()

    def finished(self, kind: str, what: Any, value: Any) -> None:
        if kind == "tune":
            self.tune_done(*what, value)
        elif kind == "trial":
            self.trial_done(what, value)
        elif kind == "eval":
            results, cpu = value
            self.run.eval_cpu_s += cpu
            for res in results:
                self.record(res)
            self.display.eval_done()
        else:
            rows, cpu = value
            self.run.eval_cpu_s += cpu
            self.stores["curves"].insert_many(rows)

    def record(self, res: dict[str, Any]) -> None:
        policy, task, seed, episode, scenario = res["key"]
        if "row" in res:
            self.run.rows_written += int(self.stores["episodes"].write(res["row"]))
        elif "skip" in res:
            self.skipped.append({"policy": policy, "task": task, "scenario": "", "reason": res["skip"]})
        else:
            self.run.eval_errors.append({"policy": policy, "task": task, "seed": seed, "episode": episode,
                                         "scenario": scenario, "error": res["error"]})

    # --- the loop -----------------------------------------------------------------------------
    def loop(self, started: float, t0: float) -> None:
        import ray

        saved = refreshed = self.save(started, t0)
        while self.pending:
            ready, _ = ray.wait(list(self.pending), num_returns=1, timeout=1.0)
            if time.perf_counter() - refreshed >= DISPLAY_INTERVAL_S:
                self.display.refresh()
                refreshed = time.perf_counter()
            for ref in ready:
                kind, what = self.pending.pop(ref)
                try:
                    value = ray.get(ref)
                except Exception as exc:  # retried once by Ray already: report, go on
                    self.failed(kind, what, exc)
                    continue
                self.finished(kind, what, value)
            if time.perf_counter() - saved >= EXPORT_INTERVAL_S:
                saved = self.save(started, t0)
        if self.skipped:
            write_skipped(self.folders.rows, self.skipped)

    def save(self, started: float, t0: float) -> float:
        """Export every row CSV and the session's totals so far; returns the time of the save."""
        now = time.perf_counter()
        run = self.run
        run.wall_s = now - t0
        self.stores["sessions"].replace({
            "started_at": started, "wall_s": run.wall_s, "ray_start_s": run.ray_start_s, "num_cpus": run.num_cpus,
            "trials_run": len(run.trials), "trials_failed": len(run.failed), "train_cpu_s": run.train_cpu_s,
            "curve_s": run.curve_s, "eval_cpu_s": run.eval_cpu_s, "tune_cpu_s": run.tune_cpu_s,
            "rows_written": run.rows_written})
        export_csvs(self.folders, self.stores["trials"], self.stores["sessions"], self.stores["curves"])
        self.stores["episodes"].export()
        if self.tuning_changed:
            _write_tuning_csv(self.study, self.methods, self.folders.rows)
            self.tuning_changed = False
        return now


_WAIT = object()


def _write_tuning_csv(study: StudyConfig, methods: list[tuning.Method], rows: Path) -> None:
    import pandas as pd

    from agents.atomic import atomic_write_text

    records = tuning.trial_rows(study, methods, rows)
    if records:
        atomic_write_text(rows / TUNING_CSV, pd.DataFrame.from_records(records).to_csv(index=False))


def _trial_row(trial: Trial, status: str, values: dict[str, Any]) -> dict[str, Any]:
    from agents.experiments.study.stores import TRIAL_COLUMNS

    row = {c: None for c in TRIAL_COLUMNS}
    row.update({"label": trial.label, "family": trial.family, "algo": trial.algo, "task": trial.task,
                "prior": trial.prior, "seed": trial.seed, "timesteps": trial.timesteps, "status": status,
                "finished_at": time.time()})
    row.update({k: v for k, v in values.items() if k in TRIAL_COLUMNS and k not in ("label", "status")})
    return row


def run_study(study: StudyConfig, folders: StudyFolders, *, address: str | None = None, num_cpus: int | None = None,
              progress: bool = True) -> StudyRun:
    """Tune, train and evaluate everything of ``study`` (see the module docstring)."""
    import ray

    from agents.experiments.study.display import Display, ProgressBoard

    for folder in (folders.rows, folders.work):
        write_study_file(study, folder)
    started, t0 = time.time(), time.perf_counter()
    ray_start_s = _init_ray(address, num_cpus)
    board = ray.remote(num_cpus=0)(ProgressBoard).remote()
    cpus = float(ray.cluster_resources().get("CPU", 0))
    display = Display(plan_trials(study), enabled=progress, board=board, cpus=cpus)
    try:
        with folders.episodes() as episodes, folders.trials() as trials, folders.sessions() as sessions, \
                folders.curves() as curves:
            loop = _Run(study, folders, display, board,
                        {"episodes": episodes, "trials": trials, "sessions": sessions, "curves": curves})
            loop.run.ray_start_s, loop.run.num_cpus = ray_start_s, cpus
            loop.start()
            try:
                loop.loop(started, t0)
            finally:
                loop.save(started, t0)
    finally:
        display.close()
        ray.shutdown()
    return loop.run


__all__ = ["StudyRun", "WORKER_ENV", "run_study", "write_study_file"]
