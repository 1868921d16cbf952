"""Run a study on Ray: trials and evaluation episodes as Ray tasks, resumable, with a live display.

``run_study(study, out)`` starts an embedded local Ray instance on this
machine's cores (``ray.init()``; nothing to start by hand) or connects to an
existing cluster (``address``; then ``out`` must be on a file system every node
sees, and the project installed on every node). Each trial
(:func:`~agents.experiments.study.tasks.train_trial`) and each evaluation batch
(one policy × task × scenario) is a Ray task using one CPU; a task that raises
is retried once (Ray's ``max_retries=1, retry_exceptions=True``; a retried
trial resumes from its checkpoint) and then reported, and the study goes on.

Resuming: a trial whose model and final curve point exist is not trained
again; an evaluation row whose key is in the store is not run again (the store
cannot hold a row twice: :mod:`agents.store`). So an interrupted study, run
again with the same arguments, trains no trial twice and loses or duplicates
no row.

Output folder::

    study.yaml           the study as run (validated)
    runs/<algo>/<run>/   one run directory per trial (agents.run_dir layout) + curve.sqlite
    results.sqlite       evaluation episodes (agents.results), exported to episodes.csv
    study.sqlite         trial outcomes (table trials) and baseline curve levels (table baseline_curve)
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from agents.experiments.study.config import StudyConfig
from agents.experiments.study.curves import CURVE_COLUMNS, CURVE_KEY
from agents.experiments.study.evaluation import agent_jobs, baseline_jobs, batches
from agents.experiments.study.tasks import TrialOutcome, baseline_curve_rows, evaluate_jobs, is_complete, train_trial
from agents.experiments.study.trials import Trial, plan_trials
from agents.results import EPISODES_CSV, ResultsWriter, write_skipped
from agents.store import ResultStore

STUDY_DB = "study.sqlite"
TRIAL_COLUMNS = ("label", "algo", "task", "prior", "seed", "timesteps", "status", "num_timesteps", "wall_s",
                 "cpu_s", "curve_s", "resumed_from", "error", "finished_at")
#: Environment of every Ray worker: one thread per process (SPEC §7).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def trial_store(out: str | Path) -> ResultStore:
    """Trial outcomes, keyed by label and finish time (a failed then resumed trial keeps both rows)."""
    return ResultStore(Path(out) / STUDY_DB, "trials", TRIAL_COLUMNS, ("label", "finished_at"))


SESSION_COLUMNS = ("started_at", "wall_s", "ray_start_s", "num_cpus", "trials_run", "trials_failed", "train_cpu_s",
                   "curve_s", "eval_cpu_s", "rows_written")


def session_store(out: str | Path) -> ResultStore:
    """One row per invocation of :func:`run_study` (its timing, for the cost of the run), rewritten with
    the running totals as the session goes, so a session killed without a shutdown still counts."""
    return ResultStore(Path(out) / STUDY_DB, "sessions", SESSION_COLUMNS, ("started_at",))


def baseline_curve_store(out: str | Path) -> ResultStore:
    return ResultStore(Path(out) / STUDY_DB, "baseline_curve", CURVE_COLUMNS, ("policy", "task") + CURVE_KEY)


@dataclass
class StudyRun:
    """What :func:`run_study` did, with its timing (seconds) for the overhead figures."""

    trials: list[TrialOutcome] = field(default_factory=list)
    failed: list[dict[str, str]] = field(default_factory=list)
    eval_errors: list[dict[str, Any]] = field(default_factory=list)
    rows_written: int = 0
    ray_start_s: float = 0.0
    wall_s: float = 0.0
    train_cpu_s: float = 0.0
    curve_s: float = 0.0
    eval_cpu_s: float = 0.0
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


def write_study_file(study: StudyConfig, out: Path) -> None:
    """``<out>/study.yaml``; an existing one must hold the same study (else ``ValueError``)."""
    path = out / "study.yaml"
    text = yaml.safe_dump(study.model_dump(mode="json"), sort_keys=False)
    if path.exists() and path.read_text() != text:
        raise ValueError(f"{out} holds another study ({path}); use a new --out or the same study file")
    out.mkdir(parents=True, exist_ok=True)
    if not path.exists():
        path.write_text(text)


def run_study(study: StudyConfig, out: str | Path, *, address: str | None = None, num_cpus: int | None = None,
              progress: bool = True) -> StudyRun:
    """Train every trial and evaluate every policy of ``study`` into ``out`` (see the module docstring)."""
    import ray

    from agents.experiments.study.display import Display, ProgressBoard

    out = Path(out)
    write_study_file(study, out)
    trials = plan_trials(study)
    run = StudyRun()
    started, t0 = time.time(), time.perf_counter()
    run.ray_start_s = _init_ray(address, num_cpus)
    run.num_cpus = float(ray.cluster_resources().get("CPU", 0))
    remote = {"max_retries": 1, "retry_exceptions": True, "num_cpus": 1}
    train_remote = ray.remote(**remote)(train_trial)
    eval_remote = ray.remote(**remote)(evaluate_jobs)
    curve_remote = ray.remote(**remote)(baseline_curve_rows)
    board = ray.remote(num_cpus=0)(ProgressBoard).remote()
    display = Display(trials, enabled=progress, board=board, cpus=run.num_cpus)
    try:
        with ResultsWriter(out / EPISODES_CSV) as writer, trial_store(out) as tstore, \
                baseline_curve_store(out) as cstore:
            pending: dict[Any, tuple[str, Any]] = {}
            todo = [t for t in trials if not is_complete(t, out)]
            display.already_done([t.label for t in trials if t not in todo])
            for t in todo:
                pending[train_remote.remote(t, study, str(out), board)] = ("trial", t)
            done_trials = [t for t in trials if t not in todo]
            for jobs in batches(baseline_jobs(study, writer.done)):
                pending[eval_remote.remote(jobs)] = ("eval", jobs)
            for jobs in batches(agent_jobs(study, done_trials, out, writer.done)):
                pending[eval_remote.remote(jobs)] = ("eval", jobs)
            have = {(k[0], k[1]) for k in cstore.keys()}
            for task in study.tasks:
                for controller in _baselines(study):
                    if (controller, task) not in have:
                        pending[curve_remote.remote(controller, task, study)] = ("curve", (controller, task))
            display.eval_total(sum(1 for kind, _ in pending.values() if kind == "eval"))
            skipped: list[dict[str, str]] = []
            saved = _save_session(out, started, t0, run)
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
                display.refresh()
                if time.perf_counter() - saved >= SESSION_SAVE_INTERVAL_S:
                    saved = _save_session(out, started, t0, run)
                for ref in ready:
                    kind, what = pending.pop(ref)
                    try:
                        value = ray.get(ref)
                    except Exception as exc:  # retried once by Ray already: report, go on
                        _failed(run, tstore, kind, what, exc, display)
                        continue
                    if kind == "trial":
                        _trial_done(run, tstore, what, value, display)
                        for jobs in batches(agent_jobs(study, [what], out, writer.done)):
                            pending[eval_remote.remote(jobs)] = ("eval", jobs)
                            display.eval_total(1)
                    elif kind == "eval":
                        results, cpu = value
                        run.eval_cpu_s += cpu
                        for res in results:
                            _record(run, writer, res, skipped)
                        display.eval_done()
                    else:
                        rows, cpu = value
                        run.eval_cpu_s += cpu
                        for row in rows:
                            cstore.insert(row)
            if skipped:
                write_skipped(out, skipped)
    finally:
        display.close()
        ray.shutdown()
    _save_session(out, started, t0, run)
    return run


#: Seconds between two saves of a running session's totals.
SESSION_SAVE_INTERVAL_S = 30.0


def _save_session(out: Path, started: float, t0: float, run: StudyRun) -> float:
    """Write the session's totals so far (wall time up to now); returns the time of the save."""
    now = time.perf_counter()
    run.wall_s = now - t0
    with session_store(out) as store:
        store.replace({"started_at": started, "wall_s": run.wall_s, "ray_start_s": run.ray_start_s,
                       "num_cpus": run.num_cpus, "trials_run": len(run.trials), "trials_failed": len(run.failed),
                       "train_cpu_s": run.train_cpu_s, "curve_s": run.curve_s, "eval_cpu_s": run.eval_cpu_s,
                       "rows_written": run.rows_written})
    return now


