"""The evaluation episode loop and the job runner (one CSV row per episode, SPEC §5).

What is evaluated (policy specs, tasks, scenarios, the job list) is :mod:`agents.specs`.
Baselines run through the env's per-physics-step hook (``prior=controller,
residual_scale=0``), so they act at ``sim_hz`` as designed; agents are loaded with
:func:`agents.loading.load_agent` and run deterministically with ``predict`` on
:func:`agents.loading.make_eval_env` (observations normalised as in training), inside
:func:`agents.inference.fast_predict` (the same actions without SB3's per-call overhead).

Episode ``e`` of seed ``s`` calls ``reset(seed=s·1000 + e)``. A baseline that
cannot serve a task (``ValueError`` when built, e.g. a force controller on a task
without a surface) raises :class:`~agents.specs.NotApplicable`; :func:`run_job`
turns it into a *skip* record, so a sweep never crashes on it. A job runs one
named scenario (``scenario=`` of the env, for agents as a ``make_eval_env``
override, so an agent trained with domain randomisation is evaluated on that
one scenario); its values are drawn from the episode's reset seed. The row holds
the scenario's name and its drawn values (``scenario_values``: compact JSON with
sorted keys, see :mod:`agents.results`).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import sys
import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from agents.inference import fast_predict
from agents.results import (
    EPISODES_CSV,
    ResultsWriter,
    remove_stale_temporaries,
    save_trace,
    trace_path,
    write_skipped,
)
from agents.specs import (
    BASELINE,
    EPISODE_SEED_STRIDE,
    Job,
    NotApplicable,
    PolicySpec,
    check_scenario,
    env_id_of,
    parse_policy,
    task_name,
)
from constrained_envs.metrics import METRIC_COLUMNS

#: Thread-count variables set to 1 for worker processes (one process per core).
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


def scenario_values_json(values: dict[str, Any]) -> str:
    """The flat drawn-values dict as compact JSON with sorted keys (the ``scenario_values`` column)."""
    return json.dumps(values, sort_keys=True, separators=(",", ":"),
                      default=lambda v: v.item() if isinstance(v, np.generic) else str(v))


def check_agent(spec: PolicySpec) -> None:
    """Load an agent once and check its observation space against its eval env (``ValueError``)."""
    try:
        loaded = _load_agent(spec.run_dir)
        env = _make_agent_env(loaded, record_trace=False)
    except NotApplicable as exc:
        raise ValueError(str(exc)) from None
    except Exception as exc:  # a corrupt zip, a missing package, a config the env rejects
        raise ValueError(f"cannot load run directory {spec.text!r}: {type(exc).__name__}: {exc}") from None
    try:
        want = getattr(loaded.policy, "observation_space", None)
        have = env.observation_space
        if want is not None and tuple(want.shape) != tuple(have.shape):
            raise ValueError(f"run directory {spec.text!r}: the policy expects observations of shape "
                             f"{tuple(want.shape)}, its eval env gives {tuple(have.shape)}")
    finally:
        env.close()


# --- one episode -----------------------------------------------------------------------------
def episode_seed(seed: int, episode: int) -> int:
    return seed * EPISODE_SEED_STRIDE + episode


def evaluate_episode(
    spec: str | PolicySpec, env_id: str, seed: int, episode: int,
    scenario: str | None = None, record_trace: bool = False,
) -> dict[str, Any]:
    """Run one episode; the row is identifiers + ``scenario_values`` + ``episode_metrics`` + ``wall_clock_s``.

    With ``record_trace`` the dict also holds ``"trace"`` (not a CSV column):
    the env's physics-rate trace plus ``x``, ``x_d``, ``q_d``, ``task_err``
    (``|x − x_d|``, m) and ``f_d`` (N). Raises :class:`NotApplicable` if the
    policy cannot serve the task.
    """
    spec = spec if isinstance(spec, PolicySpec) else parse_policy(spec)
    scenario = check_scenario(scenario)
    task = task_name(env_id)
    if spec.kind == BASELINE:
        info, task_obj, wall = _run_baseline(spec, env_id, episode_seed(seed, episode), record_trace, scenario)
    else:
        if env_id != spec.env_id:
            raise NotApplicable(f"agent trained on {spec.env_id}, not {env_id}")
        info, task_obj, wall = _run_agent(spec, episode_seed(seed, episode), record_trace, scenario)
    metrics = info.get("episode_metrics")
    if metrics is None:
        raise RuntimeError(f"{spec.label} on {task}: the episode ended without episode_metrics "
                           "(a TimeLimit shorter than the task duration?)")
    row: dict[str, Any] = {"policy": spec.label, "policy_kind": spec.kind, "task": task, "env_id": env_id,
                           "seed": int(seed), "episode": int(episode), "scenario": scenario,
                           "scenario_values": scenario_values_json(metrics.get("scenario_values") or {})}
    if metrics.get("scenario", scenario) != scenario:
        raise RuntimeError(f"{spec.label} on {task}: the env ran scenario {metrics['scenario']!r}, "
                           f"not {scenario!r}")
    row.update({c: metrics[c] for c in METRIC_COLUMNS})
    row.update({"steps": metrics["steps"], "return": metrics["return"],
                "termination": metrics["termination"], "wall_clock_s": wall})
    if record_trace:
        row["trace"] = derived_trace(task_obj, info["trace"])
    return row


def derived_trace(task: Any, trace: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The env trace plus reference and errors for plots: ``x, x_d, q_d, task_err, f_d``."""
    from constrained_envs.model.kinematics import tool_positions

    ref = task.reference_table(trace["t"])
    x = tool_positions(task.arm, trace["q"])
    out = {k: np.asarray(v) for k, v in trace.items()}
    out.update({"x": x, "x_d": ref.x, "q_d": ref.q, "task_err": np.linalg.norm(x - ref.x, axis=1),
                "f_d": np.asarray(ref.f_d, dtype=float)})
    return out


def _run_baseline(spec: PolicySpec, env_id: str, reset_seed: int, record_trace: bool,
                  scenario: str = "nominal"):
    import gymnasium as gym

    import constrained_envs  # noqa: F401  (registers the IDs)
    from baselines import make_controller

    task = task_name(env_id)
    try:
        controller = make_controller(spec.controller, task=task, gain_set=spec.gain_set,
                                     **{k: list(v) if isinstance(v, tuple) else v for k, v in spec.gains})
    except ValueError as exc:
        raise NotApplicable(f"cannot build {spec.label} for {task}: {exc}") from None
    try:  # the env resets the prior once at construction: a task it cannot serve fails here
        env = gym.make(env_id, prior=controller, residual_scale=0.0, record_trace=record_trace,
                       scenario=scenario, disable_env_checker=True)
    except ValueError as exc:  # e.g. a force controller on a task without a surface
        raise NotApplicable(str(exc)) from None
    try:
        t0 = time.perf_counter()
        env.reset(seed=reset_seed)
        zero = np.zeros(2)
        while True:
            *_, terminated, truncated, info = env.step(zero)
            if terminated or truncated:
                break
        return info, env.unwrapped.task, time.perf_counter() - t0
    finally:
        env.close()


_AGENTS: dict[str, Any] = {}


def _load_agent(run_dir: str) -> Any:
    """``agents.loading.load_agent`` cached per process (one load per worker)."""
    if run_dir not in _AGENTS:
        try:
            from agents.loading import load_agent
        except ImportError as exc:
            raise NotApplicable(f"agents.loading is not available, cannot evaluate trained runs: {exc}") from None
        _AGENTS[run_dir] = load_agent(run_dir)
    return _AGENTS[run_dir]


def _make_agent_env(loaded: Any, record_trace: bool, scenario: str = "nominal") -> Any:
    """The agent's eval env on ``scenario`` (replacing a training scenario or scenario list)."""
    from agents.loading import make_eval_env

    extra = {"record_trace": True} if record_trace else {}
    return make_eval_env(loaded, scenario=scenario, **extra)


def _run_agent(spec: PolicySpec, reset_seed: int, record_trace: bool, scenario: str = "nominal"):
    loaded = _load_agent(spec.run_dir)
    env = _make_agent_env(loaded, record_trace, scenario)
    policy = loaded.policy
    vec = _is_vec_env(env)
    try:
        with fast_predict(policy):
            return _agent_episode(env, policy, vec, reset_seed)
    finally:
        env.close()


def _agent_episode(env: Any, policy: Any, vec: bool, reset_seed: int) -> tuple[dict[str, Any], Any, float]:
    """One deterministic episode of ``policy`` on ``env``; returns (last info, task, wall seconds)."""
    t0 = time.perf_counter()
    state, start = None, np.ones(1, dtype=bool)
    if vec:  # an SB3 VecEnv (e.g. VecNormalize) of one env
        env.seed(reset_seed)
        obs = env.reset()
        while True:
            action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
            obs, _, dones, infos = env.step(action)
            start = dones
            if dones[0]:
                return infos[0], env.get_attr("task")[0], time.perf_counter() - t0
    obs, _ = env.reset(seed=reset_seed)
    while True:
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        start = np.zeros(1, dtype=bool)
        if terminated or truncated:
            return info, env.unwrapped.task, time.perf_counter() - t0


def _is_vec_env(env: Any) -> bool:
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError:
        return False
    return isinstance(env, VecEnv)