def _baselines(study: StudyConfig) -> list[str]:
    from baselines import controller_names

    return controller_names() if study.baselines == "all" else list(study.baselines)


def _record(run: StudyRun, writer: ResultsWriter, res: dict[str, Any], skipped: list[dict[str, str]]) -> None:
    policy, task, seed, episode, scenario = res["key"]
    if "row" in res:
        run.rows_written += int(writer.write(res["row"]))
    elif "skip" in res:
        skipped.append({"policy": policy, "task": task, "scenario": "", "reason": res["skip"]})
    else:
        run.eval_errors.append({"policy": policy, "task": task, "seed": seed, "episode": episode,
                                "scenario": scenario, "error": res["error"]})


def _trial_done(run: StudyRun, store: ResultStore, trial: Trial, outcome: TrialOutcome, display: Any) -> None:
    run.trials.append(outcome)
    run.train_cpu_s += outcome.cpu_s
    run.curve_s += outcome.curve_s
    store.insert(_trial_row(trial, outcome.status, asdict(outcome)))
    display.trial_done(trial, outcome)


def _failed(run: StudyRun, store: ResultStore, kind: str, what: Any, exc: Exception, display: Any) -> None:
    message = f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else ''}"
    if kind == "trial":
        run.failed.append({"trial": what.label, "error": message})
        store.insert(_trial_row(what, "failed", {"error": message}))
        display.trial_failed(what, message)
    else:
        run.eval_errors.append({"what": kind, "error": message})
        if kind == "eval":
            display.eval_done()


def _trial_row(trial: Trial, status: str, values: dict[str, Any]) -> dict[str, Any]:
    row = {c: None for c in TRIAL_COLUMNS}
    row.update({"label": trial.label, "algo": trial.algo, "task": trial.task, "prior": trial.prior,
                "seed": trial.seed, "timesteps": trial.timesteps, "status": status,
                "finished_at": time.time()})
    row.update({k: v for k, v in values.items() if k in TRIAL_COLUMNS and k not in ("label", "status")})
    return row


def trial_rows(out: str | Path) -> Iterable[dict[str, Any]]:
    with trial_store(out) as store:
        return store.frame().to_dict("records")


__all__ = ["STUDY_DB", "StudyRun", "baseline_curve_store", "run_study", "session_store", "trial_rows",
           "trial_store"]