# --- jobs (also the multiprocessing worker entry point) ----------------------------------------
def run_job(job: Job) -> dict[str, Any]:
    """Evaluate one job; never raises. Returns ``{"key", "row"}``, ``{"key", "skip"}`` or ``{"key", "error"}``.

    A recorded trace is saved by the worker itself (atomically) before the
    row is returned, so every row in the CSV has its trace when asked for.
    """
    out: dict[str, Any] = {"key": job.key, "write_row": job.write_row}
    try:
        row = evaluate_episode(job.spec, env_id_of(job.task), job.seed, job.episode, job.scenario,
                               record_trace=job.record_trace)
    except NotApplicable as exc:
        out["skip"] = str(exc)
        return out
    except Exception as exc:  # reported by the parent; the sweep goes on
        out["error"] = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=6)}"
        return out
    trace = row.pop("trace", None)
    if trace is not None and job.out_dir is not None:
        save_trace(trace_path(job.out_dir, job.key), trace, job.key)
    out["row"] = row
    return out


def init_worker() -> None:
    """Pool initializer: one torch thread per worker (SPEC §7); Ctrl-C is handled by the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def trace_only(job: Job) -> Job:
    """The job re-run to record the trace of an episode whose row exists."""
    return replace(job, record_trace=True, write_row=False)


@dataclass
class RunReport:
    """What :func:`run_jobs` did: rows written, rows found done, skipped pairs, failed jobs."""

    written: int = 0
    already_done: int = 0
    skipped: list[dict[str, str]] = field(default_factory=list)
    errors: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0


def run_jobs(jobs: list[Job], out_dir: str | Path, workers: int = 1, progress: bool = True,
             not_run: list[dict[str, str]] | tuple = ()) -> RunReport:
    """Evaluate ``jobs`` into ``<out_dir>/results.sqlite`` and export ``episodes.csv``, resuming: finished
    keys are not re-run (:mod:`agents.results`).

    Skipped (policy, task) pairs hold ``scenario = ""`` (every scenario).
    ``workers > 1`` uses a spawn-context process pool; this process commits
    each row as it arrives, so an interrupted run keeps every finished row,
    and a row another process stored meanwhile is not written twice. The CSV
    is exported every ``EXPORT_INTERVAL_S`` and when the jobs end (or stop).
    Jobs whose row exists but whose requested trace is missing are re-run for
    the trace only. Skipped pairs (and ``not_run``) are merged into
    ``skipped.csv``. Failures do not stop the sweep: they are in the report.
    """
    out = Path(out_dir)
    report = RunReport()
    t0 = time.perf_counter()
    remove_stale_temporaries(out)
    skips: dict[tuple[str, str], dict[str, str]] = {}
    with ResultsWriter(out / EPISODES_CSV) as writer:
        done = writer.done
        pending = [j for j in jobs if j.key not in done]
        report.already_done = len(jobs) - len(pending)
        pending += [trace_only(j) for j in jobs if j.key in done and j.record_trace
                    and not trace_path(out, j.key).exists()]
        with _results(pending, workers) as results, _progress(len(pending), progress) as bar:
            for res in results:
                policy, task, seed, episode, scenario = res["key"]
                if "row" in res:
                    if res["write_row"] and writer.write(res["row"]):
                        report.written += 1
                    if writer.export_due():
                        writer.export()
                elif "skip" in res:
                    skips[(policy, task)] = {"policy": policy, "task": task, "scenario": "",
                                             "reason": res["skip"]}
                else:
                    report.errors.append({"policy": policy, "task": task, "seed": seed, "episode": episode,
                                          "scenario": scenario, "error": res["error"]})
                bar.set_postfix_str(f"{policy} {task}", refresh=False)
                bar.update(1)
    report.skipped = list(skips.values())
    if report.skipped or not_run:
        write_skipped(out, report.skipped + list(not_run))
    report.seconds = time.perf_counter() - t0
    return report


@contextmanager
def _results(jobs: list[Job], workers: int) -> Iterator[Iterator[dict[str, Any]]]:
    if workers <= 1 or len(jobs) <= 1:
        yield map(run_job, jobs)
        return
    with worker_pool(min(workers, len(jobs))) as pool:
        yield pool.imap_unordered(run_job, jobs, chunksize=1)


def worker_pool(workers: int) -> multiprocessing.pool.Pool:
    """A spawn-context pool of ``workers`` processes with one thread each (:data:`THREAD_VARIABLES`,
    :func:`init_worker`); use it as a context manager."""
    ctx = multiprocessing.get_context("spawn")
    saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
    os.environ.update({k: "1" for k in THREAD_VARIABLES})  # inherited by the children at spawn
    try:
        return ctx.Pool(processes=workers, initializer=init_worker)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextmanager
def _progress(total: int, enabled: bool) -> Iterator[Any]:
    from tqdm import tqdm

    bar = tqdm(total=total, desc="episodes", unit="ep", disable=not enabled or total == 0, dynamic_ncols=True)
    try:
        yield bar
    finally:
        bar.close()


__all__ = [
    "RunReport", "check_agent", "derived_trace", "episode_seed", "evaluate_episode", "init_worker", "run_job",
    "run_jobs", "scenario_values_json", "trace_only", "worker_pool",
]
